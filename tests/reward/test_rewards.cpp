// Closed-form Gaussian entropy and the state rewards, on hand-computed examples.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "ploss/core/error.hpp"
#include "ploss/reward/gaussian_entropy.hpp"
#include "ploss/reward/state_rewards.hpp"

using ploss::Matrix;
using ploss::Vector;

TEST(GaussianEntropy, ClosedForm) {
  Vector m1(1);
  m1 << 3;
  Matrix P1(1, 1);
  P1 << 0.25;
  // 1-D: 1/2 ln(2 pi e sigma^2).
  EXPECT_NEAR(ploss::gaussian_entropy(ploss::GaussianBelief(m1, P1)), 0.5 * std::log(2 * std::numbers::pi * std::numbers::e * 0.25), 1e-14);
  Vector m2 = Vector::Zero(2);
  Matrix P2(2, 2);
  P2 << 2, 0.5, 0.5, 1;
  const double det = 2 * 1 - 0.25;
  EXPECT_NEAR(ploss::gaussian_entropy(ploss::GaussianBelief(m2, P2)), 1 + std::log(2 * std::numbers::pi) + 0.5 * std::log(det), 1e-14);
  EXPECT_DOUBLE_EQ(ploss::GaussianEntropyReward{}(ploss::GaussianBelief(m2, P2)), -ploss::gaussian_entropy(ploss::GaussianBelief(m2, P2)));
}

namespace {
ploss::FilterStep two_particle_step() {
  Eigen::MatrixXd x(2, 2);
  x << 0, 0, 3, 4;
  ploss::FilterStep st;
  st.posterior = ploss::ParticleBelief(x, Eigen::Vector2d(0.25, 0.75));
  st.prior = st.posterior;
  return st;
}
}  // namespace

TEST(StateRewards, MeanAndGoalDistanceOnHandExample) {
  const auto st = two_particle_step();
  Vector c(2);
  c << 1, 2;
  // mean = 0.25 (0,0) + 0.75 (3,4) = (2.25, 3); c . mean = 2.25 + 6.
  EXPECT_DOUBLE_EQ(ploss::MeanStateReward(c)(st), 8.25);
  // distances to the origin: 0 and 5: reward -(0.75 * 5).
  EXPECT_DOUBLE_EQ(ploss::GoalDistanceReward(Vector::Zero(2))(st), -3.75);
  EXPECT_THROW(ploss::MeanStateReward(Vector::Ones(3))(st), ploss::Error);
  Vector bad(2);
  bad << 1, NAN;
  EXPECT_THROW(ploss::GoalDistanceReward{bad}, ploss::Error);
}
