// `ploss decide`: pick the best of K candidate policies with the smallest simplification level n
// whose online bound meets (Delta, risk); writes DIR/decision.json.
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.hpp"
#include "outputs.hpp"
#include "ploss/core/error.hpp"
#include "ploss/core/version.hpp"
#include "ploss/config/config.hpp"
#include "ploss/rng/stream.hpp"
#include "ploss/experiment/decision.hpp"
#include "progress.hpp"
#include "interrupt.hpp"
#include "ranks.hpp"

namespace ploss::cli {

namespace fs = std::filesystem;

// SPMD like run_command: every rank decides, rank 0 alone writes DIR and the terminal.
int decide_command(const DecideOptions& o, const Communicator& comm) {
  const bool root = comm.is_root();
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> overrides = o.set;
  if (o.seed >= 0) overrides.push_back(fmt::format("run.seed={}", o.seed));
  if (o.threads > 0) overrides.push_back(fmt::format("run.threads={}", o.threads));
  if (o.delta) overrides.push_back(fmt::format("decision.delta={}", *o.delta));
  if (o.risk) overrides.push_back(fmt::format("decision.risk={}", *o.risk));
  std::optional<RunConfig> loaded;
  agreed(comm, [&] { loaded.emplace(load_config(o.config, overrides)); });
  const RunConfig& cfg = *loaded;
  DecisionParams params = cfg.decision;
  params.validate = o.validate;

  const fs::path dir(o.out);
  agreed(
      comm,
      [&] {
        require_directory_or_absent(dir, o.out);
        std::error_code ec;
        if (fs::exists(dir / "decision.json") && !o.force)
          throw Error(fmt::format("--out {}: holds a decision.json already; use --force to replace it", o.out));
        fs::create_directories(dir, ec);
        if (ec) throw Error(fmt::format("--out {}: cannot create the directory: {}", o.out, ec.message()));
      },
      /*root_only=*/true);

  // The thread count goes to the call (every parallel region of it), not to OpenMP's globals.
  const int threads = params.threads > 0 ? params.threads : default_threads();
  params.threads = threads;
  Progress progress(!o.quiet && root);
  std::optional<Interrupts> interrupts(std::in_place);
  Decision d;
  try {
    d = decide(cfg.problem, cfg.candidates, params,
               [&](const std::string& phase, long long done, long long total) { progress.update(phase, done, total); },
               interrupts->flag(), &comm);
  } catch (const Cancelled&) {
    progress.finish();
    // Every rank stopped together (the cancel is agreed on), and they agree on the signal.
    const int sig = interrupts->agreed_signal(comm);
    if (root) std::fprintf(stderr, "ploss: decide interrupted (%s); nothing was written\n", Interrupts::name(sig));
    return 128 + sig;
  }
  progress.finish();
  interrupts.reset();

  const nlohmann::json ranks = gather_rank_stats(comm, d.work, threads, d.time_tree_s);
  if (!root) return 0;
  if (const auto w = simd_mismatch(ranks); !w.empty()) std::fprintf(stderr, "%s\n", w.c_str());
  nlohmann::json j;
  j["ploss_version"] = kVersion;
  j["git_revision"] = kGitRevision;
  j["stream_contract_version"] = rng::kStreamContractVersion;  // which draws a seed yields (rng/stream.hpp)
  j["command"] = o.command_line;
  j["config_file"] = cfg.source;
  j["config"] = nlohmann::json::parse(cfg.resolved_json);
  j["seed"] = params.seed;
  j["threads"] = threads;
  j["parallel"] = parallel_json(comm, ranks);
  j["delta"] = d.delta;
  j["risk"] = d.risk;
  j["projection"] = params.projection == Projection::kExpectation ? "expectation" : fmt::format("cvar({})", params.cvar_level);
  j["chosen"] = d.names[static_cast<std::size_t>(d.chosen)];
  j["chosen_index"] = d.chosen;
  j["n"] = d.n;
  j["guarantee"] = to_string(d.guarantee);
  j["guaranteed"] = d.guaranteed;
  j["statement"] = d.statement;
  j["beta_union"] = d.beta_union;
  nlohmann::json cands = nlohmann::json::array();
  for (std::size_t k = 0; k < d.names.size(); ++k)
    cands.push_back({{"name", d.names[k]}, {"objective", d.objectives[k]}, {"beta", d.beta[k]}});
  j["candidates"] = cands;
  // Per stage: what it computed, what it spent, what stopping there saved, who was still in play.
  nlohmann::json levels = nlohmann::json::array();
  for (const auto& l : d.levels) {
    nlohmann::json lv = {{"stage", l.stage}, {"n", l.n}, {"skipped", l.skipped}};
    if (!l.skipped) {
      lv["chosen"] = d.names[static_cast<std::size_t>(l.chosen)];
      lv["chosen_index"] = l.chosen;
      lv["objective"] = l.objective;
      lv["pbloss_tdf"] = l.pbloss_tdf;
      lv["beta"] = l.beta;
      lv["beta_union"] = l.beta_union;
      lv["accepted"] = l.accepted;
      lv["in_play"] = l.in_play;
      if (!l.lower.empty()) {
        lv["lower"] = l.lower;
        lv["upper"] = l.upper;
      }
    }
    lv["time_s"] = l.time_s;
    if (l.predicted_time_s >= 0) lv["predicted_time_s"] = l.predicted_time_s;
    lv["saved_s"] = l.saved_s;
    levels.push_back(lv);
  }
  j["levels"] = levels;
  j["timings"] = {{"tree_s", d.time_tree_s},
                  {"tree_reused_by_levels", d.levels.size()},
                  {"tree_reuse_saved_s", d.tree_reuse_saved_s},
                  {"decision_s", d.time_decision_s},
                  {"decision_over_full", d.time_full_estimate_s > 0 ? d.time_decision_s / d.time_full_estimate_s : 0.0},
                  {"full_evaluation_s", d.time_full_estimate_s},
                  {"full_evaluation_measured", d.time_full_measured},
                  {"total_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}};
  j["time_full_evaluation_s"] = d.time_full_estimate_s;
  if (d.validated) {
    j["validation"] = {{"actual_loss_tdf_union", d.actual_loss_tdf_union},
                       {"realized_loss", d.realized_loss},
                       {"original_objectives", d.original_objectives},
                       {"original_best", d.names[static_cast<std::size_t>(d.original_best)]},
                       {"same_choice_as_N", d.original_best == d.chosen},
                       {"speedup", d.speedup},
                       {"guarantee_holds", d.guarantee_held}};
  }
  write_file_atomic(dir / "decision.json", j.dump(2) + "\n");
  if (!o.quiet) {
    std::fprintf(stderr, "ploss decide: %s\n", j["statement"].get<std::string>().c_str());
    if (d.validated)
      std::fprintf(stderr,
                   "validation: N particles choose '%s'; realized loss %.4g; actual P(loss > Delta against some "
                   "alternative) = %.4f; guarantee %s; speedup %.2fx\n",
                   d.names[static_cast<std::size_t>(d.original_best)].c_str(), d.realized_loss, d.actual_loss_tdf_union,
                   d.guarantee_held ? "held" : "FAILED", d.speedup);
    std::fprintf(stderr, "result: %s\n", (dir / "decision.json").string().c_str());
  }
  return 0;
}

}  // namespace ploss::cli
