#pragma once
// The paper's experiments as library scenarios (section sec: sim, appendix app:addRes; DESIGN 3):
// a Problem, the two candidate policies and the paper's settings. The beacon positions are ours
// (the paper does not give them); see docs/DECISIONS.md.
#include <vector>

#include "ploss/experiment/characterization.hpp"
#include "ploss/experiment/problem.hpp"
#include "ploss/policy/policy.hpp"

namespace ploss {

struct Scenario {
  Problem problem;
  Policy pi;
  Policy pi_prime;
  CharacterizationParams params;  // the paper's settings
};

// The beacon layout: along pi's route (right, then up) and pi''s (up, then right), with more
// beacons on pi's, so that the two routes differ in information. Scenario 2 drops the beacon
// at (0.5, 3.5) on pi''s route.
std::vector<Vector> beacon_layout(bool scenario2);

// Scenario 1: capped noise, w = 0.1, N = 1500, n in {175, ..., 25}, m = 50, alpha = 0.01,
// z = 2.56, L = 12, 500 histories, simplification (a), b_k uniform on the unit square,
// pi = 6 x (1, 0) then 6 x (0, 1), pi' the other order, reward -H.
Scenario beacon_scenario1();
// Scenario 2: quadratic noise, one beacon removed on pi''s route, N = 1000, n in {100, 75, 50, 25}.
Scenario beacon_scenario2();
// The toy example: 1-D, bimodal prior, Laplace motion, Gaussian depth sensor, reward = sample
// mean; pi dives by 1 per step, pi' by 0.9; L = 3, N = 500, n in {100, 50}, m = 30, (a) and clt.
Scenario toy_scenario();

}  // namespace ploss
