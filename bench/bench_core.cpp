// Benchmarks of the core (figures and the commands that made them: docs/PERFORMANCE.md).
//   ./build/default/bench/ploss_bench                                  everything (~2 minutes)
//   ./build/default/bench/ploss_bench --benchmark_filter='Probe|Entropy/1500'
//
// Arguments are /N/threads (OpenMP threads of the kernel). Multi-threaded benchmarks report real
// (wall) time; "evals/s" counts kernel terms N^2 per second of wall time.
//   BM_KernelProbe       N^2 isotropic 2-D Gaussian kernel evaluations, same Highway Exp and
//                        dispatch as the entropy, no entropy logic (no weights, max, log)
//   BM_ParticleEntropy   H for one filter step of N particles (double, the default)
//   BM_ParticleEntropyF32  the same with KernelPrecision::kFloat
//   BM_KernelReference   the scalar std::exp kernel that the SIMD one replaced
//   BM_FilterStep        one psi_st step through the type-erased models of the CLI
//   BM_FilterStepInto    the same into reused storage (particle_filter_step_into), as the
//                        simplified path calls it: no allocation, the per-step fixed costs
//   BM_SimplifiedHistory one history's m = 50 simplified returns (12 steps each), scenario 1,
//                        one replicate after the other (simplified_rewards_along)
//   BM_SimplifiedHistoryBatched the same through simplified_returns_a (replicates together)
//   BM_SubsetsB          one belief's m = 50 (b) subsampled rewards (N = 1500), scenario 1, one
//                        subsample_indices + subsample_step + reward per subset (main's path)
//   BM_SubsetsBBatched   the same through simplified_rewards_b (subsets together, reused storage)
//   BM_StepLogPdf / BM_StepResample / BM_StepWeigh  the parts of BM_FilterStepInto that are not
//                        draws: the beacon log_pdf_n of N particles, resample_for_step_into of a
//                        posterior (one uniform, the indices, the gather), weigh
//   BM_StreamNormal(s)   N standard normals: N calls of Stream::normal, or one Stream::normals
#include <benchmark/benchmark.h>
#include <omp.h>

#include <vector>

#include <ploss/ploss.hpp>

#include "reward/kernel_hooks.hpp"  // the reference kernel, the probe, exp_nonpositive (not installed)

