#include "ploss/experiment/characterization.hpp"

#include <chrono>
#include <cmath>
#include <fmt/format.h>

#include "ploss/bounds/entropy_analytic.hpp"
#include "ploss/core/error.hpp"
#include "ploss/core/parallel.hpp"

namespace ploss {

void CharacterizationParams::validate() const {
  detail::require(particles >= 2, "belief.particles", fmt::format("must be >= 2, got {}", particles));
  tree.validate();
  simplification.validate(particles);
  bounds.validate();
  detail::require(std::isfinite(delta_step) && delta_step > 0, "characterization.delta_step",
                  fmt::format("must be finite and > 0, got {}", delta_step));
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double sample_sd(const double* v, int m) {
  double mean = 0;
  for (int r = 0; r < m; ++r) mean += v[r];
  mean /= m;
  double ss = 0;
  for (int r = 0; r < m; ++r) ss += (v[r] - mean) * (v[r] - mean);
  return std::sqrt(ss / (m - 1));
}

EntropyBoundParams entropy_bound_params(const Problem& problem) {
  const auto mx = problem.transition.max_log_pdf();
  const auto mz = problem.observation.max_log_pdf();
  detail::require(mx.has_value() && mz.has_value(), "bounds.kind",
                  "entropy_analytic needs transition and observation models with max_log_pdf()");
  return {*mx, *mz};
}

}  // namespace

Characterization characterize(const Problem& problem, const Policy& pi, const Policy& pi_prime,
                              const CharacterizationParams& params, const ProgressFn& progress) {
  const auto t_start = Clock::now();
  params.validate();
  problem.validate();
  const BoundKind kind = params.bounds.kind;
  detail::require(kind != BoundKind::kMinMax || problem.reward.kind == RewardSpec::Kind::kMeanState, "bounds.kind",
                  "minmax bounds hold for the mean_state reward only");
  detail::require(kind != BoundKind::kEntropyAnalytic || problem.reward.kind == RewardSpec::Kind::kEntropy,
                  "bounds.kind", "entropy_analytic bounds hold for the entropy reward only");
  const EntropyBoundParams ebp =
      kind == BoundKind::kEntropyAnalytic ? entropy_bound_params(problem) : EntropyBoundParams{0, 0};

  const int N = params.particles;
  const int m = params.simplification.repetitions;
  const auto& ns = params.simplification.n;
  const int K = static_cast<int>(ns.size());
  const bool op_b = params.simplification.op == SimplificationOperator::kB;
  const std::uint64_t seed = params.seed;
  const int threads = params.threads;
  auto report = [&](const std::string& phase, long long done, long long total) {
    if (progress) progress(phase, done, total);
  };

  Characterization out;
  out.alpha = params.bounds.effective_alpha();
  if (kind == BoundKind::kClt) {
    out.z = params.bounds.z_value();
    out.kappa = clt_kappa(params.simplification.op);
  }
  out.levels.resize(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) out.levels[static_cast<std::size_t>(k)].n = ns[static_cast<std::size_t>(k)];

  rng::Stream prior_stream(seed, rng::Purpose::kPrior);
  const ParticleBelief root = ParticleBelief::sample(problem.prior, N, prior_stream);

  // Per-belief results filled level by level: (b) replicates [p][k][node * m + r] and per-step
  // bounds [p][k][node] (minmax: k = 0 only).
  const long long total_nodes = [&] {
    long long t = 0;
    for (int l = 0; l <= params.tree.horizon; ++l) t += beliefs_at_depth(params.tree, l);
    return t;
  }();
  std::array<std::vector<std::vector<double>>, 2> rep_b, step_lo, step_hi;
  for (int p = 0; p < 2; ++p) {
    if (op_b) rep_b[p].assign(static_cast<std::size_t>(K), std::vector<double>(static_cast<std::size_t>(total_nodes * m)));
    if (kind != BoundKind::kClt) {
      const int kb = kind == BoundKind::kMinMax ? 1 : K;
      step_lo[p].assign(static_cast<std::size_t>(kb), std::vector<double>(static_cast<std::size_t>(total_nodes)));
      step_hi[p].assign(static_cast<std::size_t>(kb), std::vector<double>(static_cast<std::size_t>(total_nodes)));
    }
  }
  double time_visit = 0;
  std::vector<double> time_bounds_shared(static_cast<std::size_t>(K), 0.0);

  auto visit = [&](const TreeLevel& level) {
    const auto t_visit = Clock::now();
    const long long per_tree = static_cast<long long>(level.steps[0]->size());
    auto node_of = [&](long long item, int& p, int& pos) {
      p = item < per_tree ? 0 : 1;
      pos = static_cast<int>(item - p * per_tree);
    };
    // Original rewards, N particles.
    auto t0 = Clock::now();
    detail::parallel_for(2 * per_tree, threads, [&](long long item) {
      int p, pos;
      node_of(item, p, pos);
      const FilterStep& st = (*level.steps[static_cast<std::size_t>(p)])[static_cast<std::size_t>(pos)];
      level.trees[static_cast<std::size_t>(p)]->nodes[static_cast<std::size_t>(level.offset[static_cast<std::size_t>(p)] + pos)].reward =
          problem.reward(st, problem.transition);
    });
    out.time_original_s += seconds_since(t0);
    // (b): m subsampled rewards per belief and n.
    if (op_b) {
      for (int k = 0; k < K; ++k) {
        const int n = ns[static_cast<std::size_t>(k)];
        t0 = Clock::now();
        detail::parallel_for(2 * per_tree, threads, [&](long long item) {
          int p, pos;
          node_of(item, p, pos);
          const int node = level.offset[static_cast<std::size_t>(p)] + pos;
          const FilterStep& st = (*level.steps[static_cast<std::size_t>(p)])[static_cast<std::size_t>(pos)];
          double* dst = rep_b[p][static_cast<std::size_t>(k)].data() + static_cast<std::size_t>(node) * m;
          for (int r = 0; r < m; ++r) {
            const auto idx = subsample_indices(N, n, seed, p, node, r);
            dst[r] = problem.reward(subsample_step(st, idx), problem.transition);
          }
        });
        out.levels[static_cast<std::size_t>(k)].time_simplified_s += seconds_since(t0);
      }
    }
    // Per-step probability-one bounds.
    if (kind == BoundKind::kMinMax) {
      t0 = Clock::now();
      detail::parallel_for(2 * per_tree, threads, [&](long long item) {
        int p, pos;
        node_of(item, p, pos);
        const int node = level.offset[static_cast<std::size_t>(p)] + pos;
        const auto b = mean_state_minmax((*level.steps[static_cast<std::size_t>(p)])[static_cast<std::size_t>(pos)],
                                         problem.reward.vector);
        step_lo[p][0][static_cast<std::size_t>(node)] = b.lower;
        step_hi[p][0][static_cast<std::size_t>(node)] = b.upper;
      });
      const double dt = seconds_since(t0);
      for (auto& t : time_bounds_shared) t += dt;
    } else if (kind == BoundKind::kEntropyAnalytic) {
      for (int k = 0; k < K; ++k) {
        const int n = ns[static_cast<std::size_t>(k)];
        t0 = Clock::now();
        detail::parallel_for(2 * per_tree, threads, [&](long long item) {
          int p, pos;
          node_of(item, p, pos);
          const int node = level.offset[static_cast<std::size_t>(p)] + pos;
          const FilterStep& st = (*level.steps[static_cast<std::size_t>(p)])[static_cast<std::size_t>(pos)];
          // The subset of replicate 0: for (b) the very subset of the simplified reward.
          const auto idx = subsample_indices(N, n, seed, p, node, 0);
          const auto hb = entropy_bounds(st, idx, problem.transition, ebp);
          step_lo[p][static_cast<std::size_t>(k)][static_cast<std::size_t>(node)] = -hb.upper;  // rho = -H
          step_hi[p][static_cast<std::size_t>(k)][static_cast<std::size_t>(node)] = -hb.lower;
        });
        out.levels[static_cast<std::size_t>(k)].time_bounds_s += seconds_since(t0);
      }
    }
    time_visit += seconds_since(t_visit);
    report("tree", level.depth, params.tree.horizon);
  };

  const auto t_tree = Clock::now();
  auto trees = build_coupled_trees(problem, pi, pi_prime, root, params.tree, seed, visit, threads);
  out.time_tree_s = seconds_since(t_tree) - time_visit;
  for (const auto& t : trees)
    for (const auto& node : t.nodes)
      if (node.depth > 0) out.tree_counters.add(node.report);

  const int P = trees[0].leaf_count();
  out.pairs = P;
  // Original returns, once for every n.
  std::array<std::vector<double>, 2> g;
  std::array<std::vector<std::vector<int>>, 2> paths;
  for (int p = 0; p < 2; ++p) {
    for (int i = 0; i < P; ++i) {
      g[p].push_back(trees[p].original_return(i));
      paths[p].push_back(trees[p].path(i));
    }
  }

  for (int k = 0; k < K; ++k) {
    LevelResult& lr = out.levels[static_cast<std::size_t>(k)];
    const int n = lr.n;
    // Replicated simplified returns R[p][i * m + r].
    std::array<std::vector<double>, 2> R;
    for (auto& v : R) v.assign(static_cast<std::size_t>(P) * m, 0.0);
    if (op_b) {
      for (int p = 0; p < 2; ++p)
        for (int i = 0; i < P; ++i)
          for (int r = 0; r < m; ++r) {
            double s = 0;
            for (int node : paths[p][static_cast<std::size_t>(i)]) s += rep_b[p][static_cast<std::size_t>(k)][static_cast<std::size_t>(node) * m + r];
            R[p][static_cast<std::size_t>(i) * m + r] = s;
          }
    } else {
      const auto t0 = Clock::now();
      const ParticleBelief root_n = simplified_root(root, n, seed);
      std::vector<FilterCounters> counters(static_cast<std::size_t>(2 * P));
      detail::parallel_for(2LL * P, threads, [&](long long item) {
        const int p = item < P ? 0 : 1;
        const int i = static_cast<int>(item - p * P);
        std::vector<Vector> actions, observations;
        for (int node : paths[p][static_cast<std::size_t>(i)]) {
          actions.push_back(trees[p].nodes[static_cast<std::size_t>(node)].action);
          observations.push_back(trees[p].nodes[static_cast<std::size_t>(node)].observation);
        }
        for (int r = 0; r < m; ++r) {
          rng::Stream s(seed, rng::Purpose::kReplicate,
                        {static_cast<std::uint64_t>(p), static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(n),
                         static_cast<std::uint64_t>(r)});
          double sum = 0;
          for (double rho : simplified_rewards_along(problem, root_n, actions, observations, s,
                                                     &counters[static_cast<std::size_t>(item)]))
            sum += rho;
          R[p][static_cast<std::size_t>(i) * m + r] = sum;
        }
        if (progress && omp_get_thread_num() == 0) {
          // Progress from the master thread only: callbacks are not thread-safe.
          report(fmt::format("simplified n={}", n), item + 1, 2LL * P);
        }
      });
      for (const auto& c : counters) {
        lr.simplified_counters.updates += c.updates;
        lr.simplified_counters.resampled += c.resampled;
        lr.simplified_counters.likelihood_underflow += c.likelihood_underflow;
        lr.simplified_counters.no_support += c.no_support;
        lr.simplified_counters.ess_collapse += c.ess_collapse;
      }
      lr.time_simplified_s += seconds_since(t0);
    }
    // Bounds and losses per pair.
    const auto t_b = Clock::now();
    lr.pairs.resize(static_cast<std::size_t>(P));
    for (int i = 0; i < P; ++i) {
      PairSample& s = lr.pairs[static_cast<std::size_t>(i)];
      std::array<double, 2> gs{}, se{}, lo{}, hi{};
      for (int p = 0; p < 2; ++p) {
        const double* rep = R[p].data() + static_cast<std::size_t>(i) * m;
        gs[p] = rep[0];
        se[p] = sample_sd(rep, m);
        if (kind == BoundKind::kClt) {
          const auto b = clt_bounds(gs[p], se[p], out.kappa, out.z);
          lo[p] = b.lower;
          hi[p] = b.upper;
        } else {
          const std::size_t kb = kind == BoundKind::kMinMax ? 0 : static_cast<std::size_t>(k);
          for (int node : paths[p][static_cast<std::size_t>(i)]) {
            lo[p] += step_lo[p][kb][static_cast<std::size_t>(node)];
            hi[p] += step_hi[p][kb][static_cast<std::size_t>(node)];
          }
        }
      }
      s.g = g[0][static_cast<std::size_t>(i)];
      s.g_prime = g[1][static_cast<std::size_t>(i)];
      s.g_simpl = gs[0];
      s.g_simpl_prime = gs[1];
      s.se = se[0];
      s.se_prime = se[1];
      s.l = lo[0];
      s.u = hi[0];
      s.l_prime = lo[1];
      s.u_prime = hi[1];
      s.loss = ploss_value(s.g, s.g_prime, s.g_simpl, s.g_simpl_prime);
      s.loss_bound = pbloss_value(s.g_simpl, s.l, s.u, s.g_simpl_prime, s.l_prime, s.u_prime);
    }
    lr.time_bounds_s += seconds_since(t_b) + time_bounds_shared[static_cast<std::size_t>(k)];
    // The characterization.
    std::vector<double> Ls, Lb, gsv, gsp, gv, gp, l0, u0, l1, u1;
    for (const auto& s : lr.pairs) {
      Ls.push_back(s.loss);
      Lb.push_back(s.loss_bound);
      gsv.push_back(s.g_simpl);
      gsp.push_back(s.g_simpl_prime);
      gv.push_back(s.g);
      gp.push_back(s.g_prime);
      l0.push_back(s.l);
      u0.push_back(s.u);
      l1.push_back(s.l_prime);
      u1.push_back(s.u_prime);
    }
    lr.tdf = tdf_curve(Ls, Lb, out.alpha, params.delta_step);
    lr.delta_star = delta_star(gsv, gsp);
    auto at = [&](double delta, double& pl, double& pb, double& beta) {
      pl = tail_fraction(Ls, delta);
      pb = tail_fraction(Lb, delta);
      beta = beta_bound(pb, out.alpha);
    };
    at(0.5 * lr.delta_star, lr.ploss_tdf_half, lr.pbloss_tdf_half, lr.beta_half);
    at(lr.delta_star, lr.ploss_tdf_star, lr.pbloss_tdf_star, lr.beta_star);
    at(0.0, lr.ploss_tdf_zero, lr.pbloss_tdf_zero, lr.beta_zero);
    lr.coverage = coverage(gv, l0, u0);
    lr.coverage_prime = coverage(gp, l1, u1);
    lr.bound_dominates = fraction_bound_dominates(Ls, Lb);
    lr.speedup_predicted = static_cast<double>(N) * N / (static_cast<double>(n) * n * m);
    lr.speedup_measured = lr.time_simplified_s > 0 ? out.time_original_s / lr.time_simplified_s : 0.0;
    report("characterization", k + 1, K);
  }
  out.time_total_s = seconds_since(t_start);
  return out;
}

}  // namespace ploss
