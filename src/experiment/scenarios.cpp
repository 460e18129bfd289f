#include "ploss/experiment/scenarios.hpp"

#include "ploss/models/beacon_observation.hpp"
#include "ploss/models/linear_gaussian_motion.hpp"
#include "ploss/models/linear_gaussian_observation.hpp"
#include "ploss/models/priors.hpp"
#include "ploss/models/toy.hpp"

namespace ploss {

namespace {
Vector v2(double a, double b) {
  Vector v(2);
  v << a, b;
  return v;
}
Vector v1(double a) {
  Vector v(1);
  v << a;
  return v;
}

std::vector<Vector> repeat(const Vector& a, int k, const Vector& b, int j) {
  std::vector<Vector> out(static_cast<std::size_t>(k), a);
  out.insert(out.end(), static_cast<std::size_t>(j), b);
  return out;
}

Scenario beacon_scenario(bool scenario2) {
  BeaconObservationParams obs;
  obs.beacons = beacon_layout(scenario2);
  obs.w = 0.1;
  obs.law = scenario2 ? BeaconNoise::kQuadratic : BeaconNoise::kCapped;
  Problem problem{LinearGaussianMotion(2, 0.1), BeaconObservation(obs), UniformBoxPrior(v2(0, 0), v2(1, 1)),
                  RewardSpec::entropy(), ParticleFilterParams{}, scenario2 ? "beacons_scenario2" : "beacons_scenario1"};
  const Vector right = v2(1, 0), up = v2(0, 1);
  Scenario s{problem, Policy::open_loop(repeat(right, 6, up, 6), "right-then-up"),
             Policy::open_loop(repeat(up, 6, right, 6), "up-then-right"), CharacterizationParams{}};
  s.params.particles = scenario2 ? 1000 : 1500;
  s.params.tree.horizon = 12;
  s.params.tree.root_observations = 500;
  s.params.simplification.op = SimplificationOperator::kA;
  s.params.simplification.n = scenario2 ? std::vector<int>{100, 75, 50, 25} : std::vector<int>{175, 150, 125, 100, 75, 50, 25};
  s.params.simplification.repetitions = 50;
  s.params.bounds.kind = BoundKind::kClt;
  s.params.bounds.alpha = 0.01;
  s.params.bounds.z = 2.56;
  return s;
}
}  // namespace

std::vector<Vector> beacon_layout(bool scenario2) {
  // pi (right then up) passes (1.5..6.5, 0.5) and (6.5, 1.5..6.5); pi' (up then right) passes
  // (0.5, 1.5..6.5) and (1.5..6.5, 6.5).
  std::vector<Vector> b = {v2(2.0, 0.5), v2(4.0, 0.5), v2(6.5, 1.0), v2(6.5, 3.5), v2(6.5, 6.0),
                           v2(0.5, 3.5), v2(4.0, 6.5)};
  if (scenario2) b.erase(b.begin() + 5);  // (0.5, 3.5), on pi''s way
  return b;
}

Scenario beacon_scenario1() { return beacon_scenario(false); }
Scenario beacon_scenario2() { return beacon_scenario(true); }

Scenario toy_scenario() {
  Problem problem{LaplaceMotion(1, 0.3), LinearGaussianObservation::identity(1, 0.5), toy_prior(),
                  RewardSpec::mean_state(v1(-1.0)), ParticleFilterParams{}, "toy"};
  Scenario s{problem, Policy::open_loop(std::vector<Vector>(3, v1(-1.0)), "dive-1.0"),
             Policy::open_loop(std::vector<Vector>(3, v1(-0.9)), "dive-0.9"), CharacterizationParams{}};
  s.params.particles = 500;
  s.params.tree.horizon = 3;
  s.params.tree.root_observations = 500;
  s.params.simplification.n = {100, 50};
  s.params.simplification.repetitions = 30;
  s.params.bounds.kind = BoundKind::kClt;
  s.params.bounds.alpha = 0.01;
  return s;
}

}  // namespace ploss
