// `ploss episode`: episodes of the configured planners ([episode] planners) in a simulated world
// (experiment/episode.hpp), written to DIR/steps.csv, DIR/summary.json and DIR/tables.md. The
// episodes are seeded by run.seed; each decision by plan_seed(run.seed, episode << 32 | step).
// Nothing is written before the inputs are checked: bad input exits 2 with DIR as it was.
// SPMD: the runs (planner, episode) are dealt to the ranks in turn; each is a pure function of its
// keys, so the gathered results are the bits of one process. Ctrl-C (or SIGTERM) stops every rank;
// the finished runs are gathered and sealed in DIR/.ploss/checkpoint.bin, and --resume runs only
// the others, so the final files are those of an uninterrupted run (the timings aside).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.hpp"
#include "interrupt.hpp"
#include "outputs.hpp"
#include "ploss/bounds/return_bounds.hpp"
#include "ploss/config/config.hpp"
#include "ploss/core/error.hpp"
#include "ploss/core/execution.hpp"
#include "ploss/core/version.hpp"
#include "ploss/experiment/checkpoint.hpp"
#include "ploss/experiment/episode.hpp"
#include "ploss/experiment/planner.hpp"
#include "ploss/rng/stream.hpp"
#include "resume.hpp"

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

// NaN (a value a row does not have) as an empty field.
std::string opt_num(double v) { return std::isnan(v) ? std::string() : num(v); }

std::string steps_csv(const std::vector<EpisodeRun>& runs, int state_dim, int action_dim, bool validate) {
  std::string out = "episode,planner,step,chosen,certified,level,decision_s,reward,error";
  for (int i = 0; i < action_dim; ++i) out += fmt::format(",a{}", i);
  for (int i = 0; i < state_dim; ++i) out += fmt::format(",x{}", i);
  for (int i = 0; i < state_dim; ++i) out += fmt::format(",m{}", i);
  out += ",cov_trace";
  if (validate) out += ",realized_loss,full_chosen";
  for (int r = 0; r < state_dim; ++r)
    for (int c = r; c < state_dim; ++c) out += fmt::format(",cov{}_{}", r, c);
  out += "\n";
  for (const auto& run : runs)
    for (std::size_t t = 0; t < run.steps.size(); ++t) {
      const EpisodeStep& s = run.steps[t];
      out += fmt::format("{},{},{},{},{},{},{},{},{}", run.episode, to_string(run.planner), t, s.chosen,
                         s.certified ? 1 : 0, s.level, num(s.decision_s), num(s.reward), num(s.error));
      for (Eigen::Index i = 0; i < s.action.size(); ++i) out += fmt::format(",{:.17g}", s.action[i]);
      for (Eigen::Index i = 0; i < s.state.size(); ++i) out += fmt::format(",{:.17g}", s.state[i]);
      for (Eigen::Index i = 0; i < s.mean.size(); ++i) out += fmt::format(",{:.17g}", s.mean[i]);
      out += fmt::format(",{:.17g}", s.cov_trace);
      if (validate)
        out += fmt::format(",{},{}", opt_num(s.realized_loss), s.full_chosen >= 0 ? std::to_string(s.full_chosen) : "");
      for (double c : s.cov) out += fmt::format(",{:.17g}", c);
      out += "\n";
    }
  return out;
}

// The checkpoint's payload: its kind, whether the runs were validated, the finished runs.
constexpr std::string_view kPayloadKind = "ploss-episodes-1";

std::string episode_payload(const std::vector<EpisodeRun>& runs, bool validate) {
  std::string out(kPayloadKind);
  out.push_back(validate ? '1' : '0');
  out.append(serialize_episode_runs(runs));
  return out;
}

std::vector<EpisodeRun> read_episode_payload(std::string_view file, const RunConfig& cfg, const EpisodeParams& ep,
                                             int action_dim) {
  const std::string_view payload = open_checkpoint(file, cfg.fingerprint);
  if (payload.size() < kPayloadKind.size() + 1 || payload.substr(0, kPayloadKind.size()) != kPayloadKind)
    throw Error("checkpoint: not a checkpoint of `ploss episode`");
  const char v = payload[kPayloadKind.size()];
  if (v != (ep.validate_full ? '1' : '0'))
    throw Error(fmt::format("checkpoint: made {} --validate; resume with the same flags", v == '1' ? "with" : "without"));
  return parse_episode_runs(payload.substr(kPayloadKind.size() + 1), ep, cfg.problem.prior.dim(), action_dim);
}

