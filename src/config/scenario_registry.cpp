#include "config/scenario_registry.hpp"

namespace ploss::config {

const std::vector<ScenarioKind>& scenario_kinds() {
  static const std::vector<ScenarioKind> kinds = {
      {"beacons",
       {"scenario.noise", "scenario.w", "scenario.obs_var_floor", "scenario.motion_var", "scenario.beacons",
        "scenario.prior_lo", "scenario.prior_hi"},
       read_beacons},
      {"toy",
       {"scenario.sensor_var", "scenario.laplace_b", "scenario.prior_weights", "scenario.prior_means",
        "scenario.prior_sds"},
       read_toy},
      {"linear_gaussian",
       {"scenario.motion_var", "scenario.sensor_var", "scenario.prior_mean", "scenario.prior_var"},
       read_linear_gaussian},
  };
  return kinds;
}

}  // namespace ploss::config