namespace {
using namespace ploss;

Vector vec2(double a, double b) {
  Vector v(2);
  v << a, b;
  return v;
}

BeaconObservation beacons() {
  BeaconObservationParams p;
  p.beacons = beacon_layout(false);
  p.w = 0.1;
  return BeaconObservation(p);
}

// One filter step of scenario 1's first depth: N particles uniform on the unit square, moved by
// (1, 0), observed near (1.5, 0.5).
FilterStep make_step(int n) {
  const LinearGaussianMotion motion(2, 0.1);
  rng::Stream s(1, rng::Purpose::kPrior);
  const auto b = ParticleBelief::sample(UniformBoxPrior(vec2(0, 0), vec2(1, 1)), n, s);
  return particle_filter_step(b, vec2(1, 0), vec2(1.5, 0.5), motion, beacons(), s);
}

// Sets OpenMP's thread count for one benchmark and restores it afterwards.
struct Threads {
  explicit Threads(int t) : saved(omp_get_max_threads()) { omp_set_num_threads(t); }
  ~Threads() { omp_set_num_threads(saved); }
  int saved;
};

void evals_counter(benchmark::State& state, int n) {
  state.counters["evals/s"] = benchmark::Counter(double(n) * n, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(detail::kernel_simd_target());
}

void BM_KernelProbe(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Threads th(static_cast<int>(state.range(1)));
  const FilterStep step = make_step(n);
  Eigen::MatrixXd means = step.prior.particles();
  means.col(0).array() += 1.0;  // the means x_i + a: the same distances as the entropy's
  Eigen::VectorXd out(n);
  for (auto _ : state) {
    detail::gaussian_kernel_probe(step.posterior.particles(), means, 0.1, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  evals_counter(state, n);
}

template <KernelPrecision P>
void BM_Entropy(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Threads th(static_cast<int>(state.range(1)));
  const LinearGaussianMotion motion(2, 0.1);
  const FilterStep step = make_step(n);
  for (auto _ : state) benchmark::DoNotOptimize(particle_entropy(step, motion, P));
  evals_counter(state, n);
}

void BM_ParticleEntropy(benchmark::State& state) { BM_Entropy<KernelPrecision::kDouble>(state); }
void BM_ParticleEntropyF32(benchmark::State& state) { BM_Entropy<KernelPrecision::kFloat>(state); }

void BM_KernelReference(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Threads th(static_cast<int>(state.range(1)));
  const FilterStep step = make_step(n);
  Eigen::MatrixXd means = step.prior.particles();
  means.col(0).array() += 1.0;
  const Eigen::VectorXd lw = step.prior.log_weights();
  Eigen::VectorXd out(n);
  for (auto _ : state) {
    detail::isotropic_kernel_log_sums_reference(means, lw, step.posterior.particles(), 0.1, out);
    benchmark::DoNotOptimize(out.data());
  }
  evals_counter(state, n);
}

void entropy_args(benchmark::internal::Benchmark* b) {
  for (int n : {25, 100, 175}) b->Args({n, 1});  // the simplified path's sizes (never threaded)
  for (int t : {1, 2})
    for (int n : {250, 500, 1000, 1500, 2000, 4000}) b->Args({n, t});
}

BENCHMARK(BM_KernelProbe)->Args({1500, 1})->Args({1500, 2})->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ParticleEntropy)->Apply(entropy_args)->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ParticleEntropyF32)->Args({1500, 1})->Args({1500, 2})->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_KernelReference)->Args({1500, 1})->Args({1500, 2})->UseRealTime()->Unit(benchmark::kMicrosecond);

// One filter step through the type-erased models (AnyTransition / AnyObservation), as the CLI's
// Problem runs it: 25 and 175 are the simplified path's extremes, 1500 the trees'.
void BM_FilterStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Scenario sc = beacon_scenario1();
  const Problem& pr = sc.problem;
  rng::Stream ps(2, rng::Purpose::kPrior);
  const auto b = ParticleBelief::sample(pr.prior, n, ps);
  std::uint64_t k = 0;
  for (auto _ : state) {
    rng::Stream s(2, rng::Purpose::kTransition, {0, k++});
    benchmark::DoNotOptimize(
        particle_filter_step(b, vec2(1, 0), vec2(1.5, 0.5), pr.transition, pr.observation, s, pr.filter));
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_FilterStep)->Arg(25)->Arg(175)->Arg(1500)->Unit(benchmark::kMicrosecond);

// BM_FilterStep into one FilterStep reused across iterations (the simplified path's
// particle_filter_step_into, whose storage is reused across steps): the step without its
// allocations.
void BM_FilterStepInto(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Scenario sc = beacon_scenario1();
  const Problem& pr = sc.problem;
  rng::Stream ps(2, rng::Purpose::kPrior);
  const auto b = ParticleBelief::sample(pr.prior, n, ps);
  const Vector a = vec2(1, 0), z = vec2(1.5, 0.5);
  FilterStep st;
  std::uint64_t k = 0;
  for (auto _ : state) {
    rng::Stream s(2, rng::Purpose::kTransition, {0, k++});
    particle_filter_step_into(st, b, a, z, pr.transition, pr.observation, s, pr.filter);
    benchmark::DoNotOptimize(st.log_evidence);
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_FilterStepInto)->Arg(25)->Arg(175)->Arg(1500)->Unit(benchmark::kMicrosecond);

// The parts of one step of BM_FilterStepInto (its step, through the same type-erased models).
FilterStep scenario1_step(int n) {
  const Scenario sc = beacon_scenario1();
  rng::Stream ps(2, rng::Purpose::kPrior);
  const auto b = ParticleBelief::sample(sc.problem.prior, n, ps);
  rng::Stream s(2, rng::Purpose::kTransition, {0, 0});
  return particle_filter_step(b, vec2(1, 0), vec2(1.5, 0.5), sc.problem.transition, sc.problem.observation, s,
                              sc.problem.filter);
}
void BM_StepLogPdf(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Scenario sc = beacon_scenario1();
  FilterStep st = scenario1_step(n);
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        sc.problem.observation.log_pdf_n(st.observation, st.posterior.particles(), st.log_likelihood.data()));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n);
}
void BM_StepResample(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Scenario sc = beacon_scenario1();
  const FilterStep st = scenario1_step(n);
  ParticleBelief out;
  bool resampled = false;
  std::uint64_t k = 0;
  for (auto _ : state) {
    rng::Stream s(2, rng::Purpose::kResample, {0, k++});
    detail::resample_for_step_into(st.posterior, sc.problem.filter, s, resampled, out);
    benchmark::DoNotOptimize(out.particles().data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n);
}
void BM_StepWeigh(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Scenario sc = beacon_scenario1();
  FilterStep st = scenario1_step(n);
  for (auto _ : state) {
    detail::weigh(st, sc.problem.filter);
    benchmark::DoNotOptimize(st.log_evidence);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_StepLogPdf)->Arg(25)->Arg(175)->Arg(1500)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepResample)->Arg(25)->Arg(175)->Arg(1500)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepWeigh)->Arg(25)->Arg(175)->Arg(1500)->Unit(benchmark::kMicrosecond);

