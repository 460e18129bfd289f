// PFT-DPW (search/pft.hpp) on scenario 1's beacon world: simulations per second by reward mode
// and C, against a plain reference of the same search (full rewards computed by a naive
// double loop with std::exp, parallel over j from 2^16 terms as the library's kernel). Figures and commands: docs/PERFORMANCE.md.
//   ./build/ci/bench/ploss_pft_bench                      (C = 200 and 1000, 2 threads)
//   ./build/ci/bench/ploss_pft_bench --benchmark_filter='/1000/'
// Arguments /C/mode/threads, mode 0 full, 1 bounds (the subset bounds), 2 simplified (n = C / 8), 3 plain.
// Counters: it/s (simulations per second of wall time), reward_frac (share of the search in the
// rewards), exact (rewards on all C particles per simulation).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>
#include <vector>

#include <ploss/ploss.hpp>

namespace {
using namespace ploss;

Vector v2(double x, double y) {
  Vector a(2);
  a << x, y;
  return a;
}

// The Boers entropy as a plain double loop: the beacon world's motion x' = x + a + N(0, 0.1 I).
double plain_entropy(const FilterStep& step) {
  const auto& X = step.prior.particles();
  const auto& Y = step.posterior.particles();
  const Eigen::VectorXd& w = step.prior.weights();
  const Eigen::VectorXd& wp = step.posterior.weights();
  const int n = step.prior.size();
  const double s2 = 0.1, log_norm = -std::log(2 * M_PI * s2);
  std::vector<double> ls(static_cast<std::size_t>(n));
  // In parallel from 2^16 terms, as the library's kernel (a team per call costs more below).
#pragma omp parallel for schedule(static) if (static_cast<double>(n) * n >= 65536.0)
  for (int j = 0; j < n; ++j) {
    double sum = 0;
    for (int i = 0; i < n; ++i) {
      const double dx = Y(j, 0) - X(i, 0) - step.action[0], dy = Y(j, 1) - X(i, 1) - step.action[1];
      sum += w[i] * std::exp(log_norm - (dx * dx + dy * dy) / (2 * s2));
    }
    ls[static_cast<std::size_t>(j)] = std::log(sum);
  }
  double h = step.log_evidence;
  for (int j = 0; j < n; ++j)
    if (wp[j] > 0) h -= wp[j] * (step.log_likelihood[j] + ls[static_cast<std::size_t>(j)]);
  return h;
}

void BM_Pft(benchmark::State& state) {
  const int C = static_cast<int>(state.range(0));
  const int mode = static_cast<int>(state.range(1));
  const int threads = static_cast<int>(state.range(2));
  Problem problem = beacon_scenario1().problem;
  PftParams p;
  p.iterations = 200;
  p.depth = 4;
  p.exploration = 5.0;
  p.k_action = 4;
  p.k_observation = 3;
  p.alpha_observation = 0.3;
  p.particles = C;
  p.subset = C / 8;
  p.actions = {v2(1, 0), v2(0, 1), v2(-1, 0), v2(0, -1)};
  p.reward_mode = mode == 1 ? PftRewardMode::kBounds : mode == 2 ? PftRewardMode::kSimplified : PftRewardMode::kFull;
  p.bounds = PftBounds::kSubset;  // the local bounds on this world: every reward exact at once (docs/PERFORMANCE.md)
  if (mode == 3) problem.reward = RewardSpec::custom_reward([](const FilterStep& s) { return -plain_entropy(s); });
  rng::Stream s(1, rng::Purpose::kPrior);
  const ParticleBelief root = ParticleBelief::sample(problem.prior, C, s);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);  // the plain reference's loop
  double sims = 0, reward_s = 0, search_s = 0, exact = 0;
  for (auto _ : state) {
    const PftResult r = pft_search(problem, root, p, threads);
    sims += r.stats.iterations;
    reward_s += r.stats.reward_s;
    search_s += r.stats.time_s;
    exact += static_cast<double>(r.stats.exact_rewards);
    benchmark::DoNotOptimize(r.chosen);
  }
  omp_set_num_threads(saved);
  state.counters["it/s"] = benchmark::Counter(sims, benchmark::Counter::kIsRate);
  state.counters["reward_frac"] = reward_s / search_s;
  state.counters["exact"] = exact / sims;
}

}  // namespace

BENCHMARK(BM_Pft)
    ->ArgsProduct({{200, 1000}, {0, 1, 2, 3}, {2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);

BENCHMARK_MAIN();
