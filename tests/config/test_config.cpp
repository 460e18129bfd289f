// The configuration's closed sets of names: the tables of core/names.hpp, to_string, the config
// reader and docs/CONFIG.md's key list spell every choice the same way.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "ploss/ploss.hpp"

using namespace ploss;

namespace {

// docs/CONFIG.md: every table row `| key | type | ... |` whose type says "one of `x`, `y`": the
// dotted key (section from the heading when the row's key is not dotted) and those names.
// The spans between pairs of backticks in s, in order. (Plain string search: GCC 12's
// <regex> trips -Wmaybe-uninitialized under the sanitizer preset.)
std::vector<std::string> backticked(const std::string& s) {
  std::vector<std::string> out;
  for (std::size_t a = s.find('`'); a != std::string::npos; a = s.find('`', a)) {
    const std::size_t b = s.find('`', a + 1);
    if (b == std::string::npos) break;
    if (b > a + 1) out.push_back(s.substr(a + 1, b - a - 1));
    a = b + 1;
  }
  return out;
}

std::map<std::string, std::vector<std::string>> documented_choices() {
  std::ifstream in(PLOSS_SOURCE_DIR "/docs/CONFIG.md");
  EXPECT_TRUE(in) << "cannot read docs/CONFIG.md";
  std::map<std::string, std::vector<std::string>> out;
  std::string line, section;
  while (std::getline(in, line)) {
    if (line.rfind("## `[", 0) == 0) {  // a section heading: ## `[name]`
      const auto close = line.find(']', 5);
      if (close != std::string::npos) section = line.substr(5, close - 5);
    }
    if (line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    for (std::string cell; std::getline(ss, cell, '|');) cells.push_back(cell);
    if (cells.size() < 3) continue;
    const auto of = cells[1].find("one of");
    if (of == std::string::npos) continue;
    const auto keys = backticked(cells[0]);
    std::string key = keys.empty() ? "" : keys.front();
    if (key.find('.') == std::string::npos) key = section + "." + key;
    out[key] = backticked(cells[1].substr(of));
  }
  return out;
}

}  // namespace

TEST(ConfigNames, DocsListTheSameNamesAsTheTables) {
  const auto docs = documented_choices();
  std::size_t matched = 0;
  for (const auto& c : config_choices()) {
    const auto it = docs.find(c.key);
    ASSERT_NE(it, docs.end()) << c.key << ": docs/CONFIG.md has no row whose type says \"one of ...\"";
    EXPECT_EQ(it->second, c.names) << c.key;
    ++matched;
  }
  EXPECT_EQ(matched, docs.size()) << "docs/CONFIG.md lists a closed set the config does not have";
  EXPECT_GE(matched, 8u);
}

TEST(ConfigNames, EveryKeyIsDocumented) {
  std::ifstream in(PLOSS_SOURCE_DIR "/docs/CONFIG.md");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  for (const auto& key : config_keys()) {
    const std::string name = key.substr(key.find('.') + 1);
    EXPECT_TRUE(doc.find("`" + key + "`") != std::string::npos || doc.find("`" + name + "`") != std::string::npos)
        << key << " is not in docs/CONFIG.md";
  }
}

TEST(ConfigNames, ToStringAndParseAgree) {
  for (auto v : {SimplificationOperator::kA, SimplificationOperator::kB})
    EXPECT_EQ(parse_name(kSimplificationOperatorNames, to_string(v), "op"), v);
  for (auto v : {BoundKind::kClt, BoundKind::kMinMax, BoundKind::kEntropyAnalytic})
    EXPECT_EQ(parse_name(kBoundKindNames, to_string(v), "kind"), v);
  for (auto v : {Projection::kExpectation, Projection::kCvar}) EXPECT_EQ(parse_name(kProjectionNames, to_string(v), "p"), v);
  EXPECT_EQ(to_string(ParticleFilterParams::Resampling::kWhenEssBelow), "ess");
  EXPECT_EQ(parse_name(kResamplingNames, "when_ess_below", "r"), ParticleFilterParams::Resampling::kWhenEssBelow);
  EXPECT_EQ(to_string(KernelPrecision::kFloat), "float");
  EXPECT_EQ(to_string(BeaconNoise::kQuadratic), "quadratic");
  EXPECT_EQ(RewardSpec::goal_distance(Vector::Zero(2)).name(), "goal_distance");
  try {
    (void)parse_name(kBoundKindNames, "mixmax", "bounds kind");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "bounds kind: 'mixmax' is not one of: clt, minmax, entropy_analytic");
  }
}