// Per planner p: the runs' returns by episode.
std::vector<double> returns_of(const std::vector<EpisodeRun>& runs, int p, int count) {
  std::vector<double> v;
  for (int e = 0; e < count; ++e) v.push_back(runs[static_cast<std::size_t>(p) * count + e].ret);
  return v;
}

// The rule's validation against the full decision on the same beliefs (--validate).
nlohmann::json validation_json(const std::vector<EpisodeRun>& runs, int p, const EpisodeParams& ep,
                               const DecisionParams& d, std::string& md) {
  long long steps = 0, above = 0, same = 0, certified = 0, certified_above = 0, episodes_above = 0;
  double max_loss = 0;
  for (int e = 0; e < ep.count; ++e) {
    bool any = false;
    for (const auto& s : runs[static_cast<std::size_t>(p) * ep.count + e].steps) {
      ++steps;
      const bool over = s.realized_loss > d.delta;
      above += over;
      same += s.chosen == s.full_chosen;
      certified += s.certified;
      certified_above += s.certified && over;
      any = any || (s.certified && over);
      max_loss = std::max(max_loss, s.realized_loss);
    }
    episodes_above += any;
  }
  const auto frac = [](long long a, long long b) { return b ? static_cast<double>(a) / static_cast<double>(b) : 0.0; };
  const double episode_bound = std::min(1.0, ep.steps * d.risk);
  const std::string statement = fmt::format(
      "each certified step's choice is within Delta = {} of the full decision's J^N with probability >= 1 - {}; by a "
      "union over the at most {} steps of an episode, all certified steps of an episode are within Delta with "
      "probability >= {}",
      d.delta, d.risk, ep.steps, 1.0 - episode_bound);
  md += fmt::format(
      "\n--validate (rule against the full decision on the same beliefs): realized loss above Delta = {} at {} of {} "
      "steps ({} of {} certified steps), the same choice as full at {} of {} steps, largest realized loss {:.4g}; "
      "episodes with a certified step above Delta: {} of {} (the union over {} steps bounds their probability by "
      "{:.3g}).\n",
      d.delta, above, steps, certified_above, certified, same, steps, max_loss, episodes_above, ep.count, ep.steps,
      episode_bound);
  return {{"delta", d.delta},
          {"risk", d.risk},
          {"steps", steps},
          {"certified_steps", certified},
          {"loss_above_delta_fraction_certified", frac(certified_above, certified)},
          {"max_realized_loss", max_loss},
          {"episodes_with_certified_loss_above_delta_fraction", frac(episodes_above, ep.count)},
          {"episode_risk_bound", episode_bound},
          {"episode_statement", statement},
          {"loss_above_delta_fraction", frac(above, steps)},
          {"same_choice_as_full_fraction", frac(same, steps)}};
}

}  // namespace

