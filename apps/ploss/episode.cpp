// `ploss episode`: episodes of the configured planners ([episode] planners) in a simulated world
// (experiment/episode.hpp), written to DIR/steps.csv, DIR/summary.json and DIR/tables.md. The
// episodes are seeded by run.seed; each decision by plan_seed(run.seed, episode << 32 | step).
// Nothing is written before every episode has run: bad input exits 2 with DIR as it was. The
// episodes run on this process alone (rank 0 writes; other ranks return at once).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.hpp"
#include "outputs.hpp"
#include "ploss/bounds/return_bounds.hpp"
#include "ploss/config/config.hpp"
#include "ploss/core/error.hpp"
#include "ploss/core/execution.hpp"
#include "ploss/core/version.hpp"
#include "ploss/experiment/episode.hpp"
#include "ploss/rng/stream.hpp"

namespace ploss::cli {

namespace fs = std::filesystem;

namespace {

// %.17g: every double written back to the same bits.
std::string num(double v) { return fmt::format("{:.17g}", v); }

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}
// The standard error of the mean (0 for fewer than two values).
double se_of(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = mean_of(v);
  double ss = 0;
  for (double x : v) ss += (x - m) * (x - m);
  return std::sqrt(ss / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
}
// The q-quantile of v (0 <= q <= 1) by the nearest rank (0 for none).
double quantile_of(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
}

std::string steps_csv(const EpisodeResults& r, int state_dim, int action_dim) {
  std::string out = "episode,planner,step,chosen,certified,level,decision_s,reward,error";
  for (int i = 0; i < action_dim; ++i) out += fmt::format(",a{}", i);
  for (int i = 0; i < state_dim; ++i) out += fmt::format(",x{}", i);
  for (int i = 0; i < state_dim; ++i) out += fmt::format(",m{}", i);
  out += ",cov_trace\n";
  for (const auto& run : r.runs)
    for (std::size_t t = 0; t < run.steps.size(); ++t) {
      const EpisodeStep& s = run.steps[t];
      out += fmt::format("{},{},{},{},{},{},{},{},{}", run.episode, to_string(run.planner), t, s.chosen,
                         s.certified ? 1 : 0, s.level, num(s.decision_s), num(s.reward), num(s.error));
      for (Eigen::Index i = 0; i < s.action.size(); ++i) out += fmt::format(",{:.17g}", s.action[i]);
      for (Eigen::Index i = 0; i < s.state.size(); ++i) out += fmt::format(",{:.17g}", s.state[i]);
      for (Eigen::Index i = 0; i < s.mean.size(); ++i) out += fmt::format(",{:.17g}", s.mean[i]);
      out += fmt::format(",{:.17g}\n", s.cov_trace);
    }
  return out;
}

}  // namespace

int episode_command(const EpisodeOptions& o, const Communicator& comm) {
  const bool root = comm.is_root();
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> overrides = command_overrides(o.set, o.seed, o.threads);
  std::optional<RunConfig> loaded;
  agreed(comm, [&] { loaded.emplace(load_config(o.config, overrides)); });
  const RunConfig& cfg = *loaded;
  EpisodeParams ep = cfg.episode;
  const int threads = ep.threads > 0 ? ep.threads : default_threads();
  ep.threads = threads;
  const fs::path dir(o.out);
  agreed(comm, [&] {
    // What the episodes refuse is refused before DIR is made or changed.
    ep.validate();
    if (ep.goal && ep.goal->size() != cfg.problem.prior.dim())
      throw Error(fmt::format("episode.goal: has {} entries; the state has {}", ep.goal->size(), cfg.problem.prior.dim()));
    for (EpisodePlanner p : ep.planners)
      if (p == EpisodePlanner::kFull && cfg.decision.projection != Projection::kExpectation)
        throw Error("episode.planners: 'full' evaluates with the objective rule, which needs "
                    "decision.projection = expectation");
    Planner check(cfg.problem, cfg.candidates, cfg.decision, cfg.planner);
    require_directory_or_absent(dir, o.out);
    if (!o.force && fs::exists(dir / "summary.json"))
      throw Error(fmt::format("--out {}: holds a summary.json already; use --force to replace it", o.out));
  });
  if (!root) return 0;

  const long long total = static_cast<long long>(ep.planners.size()) * ep.count;
  const EpisodeResults res = run_episodes(cfg.problem, cfg.candidates, cfg.decision, cfg.planner, ep,
                                          [&](long long done, long long all) {
                                            if (!o.quiet) std::fprintf(stderr, "\rploss episode: %lld / %lld episodes", done, all);
                                          });
  if (!o.quiet && total > 0) std::fprintf(stderr, "\n");

  // Per planner: the returns by episode and the steps' decision times.
  const int K = static_cast<int>(ep.planners.size());
  auto returns_of = [&](int p) {
    std::vector<double> v;
    for (int e = 0; e < ep.count; ++e) v.push_back(res.runs[static_cast<std::size_t>(p) * ep.count + e].ret);
    return v;
  };
  int full_index = -1;
  for (int p = 0; p < K; ++p)
    if (ep.planners[static_cast<std::size_t>(p)] == EpisodePlanner::kFull) {
      full_index = p;
      break;
    }
  nlohmann::json planners = nlohmann::json::array();
  std::string table =
      "| planner | episodes | mean return | se | planning time (s) | step time median (s) | step time p95 (s) | "
      "certified | paired diff vs full [95 %] |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (int p = 0; p < K; ++p) {
    const std::vector<double> ret = returns_of(p);
    std::vector<double> times;
    long long certified = 0, steps = 0;
    for (int e = 0; e < ep.count; ++e)
      for (const auto& s : res.runs[static_cast<std::size_t>(p) * ep.count + e].steps) {
        times.push_back(s.decision_s);
        certified += s.certified;
        ++steps;
      }
    double planning = 0;
    for (double t : times) planning += t;
    const std::string name = to_string(ep.planners[static_cast<std::size_t>(p)]);
    nlohmann::json j = {{"name", name},
                        {"episodes", ep.count},
                        {"mean_return", mean_of(ret)},
                        {"se_return", se_of(ret)},
                        {"planning_time_s", planning},
                        {"step_time_median_s", quantile_of(times, 0.5)},
                        {"step_time_p95_s", quantile_of(times, 0.95)},
                        {"certified_fraction", steps ? static_cast<double>(certified) / static_cast<double>(steps) : 0.0}};
    std::string diff_cell;
    if (full_index >= 0 && p != full_index) {
      // The paired per-episode differences (the same worlds): mean +- t_{0.025, n-1} se.
      const std::vector<double> full = returns_of(full_index);
      std::vector<double> d;
      for (int e = 0; e < ep.count; ++e) d.push_back(ret[static_cast<std::size_t>(e)] - full[static_cast<std::size_t>(e)]);
      const double m = mean_of(d), se = se_of(d);
      const double t = d.size() >= 2 ? student_t_upper_quantile(0.025, static_cast<double>(d.size() - 1)) : 0.0;
      j["paired_diff_vs_full"] = {{"mean", m}, {"lo", m - t * se}, {"hi", m + t * se}};
      diff_cell = fmt::format("{:.4g} [{:.4g}, {:.4g}]", m, m - t * se, m + t * se);
    }
    planners.push_back(j);
    table += fmt::format("| {} | {} | {:.4g} | {:.3g} | {:.3g} | {:.3g} | {:.3g} | {:.3g} | {} |\n", name, ep.count,
                         j["mean_return"].get<double>(), j["se_return"].get<double>(), planning,
                         j["step_time_median_s"].get<double>(), j["step_time_p95_s"].get<double>(),
                         j["certified_fraction"].get<double>(), diff_cell.empty() ? "—" : diff_cell);
  }

