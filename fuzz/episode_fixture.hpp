#pragma once
// The episodes of the episode-payload fuzz target and its seed writer (fuzz_episode_runs.cpp,
// episode_runs_seeds.cpp): a small beacon world, two planners, three episodes of at most three
// steps. Input layout: the bytes of serialize_episode_runs (the payload of `ploss episode`'s
// checkpoint after its kind and validate flag).
#include <vector>

#include "ploss/config/scenarios.hpp"
#include "ploss/experiment/episode.hpp"
#include "support/decision_fixtures.hpp"

namespace ploss::fuzz {

struct EpisodeCase {
  Scenario scenario = beacon_scenario1();
  DecisionParams decision = test::small_beacon_decision(scenario, 5, 60, 12, 2, {10, 20}, 3, 4);
  EpisodeParams episodes;
  std::vector<Policy> candidates = {Policy::open_loop({Vector::Unit(2, 0)}, "right"),
                                    Policy::open_loop({Vector::Unit(2, 1)}, "up")};
  EpisodeCase() {
    episodes.count = 3;
    episodes.steps = 3;
    episodes.seed = 9;
    episodes.planners = {EpisodePlanner::kRule, EpisodePlanner::kFirst};
  }
  int state_dim() const { return scenario.problem.prior.dim(); }
};

}  // namespace ploss::fuzz