int episode_command(const EpisodeOptions& o, const Communicator& comm) {
  const bool root = comm.is_root();
  const auto t0 = std::chrono::steady_clock::now();
  const CommandConfig loaded = load_command_config(comm, o.config, o.set, o.seed, o.threads);
  const RunConfig& cfg = loaded.cfg;
  const int threads = loaded.threads;
  EpisodeParams ep = cfg.episode;
  ep.threads = threads;
  ep.validate_full = o.validate;
  const int state_dim = cfg.problem.prior.dim();
  const int action_dim = cfg.candidates.front().action_dim();
  const fs::path dir(o.out);
  const fs::path state = dir / kStateDir;
  agreed(comm, [&] {
    // What the episodes refuse is refused before DIR is made or changed.
    check_force_resume(o.force, o.resume);
    check_episodes(cfg.problem, cfg.candidates, cfg.decision, ep);
    // planner.kind chooses `ploss plan`'s planner; an episode runs episode.planners only, so a
    // tree search asked for there and named nowhere in the list would be silently dropped.
    if (cfg.planner.kind == PlannerKind::kPft && std::none_of(ep.planners.begin(), ep.planners.end(), is_pft))
      throw Error("planner.kind = \"pft\": ploss episode runs the planners of episode.planners, which names no "
                  "tree search; add pft-full, pft-bounds or pft-simplified there");
    DecisionParams at_horizon = cfg.decision;
    at_horizon.tree.horizon = ep.horizon > 0 ? ep.horizon : cfg.decision.tree.horizon;
    Planner check(cfg.problem, cfg.candidates, at_horizon, {});
  });
  // What DIR holds: nothing of ours (afresh), a checkpoint (resume), or the finished episodes of
  // this configuration (nothing to do).
  std::vector<EpisodeRun> kept;
  OutDirState held = agree_on_out_dir(comm, dir, o.out, [&](bool has_checkpoint) {
    OutDirState s;
    if (o.resume && !has_checkpoint) {
      if (finished_already(dir / "summary.json", cfg, o.out, "set of episodes")) {
        s.finished = true;
        return s;
      }
      if (fs::exists(state)) say_starting_afresh(o.out);
    } else if (!o.resume && !o.force) {
      if (fs::exists(dir / "summary.json"))
        throw Error(fmt::format("--out {}: holds a summary.json already; use --force to replace it", o.out));
      if (has_checkpoint)
        throw Error(fmt::format("--out {}: holds interrupted episodes ({}); use --resume to continue them or --force "
                                "to start afresh",
                                o.out, checkpoint_file(state).string()));
    }
    if (o.resume && has_checkpoint)
      s.checkpoint = read_checked_checkpoint(state, o.out, o.command_line, "set of episodes", [&](const std::string& bytes) {
        read_episode_payload(bytes, cfg, ep, action_dim);
      });
    if (o.force) {
      std::error_code ec;
      for (const char* f : {"summary.json", "steps.csv", "tables.md"}) fs::remove(dir / f, ec);
      fs::remove_all(state, ec);
    }
    make_state_dir(state, o.out, cfg.resolved_toml);
    return s;
  });
  if (held.finished) return 0;
  const bool resumed = held.resumed();
  if (resumed) kept = read_episode_payload(held.checkpoint, cfg, ep, action_dim);

  // The runs still to make, dealt to the ranks in turn.
  const long long all = static_cast<long long>(ep.planners.size()) * ep.count;
  std::vector<bool> have(static_cast<std::size_t>(all), false);
  for (const auto& r : kept) have[static_cast<std::size_t>(r.planner_index) * ep.count + r.episode] = true;
  std::vector<long long> todo, mine;
  for (long long k : episode_run_order(static_cast<int>(ep.planners.size()), ep.count))
    if (!have[static_cast<std::size_t>(k)]) todo.push_back(k);
  for (std::size_t i = static_cast<std::size_t>(comm.rank()); i < todo.size(); i += static_cast<std::size_t>(comm.size()))
    mine.push_back(todo[i]);
  if (root && resumed)
    std::fprintf(stderr, "ploss: resuming: %zu of %lld runs kept from %s\n", kept.size(), all,
                 checkpoint_file(state).string().c_str());

  std::optional<Interrupts> interrupts(std::in_place);
  // For the tests only: SIGTERM to this process once that many runs have finished (an interrupt
  // at a known point, independent of the machine's speed; with one thread).
  const char* stop_env = std::getenv("PLOSS_TEST_INTERRUPT_AFTER_RUNS");
  const long stop_after = stop_env ? std::strtol(stop_env, nullptr, 10) : 0;
  std::vector<EpisodeRun> finished;  // this rank's, of this call
  EpisodeHooks hooks;
  hooks.only = mine;
  hooks.cancel = interrupts->flag();
  const bool talk = root && !o.quiet;
  long long runs_done = 0;
  hooks.on_run = [&](const EpisodeRun& r, long long done, long long) {
    finished.push_back(r);
    runs_done = done;
    if (root && done == stop_after) std::raise(SIGTERM);
  };
  hooks.on_step = [&](long long k, int step) {
    if (!talk) return;
    std::fprintf(stderr, "\rploss episode: %lld / %zu runs; %s episode %lld step %d   ", runs_done, mine.size(),
                 to_string(ep.planners[static_cast<std::size_t>(k / ep.count)]).c_str(), k % ep.count, step + 1);
  };
  bool cancelled = false;
  try {
    agreed(comm, [&] { run_episodes(cfg.problem, cfg.candidates, cfg.decision, ep, hooks); });
  } catch (const Cancelled&) {
    cancelled = true;
  }
  if (talk) std::fprintf(stderr, "\n");
  // Every rank's finished runs, in rank order, on every rank (collective).
  std::vector<EpisodeRun> runs_by_k(static_cast<std::size_t>(all));
  for (auto& r : kept) runs_by_k[static_cast<std::size_t>(r.planner_index) * ep.count + r.episode] = std::move(r);
  for (const auto& bytes : comm.all_gather(serialize_episode_runs(finished)))
    for (auto& r : parse_episode_runs(bytes, ep, state_dim, action_dim))
      runs_by_k[static_cast<std::size_t>(r.planner_index) * ep.count + r.episode] = std::move(r);
  if (cancelled) {
    const int sig = interrupts->agreed_signal(comm);
    std::vector<EpisodeRun> done;
    for (const auto& r : runs_by_k)
      if (r.finished) done.push_back(r);
    if (!done.empty())
      write_checkpoint(comm, state, [&] { return seal_checkpoint(episode_payload(done, ep.validate_full), cfg.fingerprint); });
    if (root)
      report_interrupted("episodes interrupted", sig,
                         done.empty() ? std::string("nothing was finished yet")
                                      : fmt::format("{} of {} runs are kept in {}", done.size(), all, state.string()),
                         resume_command(o.command_line, o.resume), comm.size());
    return 128 + sig;
  }
  interrupts.reset();
  if (!root) return 0;

  const std::vector<EpisodeRun>& runs = runs_by_k;
  // Per planner: the returns by episode and the steps' decision times.
  const int K = static_cast<int>(ep.planners.size());
  int full_index = -1;
  for (int p = 0; p < K; ++p)
    if (ep.planners[static_cast<std::size_t>(p)] == EpisodePlanner::kFull) {
      full_index = p;
      break;
    }
  nlohmann::json planners = nlohmann::json::array();
  std::string validation_md;
  std::string table =
      "| planner | episodes | mean return | se | planning time (s) | step time median (s) | step time p95 (s) | "
      "certified | paired diff vs full [95 %] |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (int p = 0; p < K; ++p) {
    const std::vector<double> ret = returns_of(runs, p, ep.count);
    std::vector<double> times;
    long long certified = 0, steps = 0;
    for (int e = 0; e < ep.count; ++e)
      for (const auto& s : runs[static_cast<std::size_t>(p) * ep.count + e].steps) {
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
      const std::vector<double> full = returns_of(runs, full_index, ep.count);
      std::vector<double> d;
      for (int e = 0; e < ep.count; ++e) d.push_back(ret[static_cast<std::size_t>(e)] - full[static_cast<std::size_t>(e)]);
      const double m = mean_of(d), se = se_of(d);
      const double t = d.size() >= 2 ? student_t_upper_quantile(0.025, static_cast<double>(d.size() - 1)) : 0.0;
      j["paired_diff_vs_full"] = {{"mean", m}, {"lo", m - t * se}, {"hi", m + t * se}};
      diff_cell = fmt::format("{:.4g} [{:.4g}, {:.4g}]", m, m - t * se, m + t * se);
    }
    if (ep.validate_full && ep.planners[static_cast<std::size_t>(p)] == EpisodePlanner::kRule) {
      const nlohmann::json v = validation_json(runs, p, ep, cfg.decision, validation_md);
      for (const auto& [key, value] : v.items()) j[key] = value;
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
  s["ranks"] = comm.size();
  s["host"] = host_name();
  s["resumed"] = resumed;
  s["validate"] = ep.validate_full;
  s["horizon"] = ep.horizon > 0 ? ep.horizon : cfg.decision.tree.horizon;
  s["open_loop"] = to_string(ep.open_loop);
  s["planners"] = planners;
  s["total_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::string md = fmt::format("# ploss episode: {}\n\n{} episodes of at most {} steps, seed {}, N = {}.\n\n", cfg.source,
                               ep.count, ep.steps, ep.seed, cfg.decision.particles);
  md += table;
  md += validation_md;

  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(fmt::format("--out {}: cannot create the directory: {}", o.out, ec.message()));
  write_file_atomic(dir / "steps.csv", steps_csv(runs, state_dim, action_dim, ep.validate_full));
  write_file_atomic(dir / "tables.md", md);
  write_file_atomic(dir / "summary.json", s.dump(2) + "\n");
  fs::remove_all(state, ec);  // the checkpoint is spent: the directory holds the finished episodes
  if (!o.quiet) std::fprintf(stderr, "result: %s\n", (dir / "summary.json").string().c_str());
  return 0;
}

}  // namespace ploss::cli
