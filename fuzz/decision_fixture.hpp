#pragma once
// The decisions whose checkpoints fuzz/fuzz_decision_checkpoint.cpp feeds to the reader, and
// fuzz/decision_checkpoint_seeds.cpp writes as its seed corpus: small decisions (milliseconds a
// stage), one per rule, on the toy (cheap reward: the objective rule decides with N at once, so
// its checkpoint holds the trees alone) and on a small beacon world (the entropy reward, which
// the objective and exact rules stage). The candidates are the decision tests' (tests/support/).
#include <string>
#include <vector>

#include "ploss/config/scenarios.hpp"
#include "ploss/experiment/decision.hpp"
#include "support/decision_fixtures.hpp"

namespace ploss::fuzz {

inline constexpr int kDecisionVariants = 5;
inline const std::string kDecisionFingerprint = "fuzz decision fingerprint";

// Input layout of the fuzz target: byte 0 = mode (bit 0: 0 = the rest is a checkpoint file,
// 1 = the rest is a payload to be sealed with a valid frame), variant = (byte 0 >> 1) %
// kDecisionVariants.
struct DecisionCase {
  Scenario scenario;
  std::vector<Policy> candidates;
  DecisionParams params;
};

inline DecisionCase decision_case(int variant) {
  const bool beacons = variant >= 3;
  DecisionCase c{beacons ? beacon_scenario1() : toy_scenario(), {}, {}};
  c.candidates = beacons ? test::gos() : test::dives({-1.0, -0.9, -0.5});
  DecisionParams& p = c.params;
  p.seed = 11;
  p.particles = beacons ? 60 : 200;
  p.tree = c.scenario.params.tree;
  p.tree.horizon = 3;  // the candidates' length
  p.tree.root_observations = beacons ? 12 : 40;
  p.repetitions = 4;
  p.levels = beacons ? std::vector<int>{10, 20} : std::vector<int>{10, 25, 50};
  p.guarantee = variant == 1   ? DecisionGuarantee::kPaper
                : variant == 2 ? DecisionGuarantee::kElimination
                : variant == 4 ? DecisionGuarantee::kExact
                               : DecisionGuarantee::kObjective;
  p.cost_aware = false;  // every level climbed: more stages in the checkpoints
  p.delta = 0.05;        // tight: more than one stage
  p.threads = 1;
  return c;
}

}  // namespace ploss::fuzz