TEST(ConfigNames, TheConfigReadsEveryNameAndRecordsTheCanonicalOne) {
  for (const auto& c : config_choices()) {
    for (const auto& name : c.names) {
      const std::string sec = c.key.substr(0, c.key.find('.'));
      // Settings under which each choice is valid on its own (minmax needs mean_state, ...).
      std::vector<std::string> set = {"belief.particles=50", "tree.root_observations=5", "simplification.n=[10]"};
      if (c.key == "bounds.kind" && name == "minmax") set.push_back("scenario.reward=mean_state");
      if (c.key == "scenario.reward" && name == "weighted") {
        set.push_back("scenario.reward_terms=[\"entropy\"]");
        set.push_back("scenario.reward_weights=[1.0]");
      }
      if (c.key == "scenario.reward" || c.key == "scenario.reward_precision" || c.key == "scenario.noise")
        set.push_back("scenario.kind=beacons");
      if (c.key == "scenario.kind" && name == "toy") set.push_back("simplification.n=[10]");
      // decision.guarantee = objective (the default) needs the expectation; exact the entropy reward.
      if (c.key == "decision.projection" && name == "cvar") set.push_back("decision.guarantee=\"paper\"");
      if (c.key == "decision.guarantee" && name == "exact") {
        set.push_back("scenario.kind=\"beacons\"");
        set.push_back("scenario.reward=\"entropy\"");
      }
      // The tree search's keys are read with planner.kind = "pft" and an action set only.
      if (c.key == "planner.reward_mode" || c.key == "planner.leaf" || c.key == "planner.bounds" ||
          (c.key == "planner.kind" && name == "pft")) {
        set.push_back("scenario.kind=\"beacons\"");
        set.push_back("scenario.reward=\"entropy\"");
        set.push_back("planner.kind=\"pft\"");
        set.push_back("planner.actions=[[1, 0], [0, 1]]");
      }
      set.push_back(c.key + "=\"" + name + "\"");
      const RunConfig cfg = parse_config("", "<test>", set);
      EXPECT_NE(cfg.resolved_toml.find(c.key.substr(sec.size() + 1) + " = '" + name + "'"), std::string::npos)
          << c.key << " = " << name << "\n" << cfg.resolved_toml;
    }
  }
  const RunConfig alias = parse_config("[filter]\nresampling = \"when_ess_below\"\n", "<test>",
                                       {"belief.particles=50", "tree.root_observations=5", "simplification.n=[10]"});
  EXPECT_EQ(alias.problem.filter.resampling, ParticleFilterParams::Resampling::kWhenEssBelow);
  EXPECT_NE(alias.resolved_toml.find("resampling = 'ess'"), std::string::npos) << alias.resolved_toml;
}

// decision.cost_aware: true unless set; a boolean, by --set too; anything else names the key.
TEST(ConfigDecision, CostAwareIsABooleanKeyDefaultTrue) {
  const std::vector<std::string> small = {"belief.particles=50", "tree.root_observations=5", "simplification.n=[10]"};
  EXPECT_TRUE(parse_config("", "<test>", small).decision.cost_aware);
  auto set = small;
  set.push_back("decision.cost_aware=false");
  const RunConfig off = parse_config("", "<test>", set);
  EXPECT_FALSE(off.decision.cost_aware);
  EXPECT_NE(off.resolved_toml.find("cost_aware = false"), std::string::npos) << off.resolved_toml;
  EXPECT_FALSE(parse_config("[decision]\ncost_aware = false\n", "<test>", small).decision.cost_aware);
  try {
    (void)parse_config("[decision]\ncost_aware = 1\n", "<test>", small);
    ADD_FAILURE() << "an integer accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("decision.cost_aware = 1: expected true or false"), std::string::npos)
        << e.what();
  }
}

