#pragma once
// Fixtures shared by the decision tests (tests/experiment/test_decision*.cpp) and the decision
// checkpoint fuzz target (fuzz/decision_fixture.hpp): the toy world at the tests' size, the
// open-loop candidates on the toy ("dive") and on a beacon world ("go"), and the decision
// parameters the rules' tests start from. Header-only, no GoogleTest: the fuzz tree includes it.
#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "ploss/config/scenarios.hpp"
#include "ploss/experiment/decision.hpp"

namespace ploss::test {

// The toy scenario with N = 400 particles and 400 histories per tree.
inline Scenario toy() {
  Scenario s = toy_scenario();
  s.params.particles = 400;
  s.params.tree.root_observations = 400;
  return s;
}

// One open-loop candidate per step a: three times (a), named "dive<a>".
inline std::vector<Policy> dives(std::initializer_list<double> steps) {
  std::vector<Policy> out;
  for (double a : steps) {
    Vector v(1);
    v << a;
    out.push_back(Policy::open_loop(std::vector<Vector>(3, v), "dive" + std::to_string(a)));
  }
  return out;
}

// Three open-loop candidates for a 2-D (beacon) world: three times (1, 0), (0, 1) and (0.7, 0.7),
// named "go0", "go1", "go2".
inline std::vector<Policy> gos() {
  std::vector<Policy> out;
  for (auto [ax, ay] : {std::pair{1.0, 0.0}, std::pair{0.0, 1.0}, std::pair{0.7, 0.7}}) {
    Vector a(2);
    a << ax, ay;
    out.push_back(Policy::open_loop(std::vector<Vector>(3, a), "go" + std::to_string(out.size())));
  }
  return out;
}

// Three candidates, two histories: hand-made simplified returns g_simpl[k][h] and their bounds
// [lower, upper] (candidate 1 has the best mean, 6), for the rules' tests on one level.
inline LevelSamples hand_made_samples() {
  LevelSamples s;
  s.g_simpl = {{3.0, 4.0}, {5.0, 7.0}, {3.0, 6.5}};
  s.lower = {{2.0, 3.0}, {4.0, 6.0}, {2.5, 5.5}};
  s.upper = {{4.5, 5.0}, {6.0, 8.0}, {3.5, 7.0}};
  return s;
}

// Seed 5, the scenario's particles and tree, m = 20, alpha = 0.01, the rule g (the paper's unless
// a test names another), and every level climbed (cost_aware off: the toy's N evaluation is
// cheap) unless a test says otherwise.
inline DecisionParams params_of(const Scenario& s, DecisionGuarantee g = DecisionGuarantee::kPaper) {
  DecisionParams p;
  p.seed = 5;
  p.particles = s.params.particles;
  p.tree = s.params.tree;
  p.repetitions = 20;
  p.bounds.alpha = 0.01;
  p.guarantee = g;
  p.cost_aware = false;
  return p;
}

// The 2-D vector (x, y): an action or a state of the beacon worlds.
inline Vector v2(double x, double y) {
  Vector a(2);
  a << x, y;
  return a;
}

// A small decision on scenario 1's beacon world for the loop's tests (Planner, episodes): N
// particles, P root observations, that horizon, levels {lo, hi}, m replicates, the objective rule
// with s0 histories in its first round and 2 replicates at its base level, Delta = 1, risk = 0.2.
inline DecisionParams small_beacon_decision(const Scenario& s, std::uint64_t seed, int particles, int root_observations,
                                            int horizon, std::vector<int> levels, int repetitions, int s0) {
  DecisionParams p;
  p.seed = seed;
  p.particles = particles;
  p.tree = s.params.tree;
  p.tree.horizon = horizon;
  p.tree.root_observations = root_observations;
  p.levels = std::move(levels);
  p.repetitions = repetitions;
  p.objective_histories = s0;
  p.objective_replicates = 2;
  p.delta = 1.0;
  p.risk = 0.2;
  return p;
}

}  // namespace ploss::test
