#pragma once
// The scenario kinds a config may name (scenario.kind), in one table (scenario_registry.cpp): a
// new kind is one row there plus its file (scenario_<kind>.cpp) with the function that reads its
// [scenario] keys. Internal to the config module.
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "config/toml_reader.hpp"
#include "ploss/config/scenarios.hpp"

namespace ploss::config {

// What a kind's reader returns: the models and the kind's defaults for the other sections.
struct ScenarioRead {
  Problem problem;                 // its reward is the kind's default reward
  CharacterizationParams params;   // defaults of belief.*, tree.*, simplification.*, bounds.*
  // Default pi and pi_prime for a horizon (open-loop action sequences).
  std::function<std::vector<Vector>(int horizon)> pi, pi_prime;
  // Default of scenario.reward_vector for mean_state / goal_distance (none: ones / zeros).
  std::optional<Vector> reward_vector;
  std::vector<Vector> beacons;     // for figures (beacons)
};

struct ScenarioKind {
  std::string_view name;           // scenario.kind
  std::vector<std::string> keys;   // its [scenario] keys, dotted (the reward keys are common)
  ScenarioRead (*read)(ConfigReader& r);
};

// Every kind, the default ("beacons") first.
const std::vector<ScenarioKind>& scenario_kinds();

ScenarioRead read_beacons(ConfigReader& r);
ScenarioRead read_toy(ConfigReader& r);
ScenarioRead read_linear_gaussian(ConfigReader& r);

}  // namespace ploss::config
