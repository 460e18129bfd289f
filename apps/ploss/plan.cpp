// `ploss plan`: one plan of the configured planner (planner.kind) from the config's root belief,
// written to DIR/plan.json. The root belief is drawn from the prior with run.seed, as `decide`
// draws it; the plan is step 0 with step key 0 (experiment/planner.hpp), so its decision is
// keyed by plan_seed(run.seed, 0). Nothing is written before the plan is made: bad input exits
// 2 with DIR as it was, an interrupt 130 / 143 with nothing kept (a plan has no checkpoint).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.hpp"
#include "interrupt.hpp"
#include "outputs.hpp"
#include "ploss/config/config.hpp"
#include "ploss/core/error.hpp"
#include "ploss/core/execution.hpp"
#include "ploss/core/version.hpp"
#include "ploss/experiment/planner.hpp"
#include "ploss/rng/stream.hpp"
#include "progress.hpp"

namespace ploss::cli {

namespace fs = std::filesystem;

namespace {

std::vector<double> as_list(const Vector& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// A tree search's plan: the root's children and where the search spent its work.
void write_search(nlohmann::json& j, const Plan& p) {
  nlohmann::json children = nlohmann::json::array();
  for (const auto& c : p.children)
    children.push_back({{"action", as_list(c.action)},
                        {"visits", c.visits},
                        {"observations", c.observations},
                        {"value", c.value},
                        {"lower", c.lower},
                        {"upper", c.upper}});
  j["children"] = children;
  const PftStats& s = p.search;
  j["search"] = {{"iterations", s.iterations},
                 {"time_limited", s.time_limited},
                 {"beliefs", s.beliefs},
                 {"exact_rewards", s.exact_rewards},
                 {"subset_rewards", s.subset_rewards},
                 {"refinements", s.refinements},
                 {"local_exact", s.local_exact},
                 {"kernel_terms", s.kernel_terms},
                 {"beliefs_per_depth", s.beliefs_per_depth},
                 {"visits_per_depth", s.visits_per_depth},
                 {"reward_s", s.reward_s},
                 {"search_s", s.time_s}};
}

}  // namespace

// SPMD like decide_command: every rank plans, rank 0 alone writes DIR and the terminal.
int plan_command(const PlanOptions& o, const Communicator& comm) {
  const bool root = comm.is_root();
  const auto t0 = std::chrono::steady_clock::now();
  const CommandConfig loaded = load_command_config(comm, o.config, o.set, o.seed, o.threads);
  const RunConfig& cfg = loaded.cfg;
  const int threads = loaded.threads;
  DecisionParams params = cfg.decision;
  params.threads = threads;

  const fs::path dir(o.out);
  std::optional<Planner> planner;
  agreed(comm, [&] {
    // Everything the plan refuses is refused before DIR is made or changed (the Planner checks
    // the parameters, the problem and the candidates).
    planner.emplace(cfg.problem, cfg.candidates, params, cfg.planner);
    require_directory_or_absent(dir, o.out);
    if (!o.force && fs::exists(dir / "plan.json"))
      throw Error(fmt::format("--out {}: holds a plan.json already; use --force to replace it", o.out));
  });

  const ParticleBelief belief = draw_root_belief(cfg.problem, params);  // the config's root belief
  Progress progress(!o.quiet && root);
  std::optional<Interrupts> interrupts(std::in_place);
  ExecutionContext ctx;
  ctx.comm = &comm;
  ctx.threads = threads;
  ctx.cancel = interrupts->flag();
  ctx.progress = [&](const std::string& phase, long long done, long long total) { progress.update(phase, done, total); };
  constexpr std::uint64_t kStepKey = 0;
  constexpr int kStep = 0;
  Plan p;
  try {
    p = planner->plan(belief, kStepKey, kStep, ctx);
  } catch (const Cancelled&) {
    progress.finish();
    const int sig = interrupts->agreed_signal(comm);
    if (root) std::fprintf(stderr, "ploss: plan interrupted (%s); nothing was written\n", Interrupts::name(sig));
    return 128 + sig;
  }
  progress.finish();
  interrupts.reset();
  if (!root) return 0;

  const Decision& d = p.decision;
  nlohmann::json j;
  j["ploss_version"] = kVersion;
  j["git_revision"] = kGitRevision;
  j["stream_contract_version"] = rng::kStreamContractVersion;
  j["command"] = o.command_line;
  j["config_file"] = cfg.source;
  j["config"] = nlohmann::json::parse(cfg.resolved_json);
  j["seed"] = params.seed;
  j["threads"] = threads;
  j["planner"] = {{"kind", to_string(cfg.planner.kind)}, {"open_loop", to_string(cfg.planner.open_loop)}};
  if (cfg.planner.kind == PlannerKind::kPft) j["planner"]["reward_mode"] = to_string(cfg.planner.pft.reward_mode);
  j["step"] = p.step;
  j["step_key"] = p.step_key;
  j["decision_seed"] = p.decision_seed;
  j["chosen"] = p.name;
  j["chosen_index"] = p.chosen;
  j["action"] = std::vector<double>(p.action.data(), p.action.data() + p.action.size());
  j["certified"] = p.certified;
  j["statement"] = p.statement;
  if (cfg.planner.kind == PlannerKind::kPft) {
    write_search(j, p);
  } else {
    j["guarantee"] = to_string(d.guarantee);
    j["delta"] = d.delta;
    j["risk"] = d.risk;
    j["n"] = d.n;
    j["warnings"] = d.warnings;
    nlohmann::json cands = nlohmann::json::array();
    for (std::size_t k = 0; k < d.names.size(); ++k) {
      nlohmann::json c = {{"name", d.names[k]}, {"objective", p.objectives[k]}};
      if (!p.lower.empty()) {
        c["lower"] = p.lower[k];
        c["upper"] = p.upper[k];
      }
      cands.push_back(c);
    }
    j["candidates"] = cands;
  }
  j["time_s"] = p.time_s;
  j["work"] = {{"busy_s", p.work.busy_s}, {"items", p.work.items}, {"share", p.work.share}};
  j["total_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(fmt::format("--out {}: cannot create the directory: {}", o.out, ec.message()));
  write_file_atomic(dir / "plan.json", j.dump(2) + "\n");
  if (cfg.planner.kind != PlannerKind::kPft)
    for (const auto& w : d.warnings) std::fprintf(stderr, "ploss plan: warning: %s\n", w.c_str());
  if (!o.quiet) {
    std::fprintf(stderr, "ploss plan: '%s', first action (%s); %s\n", p.name.c_str(),
                 fmt::format("{}", fmt::join(j["action"].get<std::vector<double>>(), ", ")).c_str(),
                 p.statement.c_str());
    std::fprintf(stderr, "result: %s\n", (dir / "plan.json").string().c_str());
  }
  return 0;
}

}  // namespace ploss::cli
