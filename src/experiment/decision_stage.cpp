// The stages of a decision: their keys' text and their payloads' layouts (decision_stage.hpp).
#include "decision_stage.hpp"

#include <charconv>
#include <fmt/format.h>

#include "checkpoint_codec.hpp"
#include "decision_run.hpp"

namespace ploss::detail {

namespace {

// Reads a key's text from the front.
struct Cursor {
  std::string_view rest;
  bool literal(std::string_view lit) {
    if (!rest.starts_with(lit)) return false;
    rest.remove_prefix(lit.size());
    return true;
  }
  template <class T>
  bool number(T& v) {
    const auto res = std::from_chars(rest.data(), rest.data() + rest.size(), v);
    if (res.ec != std::errc()) return false;
    rest.remove_prefix(static_cast<std::size_t>(res.ptr - rest.data()));
    return true;
  }
  // " a b c" up to the end or to " of": ascending integers in [0, limit).
  std::vector<int> ascending(int limit, const char* what) {
    std::vector<int> out;
    while (!rest.empty() && !rest.starts_with(" of")) {
      int v = -1;
      if (!literal(" ") || !number(v)) Reader::damaged(what);
      if (v < 0 || v >= limit || (!out.empty() && v <= out.back())) Reader::damaged(what);
      out.push_back(v);
    }
    return out;
  }
  // " of p q ...", if there: some of the K candidates, ascending (not none, not all).
  std::vector<int> some_trees(int K, const char* what) {
    if (!literal(" of")) return {};
    std::vector<int> trees = ascending(K, what);
    if (trees.empty() || static_cast<int>(trees.size()) >= K) Reader::damaged(what);
    return trees;
  }
};

void append(std::string& s, const std::vector<int>& v) {
  for (int x : v) s += fmt::format(" {}", x);
}

void append_trees(std::string& s, const std::vector<int>& trees) {
  if (trees.empty()) return;
  s += " of";
  append(s, trees);
}

}  // namespace

StageKey StageKey::of_level(int level, std::vector<int> trees) {
  StageKey k;
  k.kind = Kind::kLevel;
  k.level = level;
  k.trees = std::move(trees);
  return k;
}

StageKey StageKey::of_level_means(int level) {
  StageKey k;
  k.kind = Kind::kLevelMeans;
  k.level = level;
  return k;
}

StageKey StageKey::of_original(std::vector<int> histories, std::vector<int> trees) {
  StageKey k;
  k.kind = Kind::kOriginal;
  k.histories = std::move(histories);
  k.trees = std::move(trees);
  return k;
}

StageKey StageKey::of_exact_round(int round, int n, std::vector<std::pair<int, long long>> beliefs) {
  StageKey k;
  k.kind = Kind::kExactRound;
  k.round = round;
  k.n = n;
  k.beliefs = std::move(beliefs);
  return k;
}

std::string to_string(const StageKey& key) {
  std::string s;
  switch (key.kind) {
    case StageKey::Kind::kLevel:
      s = fmt::format("level {}", key.level);
      append_trees(s, key.trees);
      break;
    case StageKey::Kind::kLevelMeans: s = fmt::format("level {} means", key.level); break;
    case StageKey::Kind::kOriginal:
      s = "original";
      append(s, key.histories);
      append_trees(s, key.trees);
      break;
    case StageKey::Kind::kExactRound:
      s = fmt::format("exact round {} n = {}", key.round, key.n);
      for (const auto& [p, b] : key.beliefs) s += fmt::format(" {}:{}", p, b);
      break;
  }
  return s;
}

StageKey StageKey::parse(std::string_view name, const StageShape& shape) {
  const DecisionParams& params = shape.params;
  const int NL = static_cast<int>(params.levels.size());
  Cursor c{name};
  StageKey k;
  if (c.literal("level ")) {
    if (!c.number(k.level) || k.level < 0 || k.level >= NL) Reader::damaged("a stage names a level out of range");
    if (c.literal(" means")) {
      k.kind = Kind::kLevelMeans;
    } else {
      k.kind = Kind::kLevel;
      k.trees = c.some_trees(shape.K, "a level's stage names no candidate, every one, or some out of range or order");
    }
  } else if (c.literal("original")) {
    k.kind = Kind::kOriginal;
    k.histories = c.ascending(shape.P, "a stage of original rewards names histories or trees out of range or out of order");
    if (k.histories.empty()) Reader::damaged("a stage of original rewards names no history");
    k.trees = c.some_trees(shape.K, "a stage of original rewards names no tree, every one, or some out of range or order");
  } else if (c.literal("exact round ")) {
    k.kind = Kind::kExactRound;
    if (!c.number(k.round) || k.round < 0 || !c.literal(" n = ") || !c.number(k.n))
      Reader::damaged("an exact round has a malformed name");
    if (k.n < 2 || k.n > params.particles) Reader::damaged("an exact round names a bad n");
    const long long nodes = node_count(params.tree);
    long long last = -1;
    while (!c.rest.empty()) {  // " p:b", ascending, p < K, 1 <= b < nodes
      int p = -1;
      long long b = -1;
      if (!c.literal(" ") || !c.number(p) || !c.literal(":") || !c.number(b))
        Reader::damaged("an exact round has a malformed name");
      if (p < 0 || p >= shape.K || b < 1 || b >= nodes || p * nodes + b <= last)
        Reader::damaged("an exact round names beliefs out of range or out of order");
      last = p * nodes + b;
      k.beliefs.emplace_back(p, b);
    }
    if (k.round == 0 && !k.beliefs.empty()) Reader::damaged("an exact round has a malformed name");
    if (k.round > 0 && k.beliefs.empty()) Reader::damaged("an exact round names no belief");
  } else {
    Reader::damaged("a stage of a kind no rule computes");
  }
  // Only the text to_string writes (no leading zeros, no stray spaces): one key, one name.
  if (to_string(k) != name) Reader::damaged("a stage has a malformed name");
  return k;
}

long long StageKey::value_count(const StageShape& shape) const {
  const long long K = shape.K, P = shape.P;
  switch (kind) {
    case Kind::kLevel: return 3 * K * P;  // g_simpl, lower, upper: [k][i]
    case Kind::kLevelMeans: return K * P;
    case Kind::kOriginal: {
      const auto mask = nodes_on_histories(shape.params.tree, histories);
      long long nodes = 0;
      for (std::size_t node = 1; node < mask.size(); ++node) nodes += mask[node];
      return nodes * (trees.empty() ? K : static_cast<long long>(trees.size())) + 2;
    }
    case Kind::kExactRound:
      if (round == 0) return 2 * K * node_count(shape.params.tree) + 2;  // lo then hi, [p][node]
      return 2 * static_cast<long long>(beliefs.size()) + 3;            // lo and hi per belief
  }
  return -1;
}

std::string StageKey::label(const DecisionParams& params) const {
  switch (kind) {
    case Kind::kOriginal: return fmt::format("N = {} on {} histories", params.particles, histories.size());
    case Kind::kLevel: {
      std::string s = fmt::format("n = {}", params.levels[ix(level)]);
      append_trees(s, trees);
      return s;
    }
    case Kind::kLevelMeans: return fmt::format("n = {} means", params.levels[ix(level)]);
    case Kind::kExactRound: break;
  }
  return to_string(*this);
}

std::vector<double> LevelSamplesPayload::encode(const HistorySamples& hs) {
  std::vector<double> v;
  for (const auto* t : {&hs.g_simpl, &hs.lower, &hs.upper})
    for (const auto& row : *t) v.insert(v.end(), row.begin(), row.end());
  return v;
}

LevelSamples LevelSamplesPayload::decode(const std::vector<double>& v, int K, int P) {
  LevelSamples ls;
  for (auto* t : {&ls.g_simpl, &ls.lower, &ls.upper}) t->assign(ix(K), std::vector<double>(ix(P)));
  std::size_t at = 0;
  for (auto* t : {&ls.g_simpl, &ls.lower, &ls.upper})
    for (auto& row : *t)
      for (auto& x : row) x = v[at++];
  return ls;
}

std::vector<double> OriginalRewardsPayload::encode() const {
  std::vector<double> v = rewards;
  v.push_back(time_original_s);
  v.push_back(time_tree_s);
  return v;
}

OriginalRewardsPayload OriginalRewardsPayload::decode(const std::vector<double>& v) {
  OriginalRewardsPayload o;
  o.rewards.assign(v.begin(), v.end() - 2);
  o.time_original_s = v[v.size() - 2];
  o.time_tree_s = v[v.size() - 1];
  return o;
}

std::vector<double> ExactFirstRoundPayload::encode() const {
  std::vector<double> v;
  for (std::size_t p = 0; p < lo.size(); ++p) {
    v.insert(v.end(), lo[p].begin(), lo[p].end());
    v.insert(v.end(), hi[p].begin(), hi[p].end());
  }
  v.push_back(time_belief_bounds_s);
  v.push_back(time_original_s);
  return v;
}

ExactFirstRoundPayload ExactFirstRoundPayload::decode(const std::vector<double>& v, int K, long long nodes) {
  ExactFirstRoundPayload o;
  o.lo.resize(ix(K));
  o.hi.resize(ix(K));
  auto at = v.begin();
  for (int p = 0; p < K; ++p) {
    o.lo[ix(p)].assign(at, at + nodes);
    at += nodes;
    o.hi[ix(p)].assign(at, at + nodes);
    at += nodes;
  }
  o.time_belief_bounds_s = *at++;
  o.time_original_s = *at;
  return o;
}

std::vector<double> ExactRoundPayload::encode() const {
  std::vector<double> v;
  v.reserve(2 * lo.size() + 3);
  for (std::size_t t = 0; t < lo.size(); ++t) {
    v.push_back(lo[t]);
    v.push_back(hi[t]);
  }
  v.push_back(time_belief_bounds_s);
  v.push_back(time_original_s);
  v.push_back(time_tree_s);
  return v;
}

ExactRoundPayload ExactRoundPayload::decode(const std::vector<double>& v) {
  ExactRoundPayload o;
  const std::size_t beliefs = (v.size() - 3) / 2;
  for (std::size_t t = 0; t < beliefs; ++t) {
    o.lo.push_back(v[2 * t]);
    o.hi.push_back(v[2 * t + 1]);
  }
  o.time_belief_bounds_s = v[2 * beliefs];
  o.time_original_s = v[2 * beliefs + 1];
  o.time_tree_s = v[2 * beliefs + 2];
  return o;
}

}  // namespace ploss::detail
