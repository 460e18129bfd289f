#include "ploss/problem/problem.hpp"

#include <fmt/format.h>

#include "ploss/core/error.hpp"
#include "ploss/reward/particle_entropy.hpp"
#include "ploss/reward/state_rewards.hpp"

namespace ploss {

double RewardSpec::operator()(const FilterStep& step, const AnyTransition& motion) const {
  switch (kind) {
    case Kind::kEntropy:
      return -particle_entropy(step, motion, precision);
    case Kind::kMeanState:
      return MeanStateReward(vector)(step);
    case Kind::kGoalDistance:
      return GoalDistanceReward(vector)(step);
    case Kind::kCustom:
      return custom(step);
  }
  throw Error("RewardSpec: unknown kind");
}

void RewardSpec::operator()(std::span<const FilterStep* const> steps, const AnyTransition& motion, double* out) const {
  if (kind == Kind::kEntropy) {
    particle_entropies(steps, motion, precision, out);
    for (std::size_t r = 0; r < steps.size(); ++r) out[r] = -out[r];
    return;
  }
  for (std::size_t r = 0; r < steps.size(); ++r) out[r] = (*this)(*steps[r], motion);
}

std::string RewardSpec::name() const { return to_string(kind); }

void Problem::validate() const {
  const int d = prior.dim();
  detail::require(transition.state_dim() == d, "Problem",
                  fmt::format("transition state dimension {} differs from the prior's {}", transition.state_dim(), d));
  detail::require(observation.state_dim() == d, "Problem",
                  fmt::format("observation state dimension {} differs from the prior's {}", observation.state_dim(), d));
  if (reward.kind == RewardSpec::Kind::kMeanState || reward.kind == RewardSpec::Kind::kGoalDistance) {
    detail::require(reward.vector.size() == d && reward.vector.allFinite(), "Problem",
                    fmt::format("the {} reward needs a finite vector of dimension {}", reward.name(), d));
  }
  if (reward.kind == RewardSpec::Kind::kCustom) {
    detail::require(static_cast<bool>(reward.custom), "Problem", "the custom reward function is empty");
  }
  detail::check_params(filter);
}

}  // namespace ploss
