// Filters a particle belief through a few steps of the beacon world and prints the particle
// entropy (eq: differential_entropy) at each step; then does the same on a linear-Gaussian model
// and prints the particle entropy next to the Kalman filter's closed form, which it approaches as
// N grows.
//
//   ploss_example_beacon_filter [N] [seed]      (defaults: N = 1500, seed = 1)
#include <ploss/ploss.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {
using namespace ploss;

Vector vec2(double a, double b) {
  Vector v(2);
  v << a, b;
  return v;
}

void beacon_world(int n, std::uint64_t seed) {
  // Beacons along the route right-then-up of the paper's scenario 1 (see docs for the layout).
  BeaconObservationParams p;
  p.beacons = {vec2(2.0, 0.5), vec2(4.5, 0.5), vec2(6.5, 2.5), vec2(6.5, 5.0), vec2(0.5, 3.0), vec2(3.5, 6.5)};
  p.w = 0.1;
  p.law = BeaconNoise::kCapped;
  const BeaconObservation sensor(p);
  const LinearGaussianMotion motion(2, 0.1);
  const UniformBoxPrior prior(vec2(0, 0), vec2(1, 1));

  rng::Stream prior_stream(seed, rng::Purpose::kPrior);
  ParticleBelief b = ParticleBelief::sample(prior, n, prior_stream);
  rng::Stream truth_stream(seed, rng::Purpose::kObservation);
  Vector x = prior.sample(truth_stream);
  FilterCounters counters;

  std::printf("Beacon world, capped noise (w = 0.1), N = %d particles from the unit square, seed %llu\n", n,
              static_cast<unsigned long long>(seed));
  std::printf("%4s  %-8s  %-16s  %-14s  %9s  %12s\n", "step", "action", "true state", "beacon dist.", "ESS",
              "entropy H");
  for (int t = 0; t < 8; ++t) {
    const Vector a = t < 6 ? vec2(1, 0) : vec2(0, 1);
    x = motion.sample(x, a, truth_stream);
    const Vector z = sensor.sample(x, truth_stream);
    rng::Stream s(seed, rng::Purpose::kTransition, {0, static_cast<std::uint64_t>(t)});
    const FilterStep step = particle_filter_step(b, a, z, motion, sensor, s);
    counters.add(step.report);
    const double H = particle_entropy(step, motion);
    std::printf("%4d  (%2.0f,%2.0f)   (%6.3f, %6.3f)  %14.3f  %9.1f  %12.4f\n", t + 1, a[0], a[1], x[0], x[1],
                std::sqrt(sensor.nearest_beacon(x).d2), step.report.posterior_ess, H);
    b = step.posterior;
  }
  std::printf("degenerate updates: %lld of %lld\n\n", counters.likelihood_underflow + counters.no_support,
              counters.updates);
}

void linear_gaussian(int n, std::uint64_t seed) {
  const LinearGaussianMotion motion(2, 0.1);
  const auto sensor = LinearGaussianObservation::identity(2, 0.2);
  const Matrix P0 = Matrix::Identity(2, 2) * 0.5;
  const GaussianPrior prior(vec2(0, 0), P0);
  GaussianBelief kf(vec2(0, 0), P0);
  rng::Stream prior_stream(seed, rng::Purpose::kPrior, {1});
  ParticleBelief b = ParticleBelief::sample(prior, n, prior_stream);
  rng::Stream truth_stream(seed, rng::Purpose::kObservation, {1});
  Vector x = prior.sample(truth_stream);

  std::printf("Linear-Gaussian model (Q = 0.1 I, R = 0.2 I), N = %d: particle entropy vs Kalman closed form\n", n);
  std::printf("%4s  %12s  %12s  %10s\n", "step", "particle H", "Kalman H", "difference");
  for (int t = 0; t < 6; ++t) {
    const Vector a = vec2(1, 0);
    x = motion.sample(x, a, truth_stream);
    const Vector z = sensor.sample(x, truth_stream);
    rng::Stream s(seed, rng::Purpose::kTransition, {1, static_cast<std::uint64_t>(t)});
    const FilterStep step = particle_filter_step(b, a, z, motion, sensor, s);
    kf = kalman_step(kf, a, z, motion, sensor);
    const double H = particle_entropy(step, motion), Hk = gaussian_entropy(kf);
    std::printf("%4d  %12.4f  %12.4f  %+10.4f\n", t + 1, H, Hk, H - Hk);
    b = step.posterior;
  }
}
}  // namespace

int main(int argc, char** argv) {
  try {
    const int n = argc > 1 ? std::stoi(argv[1]) : 1500;
    const std::uint64_t seed = argc > 2 ? std::stoull(argv[2]) : 1;
    if (n < 2) throw Error("N must be >= 2");
    beacon_world(n, seed);
    linear_gaussian(n, seed);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "beacon_filter: %s\nusage: ploss_example_beacon_filter [N >= 2] [seed]\n", e.what());
    return 2;
  }
  return 0;
}