namespace {
// parse_config's message for these settings ("" when it parses).
std::string config_error(const std::vector<std::string>& set) {
  std::vector<std::string> all = {"scenario.kind=\"beacons\"", "belief.particles=50", "tree.root_observations=5",
                                  "simplification.n=[10]"};
  all.insert(all.end(), set.begin(), set.end());
  try {
    (void)parse_config("", "<test>", all);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

// scenario.reward = "weighted": the terms and weights read, the sums and combinations that do not
// hold refused, naming the key.
TEST(ConfigWeightedReward, ReadsTermsAndRefusesWhatDoesNotHold) {
  const RunConfig c = parse_config("", "<test>",
                                   {"scenario.kind=\"beacons\"", "belief.particles=50", "tree.root_observations=5",
                                    "simplification.n=[10]", "scenario.reward=\"weighted\"",
                                    "scenario.reward_terms=[\"goal_distance\", \"entropy\"]",
                                    "scenario.reward_weights=[1.0, 0.5]", "scenario.reward_vector=[6.5, 6.5]"});
  ASSERT_EQ(c.problem.reward.kind, RewardSpec::Kind::kWeighted);
  ASSERT_EQ(c.problem.reward.terms.size(), 2u);
  EXPECT_EQ(c.problem.reward.terms[0].kind, RewardSpec::Kind::kGoalDistance);
  EXPECT_EQ(c.problem.reward.terms[1].weight, 0.5);
  EXPECT_EQ(c.problem.reward.vector[0], 6.5);
  const std::vector<std::string> ok = {"scenario.reward=\"weighted\"",
                                       "scenario.reward_terms=[\"goal_distance\", \"entropy\"]",
                                       "scenario.reward_weights=[1.0, 0.5]"};
  const auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> s = ok;
    s.insert(s.end(), extra.begin(), extra.end());
    return config_error(s);
  };
  EXPECT_EQ(with({}), "");
  EXPECT_NE(with({"scenario.reward_terms=[]"}).find("scenario.reward_terms"), std::string::npos);
  EXPECT_NE(with({"scenario.reward_terms=[\"goal_distance\", \"custom\"]"}).find("scenario.reward_terms"),
            std::string::npos);
  EXPECT_NE(with({"scenario.reward_terms=[\"entropy\", \"entropy\"]"}).find("appears twice"), std::string::npos);
  EXPECT_NE(with({"scenario.reward_terms=[\"goal_distance\", \"mean_state\"]"}).find("two vectors"),
            std::string::npos);
  EXPECT_NE(with({"scenario.reward_weights=[1.0]"}).find("scenario.reward_weights"), std::string::npos);
  EXPECT_NE(with({"bounds.kind=\"minmax\""}).find("bounds.kind"), std::string::npos);
  EXPECT_NE(with({"bounds.kind=\"entropy_analytic\""}).find("bounds.kind"), std::string::npos);
  EXPECT_NE(with({"decision.guarantee=\"exact\""}).find("decision.guarantee"), std::string::npos);
  EXPECT_NE(config_error({"scenario.reward=\"weighted\""}).find("scenario.reward_terms"), std::string::npos);
}

// policy.generate_*: every sequence of the action set to the depth, then the default policy, and
// seeded random routes; bad input refused naming the key.
TEST(ConfigGeneratedCandidates, GeneratesNamedCandidatesAndRefusesBadInput) {
  const std::vector<std::string> base = {"tree.horizon=12", "policy.closed_loop_goal=[6.5, 6.5]",
                                         "policy.generate_actions=[[1, 0], [0, 1], [0.7, 0.7]]"};
  const auto parse = [&](std::vector<std::string> extra) {
    std::vector<std::string> s = {"scenario.kind=\"beacons\"", "belief.particles=50", "tree.root_observations=5",
                                  "simplification.n=[10]"};
    s.insert(s.end(), base.begin(), base.end());
    s.insert(s.end(), extra.begin(), extra.end());
    return parse_config("", "<test>", s);
  };
  const RunConfig d2 = parse({"policy.generate_depth=2", "policy.generate_then=\"goal-seeking\""});
  ASSERT_EQ(d2.candidates.size(), 9u + 1u);  // 3^2 prefixes and the closed loop
  EXPECT_EQ(d2.candidates[0].name(), "[1,0] [1,0] then goal-seeking");
  EXPECT_EQ(d2.candidates[5].name(), "[0,1] [0.7,0.7] then goal-seeking");
  EXPECT_FALSE(d2.candidates[5].is_open_loop());
  const RunConfig rep = parse({"policy.generate_depth=1"});
  ASSERT_EQ(rep.candidates.size(), 3u + 1u);
  EXPECT_EQ(rep.candidates[1].name(), "[0,1] then repeat");
  ASSERT_TRUE(rep.candidates[1].is_open_loop());
  EXPECT_EQ(rep.candidates[1].actions().size(), 12u);
  EXPECT_EQ(rep.candidates[1].actions()[11][1], 1.0);
  const RunConfig rnd = parse({"policy.generate_random=5"});
  ASSERT_EQ(rnd.candidates.size(), 5u + 1u);
  EXPECT_EQ(rnd.candidates[0].name().rfind("random 0: ", 0), 0u);
  const RunConfig rnd2 = parse({"policy.generate_random=5", "run.seed=2"});
  int differ = 0;
  for (int k = 0; k < 5; ++k) differ += rnd.candidates[k].actions() != rnd2.candidates[k].actions() ? 1 : 0;
  EXPECT_GT(differ, 0);  // the routes follow run.seed
  EXPECT_EQ(parse({"policy.generate_random=5"}).candidates[3].actions(), rnd.candidates[3].actions());
  const auto error = [&](std::vector<std::string> extra) {
    std::vector<std::string> s = base;
    s.insert(s.end(), extra.begin(), extra.end());
    return config_error(s);
  };
  EXPECT_NE(error({"policy.generate_actions=[]", "policy.generate_depth=1"}).find("policy.generate_actions"),
            std::string::npos);
  EXPECT_NE(error({"policy.generate_depth=0"}).find("policy.generate_depth"), std::string::npos);
  EXPECT_NE(error({"policy.generate_depth=13"}).find("policy.generate_depth"), std::string::npos);  // > horizon
  EXPECT_NE(error({"policy.generate_actions=[[1, 0, 0]]", "policy.generate_depth=1"}).find("policy.generate_actions"),
            std::string::npos);
  EXPECT_NE(error({"policy.generate_depth=6"}).find("exceed the limit"), std::string::npos);
  EXPECT_NE(error({"policy.generate_depth=1", "policy.generate_then=\"stay\""}).find("policy.generate_then"),
            std::string::npos);
}
