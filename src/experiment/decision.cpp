#include "ploss/experiment/decision.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>

#include "ploss/bounds/entropy_analytic.hpp"
#include "ploss/core/error.hpp"
#include "ploss/core/distributed.hpp"

namespace ploss {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
std::size_t ix(long long v) { return static_cast<std::size_t>(v); }

}  // namespace

double project(std::span<const double> returns, Projection phi, double cvar_level) {
  detail::require(!returns.empty(), "project", "no returns");
  if (phi == Projection::kExpectation) {
    double s = 0;
    for (double v : returns) s += v;
    return s / static_cast<double>(returns.size());
  }
  detail::require(cvar_level > 0 && cvar_level <= 1, "decision.cvar_level",
                  fmt::format("must be in (0, 1], got {}", cvar_level));
  std::vector<double> v(returns.begin(), returns.end());
  const auto k = static_cast<std::size_t>(std::ceil(cvar_level * static_cast<double>(v.size()) - 1e-9));
  const std::size_t kk = std::max<std::size_t>(1, std::min(k, v.size()));
  std::partial_sort(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(kk), v.end());
  double s = 0;
  for (std::size_t i = 0; i < kk; ++i) s += v[i];
  return s / static_cast<double>(kk);
}

LevelDecision decide_level(const LevelSamples& s, Projection phi, double cvar_level, double delta, double risk,
                           double alpha) {
  const std::size_t K = s.g_simpl.size();
  detail::require(K >= 2 && s.lower.size() == K && s.upper.size() == K, "decide_level", "needs >= 2 candidates");
  const std::size_t P = s.g_simpl[0].size();
  for (std::size_t k = 0; k < K; ++k)
    detail::require(s.g_simpl[k].size() == P && s.lower[k].size() == P && s.upper[k].size() == P && P > 0,
                    "decide_level", "every candidate needs the same number of histories");
  LevelDecision d;
  d.objective.resize(K);
  for (std::size_t k = 0; k < K; ++k) d.objective[k] = project(s.g_simpl[k], phi, cvar_level);
  d.chosen = static_cast<int>(std::max_element(d.objective.begin(), d.objective.end()) - d.objective.begin());
  const std::size_t c = ix(d.chosen);
  d.pbloss_tdf.assign(K, 0.0);
  d.beta.assign(K, 0.0);
  std::vector<double> lb(P);
  for (std::size_t k = 0; k < K; ++k) {
    if (k == c) continue;
    for (std::size_t i = 0; i < P; ++i)
      lb[i] = pbloss_value(s.g_simpl[c][i], s.lower[c][i], s.upper[c][i], s.g_simpl[k][i], s.lower[k][i], s.upper[k][i]);
    d.pbloss_tdf[k] = tail_fraction(lb, delta);
    d.beta[k] = beta_bound(d.pbloss_tdf[k], alpha);
    d.beta_union += d.beta[k];
  }
  d.accepted = d.beta_union <= risk;
  return d;
}

void DecisionParams::validate_params() const {
  detail::require(particles >= 2, "belief.particles", fmt::format("must be >= 2, got {}", particles));
  tree.validate();
  detail::require(!levels.empty(), "decision.levels", "needs at least one level");
  for (std::size_t k = 0; k < levels.size(); ++k) {
    detail::require(levels[k] >= 2 && levels[k] <= particles, "decision.levels",
                    fmt::format("entry {} is {}; each n must be in [2, N = {}]", k, levels[k], particles));
    detail::require(k == 0 || levels[k] > levels[k - 1], "decision.levels", "must be strictly increasing (cheapest first)");
  }
  detail::require(repetitions >= 2, "simplification.repetitions", fmt::format("must be >= 2, got {}", repetitions));
  bounds.validate();
  detail::require(cvar_level > 0 && cvar_level <= 1, "decision.cvar_level", fmt::format("must be in (0, 1], got {}", cvar_level));
  detail::require(std::isfinite(delta) && delta >= 0, "decision.delta", fmt::format("must be finite and >= 0, got {}", delta));
  detail::require(risk > 0 && risk < 1, "decision.risk", fmt::format("must be in (0, 1), got {}", risk));
}

