// Benchmarks of the core: the particle entropy (the O(N^2) kernel sum) and one filter step.
//   ./build/default/bench/ploss_bench --benchmark_filter=Entropy
// Figures and the commands that made them belong in docs/PERFORMANCE.md.
#include <benchmark/benchmark.h>

#include <ploss/ploss.hpp>

namespace {
using namespace ploss;

Vector vec2(double a, double b) {
  Vector v(2);
  v << a, b;
  return v;
}

BeaconObservation beacons() {
  BeaconObservationParams p;
  p.beacons = {vec2(2.0, 0.5), vec2(4.5, 0.5), vec2(6.5, 2.5)};
  return BeaconObservation(p);
}

FilterStep make_step(int n) {
  const LinearGaussianMotion motion(2, 0.1);
  rng::Stream s(1, rng::Purpose::kPrior);
  const auto b = ParticleBelief::sample(UniformBoxPrior(vec2(0, 0), vec2(1, 1)), n, s);
  return particle_filter_step(b, vec2(1, 0), vec2(1.5, 0.5), motion, beacons(), s);
}

void BM_ParticleEntropy(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const LinearGaussianMotion motion(2, 0.1);
  const FilterStep step = make_step(n);
  for (auto _ : state) benchmark::DoNotOptimize(particle_entropy(step, motion));
  state.counters["kernel_evals/s"] = benchmark::Counter(double(n) * n, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ParticleEntropy)->RangeMultiplier(2)->Range(250, 4000)->Unit(benchmark::kMicrosecond);

void BM_FilterStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const LinearGaussianMotion motion(2, 0.1);
  const auto sensor = beacons();
  rng::Stream ps(2, rng::Purpose::kPrior);
  const auto b = ParticleBelief::sample(UniformBoxPrior(vec2(0, 0), vec2(1, 1)), n, ps);
  std::uint64_t k = 0;
  for (auto _ : state) {
    rng::Stream s(2, rng::Purpose::kTransition, {0, k++});
    benchmark::DoNotOptimize(particle_filter_step(b, vec2(1, 0), vec2(1.5, 0.5), motion, sensor, s));
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_FilterStep)->Arg(1500)->Unit(benchmark::kMicrosecond);
}  // namespace

BENCHMARK_MAIN();
