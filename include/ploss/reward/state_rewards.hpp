#pragma once
// Rewards that depend on the posterior's state estimate (the toy example's and a goal reward).
#include "ploss/core/types.hpp"
#include "ploss/filter/particle_filter.hpp"

namespace ploss {

// rho = c . sum_j w'_j x'_j: the posterior sample mean projected on c (toy: c = (1)).
class MeanStateReward {
 public:
  explicit MeanStateReward(Vector direction);
  double operator()(const FilterStep& step) const;
  const Vector& direction() const { return c_; }

 private:
  Vector c_;
};

// rho = - sum_j w'_j |x'_j - goal|: negative expected distance to a goal.
class GoalDistanceReward {
 public:
  explicit GoalDistanceReward(Vector goal);
  double operator()(const FilterStep& step) const;
  const Vector& goal() const { return goal_; }

 private:
  Vector goal_;
};

}  // namespace ploss