// One history of scenario 1 (pi, a simulated state path and its observations): the m = 50
// replicates of the n-particle filter along it, 12 steps each, with the entropy reward: the unit
// of work of the simplified path (its run has 2 x 500 of them per n). Single-threaded, as in a run.
void BM_SimplifiedHistory(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int m = 50;
  const Scenario sc = beacon_scenario1();
  const Problem& pr = sc.problem;
  rng::Stream ps(3, rng::Purpose::kPrior);
  const auto root = ParticleBelief::sample(pr.prior, 1500, ps);
  const ParticleBelief root_n = simplified_root(root, n, 3);
  std::vector<Vector> actions, observations;
  rng::Stream ts(3, rng::Purpose::kTreeDraw);
  Vector x = pr.prior.sample(ts);
  for (int l = 0; l < 12; ++l) {
    actions.push_back(sc.pi.action(root, l));
    x = pr.transition.sample(x, actions.back(), ts);
    observations.push_back(pr.observation.sample(x, ts));
  }
  for (auto _ : state) {
    double total = 0;
    for (int r = 0; r < m; ++r) {
      rng::Stream s(3, rng::Purpose::kReplicate, {0, 0, static_cast<std::uint64_t>(n), static_cast<std::uint64_t>(r)});
      for (double rho : simplified_rewards_along(pr, root_n, actions, observations, s)) total += rho;
    }
    benchmark::DoNotOptimize(total);
  }
  state.counters["evals/s"] =
      benchmark::Counter(double(n) * n * 12 * m, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SimplifiedHistory)->Arg(25)->Arg(50)->Arg(75)->Arg(100)->Arg(175)->Unit(benchmark::kMillisecond);

// The same history through simplified_returns_a, as a run computes it: the m replicates step
// together and their rewards of one depth are evaluated in one call (the same bits as above).
void BM_SimplifiedHistoryBatched(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int m = 50;
  const Scenario sc = beacon_scenario1();
  const Problem& pr = sc.problem;
  rng::Stream ps(3, rng::Purpose::kPrior);
  const auto root = ParticleBelief::sample(pr.prior, 1500, ps);
  const ParticleBelief root_n = simplified_root(root, n, 3);
  std::vector<Vector> actions, observations;
  rng::Stream ts(3, rng::Purpose::kTreeDraw);
  Vector x = pr.prior.sample(ts);
  for (int l = 0; l < 12; ++l) {
    actions.push_back(sc.pi.action(root, l));
    x = pr.transition.sample(x, actions.back(), ts);
    observations.push_back(pr.observation.sample(x, ts));
  }
  std::vector<double> out(static_cast<std::size_t>(m));
  for (auto _ : state) {
    simplified_returns_a(pr, root_n, actions, observations, 3, 0, 0, m, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["evals/s"] =
      benchmark::Counter(double(n) * n * 12 * m, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SimplifiedHistoryBatched)->Arg(25)->Arg(50)->Arg(75)->Arg(100)->Arg(175)->Unit(benchmark::kMillisecond);

// One belief of scenario 1's tree (N = 1500, depth 2, resampled) and its m = 50 subsets of n
// particles under (b): the unit of work of (b)'s simplified path (a run evaluates it for every
// belief of both trees and every n). Single-threaded, as in a run. Second argument: the kernel's
// precision (0 double, 1 float).
FilterStep subsets_b_step(const Problem& pr) {
  rng::Stream s(3, rng::Purpose::kPrior);
  const auto root = ParticleBelief::sample(pr.prior, 1500, s);
  const auto st = particle_filter_step(root, vec2(1, 0), vec2(1.5, 0.5), pr.transition, pr.observation, s, pr.filter);
  return particle_filter_step(st.posterior, vec2(1, 0), vec2(2.5, 0.5), pr.transition, pr.observation, s, pr.filter);
}
void BM_SubsetsB(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int m = 50;
  Scenario sc = beacon_scenario1();
  sc.problem.reward.precision = state.range(1) ? KernelPrecision::kFloat : KernelPrecision::kDouble;
  const Problem& pr = sc.problem;
  const FilterStep step = subsets_b_step(pr);
  for (auto _ : state) {
    double total = 0;
    for (int r = 0; r < m; ++r)
      total += pr.reward(subsample_step(step, subsample_indices(1500, n, 3, 0, 7, r)), pr.transition);
    benchmark::DoNotOptimize(total);
  }
  state.counters["evals/s"] = benchmark::Counter(double(n) * n * m, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SubsetsB)->ArgsProduct({{25, 100, 175}, {0, 1}})->Unit(benchmark::kMicrosecond);

void BM_SubsetsBBatched(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int m = 50;
  Scenario sc = beacon_scenario1();
  sc.problem.reward.precision = state.range(1) ? KernelPrecision::kFloat : KernelPrecision::kDouble;
  const Problem& pr = sc.problem;
  const FilterStep step = subsets_b_step(pr);
  std::vector<double> out(static_cast<std::size_t>(m));
  for (auto _ : state) {
    simplified_rewards_b(pr, step, n, 3, 0, 7, m, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["evals/s"] = benchmark::Counter(double(n) * n * m, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SubsetsBBatched)->ArgsProduct({{25, 100, 175}, {0, 1}})->Unit(benchmark::kMicrosecond);

// The motion noise of one filter step of N/2 particles in 2-D: N normals from one stream.
void BM_StreamNormal(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<double> out(static_cast<std::size_t>(n));
  std::uint64_t k = 0;
  for (auto _ : state) {
    rng::Stream s(4, rng::Purpose::kTransition, {0, k++});
    for (int i = 0; i < n; ++i) out[static_cast<std::size_t>(i)] = s.normal();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
void BM_StreamNormals(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<double> out(static_cast<std::size_t>(n));
  std::uint64_t k = 0;
  for (auto _ : state) {
    rng::Stream s(4, rng::Purpose::kTransition, {0, k++});
    s.normals(out.data(), out.size());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_StreamNormal)->Arg(350)->Arg(3000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StreamNormals)->Arg(350)->Arg(3000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
