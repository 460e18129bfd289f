#pragma once
// Fixtures shared by the decision tests: the toy world at the tests' size, its open-loop "dive"
// candidates, and the decision parameters the rules' tests start from.
#include <initializer_list>
#include <string>
#include <vector>

#include "ploss/config/scenarios.hpp"
#include "ploss/experiment/decision.hpp"

namespace ploss::test {

// The toy scenario with N = 400 particles and 400 histories per tree.
inline Scenario toy_400() {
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

// Seed 5, the scenario's particles and tree, m = 20, alpha = 0.01, the rule g, and every level
// climbed (cost_aware off: the toy's N evaluation is cheap) unless a test says otherwise.
inline DecisionParams params_of(const Scenario& s, DecisionGuarantee g) {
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

}  // namespace ploss::test
