#include "ploss/reward/state_rewards.hpp"

#include "ploss/core/error.hpp"
#include "ploss/models/gaussian_util.hpp"

namespace ploss {

MeanStateReward::MeanStateReward(Vector direction) : c_(std::move(direction)) {
  detail::require(c_.size() >= 1 && c_.allFinite(), "MeanStateReward", "direction must be non-empty and finite");
}

double MeanStateReward::operator()(const FilterStep& step) const {
  detail::require_dim(c_, step.posterior.dim(), "MeanStateReward", "direction");
  return c_.dot(step.posterior.mean());
}

GoalDistanceReward::GoalDistanceReward(Vector goal) : goal_(std::move(goal)) {
  detail::require(goal_.size() >= 1 && goal_.allFinite(), "GoalDistanceReward", "goal must be non-empty and finite");
}

double GoalDistanceReward::operator()(const FilterStep& step) const {
  const ParticleBelief& b = step.posterior;
  detail::require_dim(goal_, b.dim(), "GoalDistanceReward", "goal");
  const Eigen::VectorXd dist = (b.particles().rowwise() - goal_.transpose()).rowwise().norm();
  return -b.weights().dot(dist);
}

}  // namespace ploss