Decision decide(const Problem& problem, const std::vector<Policy>& candidates, const DecisionParams& params,
                const ProgressFn& progress, const std::atomic<bool>* cancel, const Communicator* communicator) {
  const Communicator& comm = communicator ? *communicator : serial_communicator();
  const auto t_start = Clock::now();
  params.validate_params();
  problem.validate();
  const int K = static_cast<int>(candidates.size());
  detail::require(K >= 2, "policy.candidates", fmt::format("needs at least 2 candidates, got {}", K));
  const BoundKind kind = params.bounds.kind;
  detail::require(kind != BoundKind::kMinMax || problem.reward.kind == RewardSpec::Kind::kMeanState, "bounds.kind",
                  "minmax bounds hold for the mean_state reward only");
  detail::require(kind != BoundKind::kEntropyAnalytic || problem.reward.kind == RewardSpec::Kind::kEntropy,
                  "bounds.kind", "entropy_analytic bounds hold for the entropy reward only");
  EntropyBoundParams ebp{0, 0};
  if (kind == BoundKind::kEntropyAnalytic) {
    const auto mx = problem.transition.max_log_pdf();
    const auto mz = problem.observation.max_log_pdf();
    detail::require(mx && mz, "bounds.kind", "entropy_analytic needs models with max_log_pdf()");
    ebp = {*mx, *mz};
  }
  const int N = params.particles, m = params.repetitions;
  const int NL = static_cast<int>(params.levels.size());
  const bool op_b = params.op == SimplificationOperator::kB;
  const std::uint64_t seed = params.seed;
  const int threads = params.threads;
  auto report = [&](const std::string& phase, long long d, long long t) {
    if (progress) progress(phase, d, t);
  };

  Decision out;
  LoadBalance balance;  // the ranks' shares, learnt loop by loop
  out.delta = params.delta;
  out.risk = params.risk;
  for (const auto& c : candidates) out.names.push_back(c.name());

  rng::Stream prior_stream(seed, rng::Purpose::kPrior);
  const ParticleBelief root = ParticleBelief::sample(problem.prior, N, prior_stream);

  long long total_nodes = 0;
  for (int l = 0; l <= params.tree.horizon; ++l) total_nodes += beliefs_at_depth(params.tree, l);
  // Per-belief work while the steps are alive: original rewards (when validating), (b)'s
  // replicates for every level, the probability-one per-step bounds.
  std::vector<std::vector<std::vector<double>>> rep_b(ix(K)), lo(ix(K)), hi(ix(K));
  for (int p = 0; p < K; ++p) {
    if (op_b) rep_b[ix(p)].assign(ix(NL), std::vector<double>(ix(total_nodes * m)));
    if (kind != BoundKind::kClt) {
      const int kb = kind == BoundKind::kMinMax ? 1 : NL;
      lo[ix(p)].assign(ix(kb), std::vector<double>(ix(total_nodes)));
      hi[ix(p)].assign(ix(kb), std::vector<double>(ix(total_nodes)));
    }
  }
  double time_original = 0, time_in_visit = 0, estimate_per_belief = -1;
  std::vector<double> time_level(ix(NL), 0.0);
  bool have_original = false;

  auto per_belief = [&](const TreeLevel& level, bool originals_only) {
    const long long per_tree = static_cast<long long>(level.steps[0]->size());
    auto locate = [&](long long item, int& p, int& pos, int& node) {
      p = static_cast<int>(item / per_tree);
      pos = static_cast<int>(item % per_tree);
      node = level.offset[ix(p)] + pos;
    };
    auto step_at = [&](int p, int pos) -> const FilterStep& { return (*level.steps[ix(p)])[ix(pos)]; };
    auto scatter_bounds = [&](std::size_t kb, const std::vector<double>& b) {
      for (long long item = 0; item < K * per_tree; ++item) {
        int p, pos, node;
        locate(item, p, pos, node);
        lo[ix(p)][kb][ix(node)] = b[2 * ix(item)];
        hi[ix(p)][kb][ix(node)] = b[2 * ix(item) + 1];
      }
    };
    if (params.validate || originals_only) {
      const auto t0 = Clock::now();
      const auto rewards = distributed_for(comm, K * per_tree, 1, threads, [&](long long item, double* o) {
        int p, pos, node;
        locate(item, p, pos, node);
        o[0] = problem.reward(step_at(p, pos), problem.transition);
      }, cancel, &out.work, {}, &balance);
      for (long long item = 0; item < K * per_tree; ++item) {
        int p, pos, node;
        locate(item, p, pos, node);
        level.trees[ix(p)]->nodes[ix(node)].reward = rewards[ix(item)];
      }
      time_original += seconds_since(t0);
    } else if (level.depth == 1) {
      // Estimate the cost of an N-particle evaluation from a few depth-1 beliefs.
      const long long sample = std::min<long long>(4, per_tree);
      const auto t0 = Clock::now();
      for (long long k = 0; k < sample; ++k) (void)problem.reward(step_at(0, static_cast<int>(k)), problem.transition);
      estimate_per_belief = seconds_since(t0) / static_cast<double>(sample);
    }
    if (originals_only) return;
    for (int lv = 0; lv < NL && op_b; ++lv) {
      const int n = params.levels[ix(lv)];
      const auto t0 = Clock::now();
      const auto reps = distributed_for(comm, K * per_tree, m, threads, [&](long long item, double* o) {
        int p, pos, node;
        locate(item, p, pos, node);
        for (int r = 0; r < m; ++r)
          o[r] = problem.reward(subsample_step(step_at(p, pos), subsample_indices(N, n, seed, p, node, r)),
                                problem.transition);
      }, cancel, &out.work, {}, &balance);
      for (long long item = 0; item < K * per_tree; ++item) {
        int p, pos, node;
        locate(item, p, pos, node);
        std::copy_n(reps.data() + ix(item) * ix(m), m, rep_b[ix(p)][ix(lv)].data() + ix(node) * ix(m));
      }
      time_level[ix(lv)] += seconds_since(t0);
    }
    if (kind == BoundKind::kMinMax) {
      const auto b = distributed_for(comm, K * per_tree, 2, threads, [&](long long item, double* o) {
        int p, pos, node;
        locate(item, p, pos, node);
        const auto mb = mean_state_minmax(step_at(p, pos), problem.reward.vector);
        o[0] = mb.lower;
        o[1] = mb.upper;
      }, cancel, &out.work, {}, &balance);
      scatter_bounds(0, b);
    } else if (kind == BoundKind::kEntropyAnalytic) {
      for (int lv = 0; lv < NL; ++lv) {
        const int n = params.levels[ix(lv)];
        const auto t0 = Clock::now();
        const auto b = distributed_for(comm, K * per_tree, 2, threads, [&](long long item, double* o) {
          int p, pos, node;
          locate(item, p, pos, node);
          const auto eb = entropy_bounds(step_at(p, pos), subsample_indices(N, n, seed, p, node, 0), problem.transition, ebp);
          o[0] = -eb.upper;
          o[1] = -eb.lower;
        }, cancel, &out.work, {}, &balance);
        scatter_bounds(ix(lv), b);
        time_level[ix(lv)] += seconds_since(t0);
      }
    }
  };

  const auto t_tree = Clock::now();
  auto forest = build_coupled_forest(problem, candidates, root, params.tree, seed, [&](const TreeLevel& level) {
    const auto t0 = Clock::now();
    per_belief(level, false);
    time_in_visit += seconds_since(t0);
    report("tree", level.depth, params.tree.horizon);
  }, threads);
  out.time_tree_s = seconds_since(t_tree) - time_in_visit;
  have_original = params.validate;
  const int P = forest[0].leaf_count();
  std::vector<std::vector<std::vector<int>>> paths(ix(K));
  for (int p = 0; p < K; ++p)
    for (int i = 0; i < P; ++i) paths[ix(p)].push_back(forest[ix(p)].path(i));

  // The levels, cheapest first; the trees are reused by every one.
  const double alpha = params.bounds.effective_alpha();
  const double kappa = clt_kappa(params.op);
  const double z = kind == BoundKind::kClt ? params.bounds.z_value() : 0.0;
  LevelSamples accepted_samples;
  for (int lv = 0; lv < NL; ++lv) {
    const int n = params.levels[ix(lv)];
    const auto t0 = Clock::now();
    std::vector<std::vector<double>> R(ix(K), std::vector<double>(ix(P) * ix(m)));
    if (op_b) {
      for (int p = 0; p < K; ++p)
        for (int i = 0; i < P; ++i)
          for (int r = 0; r < m; ++r) {
            double s = 0;
            for (int node : paths[ix(p)][ix(i)]) s += rep_b[ix(p)][ix(lv)][ix(node) * ix(m) + ix(r)];
            R[ix(p)][ix(i) * ix(m) + ix(r)] = s;
          }
    } else {
      const ParticleBelief root_n = simplified_root(root, n, seed);
      const auto vals = distributed_for(comm, static_cast<long long>(K) * P, m, threads, [&](long long item, double* o) {
        const int p = static_cast<int>(item / P), i = static_cast<int>(item % P);
        simplified_returns_a(problem, root_n, forest[ix(p)], paths[ix(p)][ix(i)], seed, p, i, m, o);
      }, cancel, &out.work, {}, &balance);
      for (long long item = 0; item < static_cast<long long>(K) * P; ++item) {
        const int p = static_cast<int>(item / P), i = static_cast<int>(item % P);
        std::copy_n(vals.data() + ix(item) * ix(m), m, R[ix(p)].data() + ix(i) * ix(m));
      }
    }
    LevelSamples ls;
    ls.g_simpl.assign(ix(K), std::vector<double>(ix(P)));
    ls.lower = ls.upper = ls.g_simpl;
    for (int p = 0; p < K; ++p) {
      for (int i = 0; i < P; ++i) {
        const double* rep = R[ix(p)].data() + ix(i) * ix(m);
        ls.g_simpl[ix(p)][ix(i)] = rep[0];
        if (kind == BoundKind::kClt) {
          const auto b = clt_bounds(rep[0], replicate_sd(rep, m), kappa, z);
          ls.lower[ix(p)][ix(i)] = b.lower;
          ls.upper[ix(p)][ix(i)] = b.upper;
        } else {
          const std::size_t kb = kind == BoundKind::kMinMax ? 0 : ix(lv);
          double l = 0, u = 0;
          for (int node : paths[ix(p)][ix(i)]) {
            l += lo[ix(p)][kb][ix(node)];
            u += hi[ix(p)][kb][ix(node)];
          }
          ls.lower[ix(p)][ix(i)] = l;
          ls.upper[ix(p)][ix(i)] = u;
        }
      }
    }
    LevelDecision d = decide_level(ls, params.projection, params.cvar_level, params.delta, params.risk, alpha);
    d.n = n;
    d.time_s = time_level[ix(lv)] + seconds_since(t0);
    out.levels.push_back(d);
    report("levels", lv + 1, NL);
    if (d.accepted) {
      out.guaranteed = true;
      out.chosen = d.chosen;
      out.n = n;
      out.objectives = d.objective;
      out.beta = d.beta;
      out.beta_union = d.beta_union;
      accepted_samples = std::move(ls);
      break;
    }
  }
  out.tree_reuse_saved_s = out.time_tree_s * static_cast<double>(out.levels.size() > 0 ? out.levels.size() - 1 : 0);

  // Original returns: for the fall-back to N and for validation.
  auto original_returns = [&]() {
    if (!have_original) {
      const auto t0 = Clock::now();
      auto again = build_coupled_forest(problem, candidates, root, params.tree, seed,
                                        [&](const TreeLevel& level) { per_belief(level, true); }, threads);
      forest = std::move(again);
      have_original = true;
      (void)t0;
    }
    std::vector<std::vector<double>> g(ix(K), std::vector<double>(ix(P)));
    for (int p = 0; p < K; ++p)
      for (int i = 0; i < P; ++i) g[ix(p)][ix(i)] = forest[ix(p)].original_return(i);
    return g;
  };
  std::vector<std::vector<double>> g;
  if (!out.guaranteed) {
    // No level met the risk: decide with all N particles (no simplification, nothing to lose).
    g = original_returns();
    out.n = N;
    out.objectives.resize(ix(K));
    for (int p = 0; p < K; ++p) out.objectives[ix(p)] = project(g[ix(p)], params.projection, params.cvar_level);
    out.chosen = static_cast<int>(std::max_element(out.objectives.begin(), out.objectives.end()) - out.objectives.begin());
    out.beta.assign(ix(K), 0.0);
    out.beta_union = out.levels.empty() ? 0.0 : out.levels.back().beta_union;
  }
  out.time_decision_s = seconds_since(t_start) - (params.validate && out.guaranteed ? time_original : 0.0);
  if (params.validate || !out.guaranteed) {
    out.time_full_estimate_s = out.time_tree_s + time_original;
    out.time_full_measured = true;
  } else {
    out.time_full_estimate_s =
        out.time_tree_s + std::max(0.0, estimate_per_belief) * static_cast<double>(K) * static_cast<double>(total_nodes - 1);
  }
  if (params.validate) {
    if (g.empty()) g = original_returns();
    out.validated = true;
    out.original_objectives.resize(ix(K));
    for (int p = 0; p < K; ++p) out.original_objectives[ix(p)] = project(g[ix(p)], params.projection, params.cvar_level);
    out.original_best = static_cast<int>(std::max_element(out.original_objectives.begin(), out.original_objectives.end()) -
                                         out.original_objectives.begin());
    if (out.guaranteed) {
      const std::size_t c = ix(out.chosen);
      int exceed = 0;
      for (int i = 0; i < P; ++i) {
        double worst = 0;
        for (int k = 0; k < K; ++k) {
          if (ix(k) == c) continue;
          worst = std::max(worst, ploss_value(g[c][ix(i)], g[ix(k)][ix(i)], accepted_samples.g_simpl[c][ix(i)],
                                              accepted_samples.g_simpl[ix(k)][ix(i)]));
        }
        exceed += worst > params.delta;
      }
      out.actual_loss_tdf_union = static_cast<double>(exceed) / P;
    }
    out.speedup = out.time_decision_s > 0 ? out.time_full_estimate_s / out.time_decision_s : 0.0;
  }
  return out;
}

}  // namespace ploss