  nlohmann::json s;
  s["ploss_version"] = kVersion;
  s["git_revision"] = kGitRevision;
  s["stream_contract_version"] = rng::kStreamContractVersion;
  s["command"] = o.command_line;
  s["config_file"] = cfg.source;
  s["config"] = nlohmann::json::parse(cfg.resolved_json);
  s["seed"] = ep.seed;
  s["threads"] = threads;
  s["planners"] = planners;
  s["total_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::string md = fmt::format("# ploss episode: {}\n\n{} episodes of at most {} steps, seed {}, N = {}.\n\n", cfg.source,
                               ep.count, ep.steps, ep.seed, cfg.decision.particles);
  md += table;

  const int action_dim = res.runs.empty() || res.runs[0].steps.empty() ? 0 : static_cast<int>(res.runs[0].steps[0].action.size());
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(fmt::format("--out {}: cannot create the directory: {}", o.out, ec.message()));
  write_file_atomic(dir / "steps.csv", steps_csv(res, cfg.problem.prior.dim(), action_dim));
  write_file_atomic(dir / "tables.md", md);
  write_file_atomic(dir / "summary.json", s.dump(2) + "\n");
  if (!o.quiet) std::fprintf(stderr, "result: %s\n", (dir / "summary.json").string().c_str());
  return 0;
}

}  // namespace ploss::cli
