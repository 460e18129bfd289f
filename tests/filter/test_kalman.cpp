// The Kalman filter against the information-form identities.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "ploss/core/error.hpp"
#include "ploss/filter/kalman_filter.hpp"
#include "ploss/reward/gaussian_entropy.hpp"

using ploss::Matrix;
using ploss::Vector;

TEST(Kalman, PredictAddsActionAndProcessNoise) {
  Vector m(2), a(2);
  m << 1, 2;
  a << 0.5, -1;
  Matrix P(2, 2);
  P << 0.3, 0.1, 0.1, 0.2;
  const ploss::LinearGaussianMotion motion(2, 0.1);
  const auto b = ploss::kalman_predict(ploss::GaussianBelief(m, P), a, motion);
  EXPECT_TRUE(b.mean().isApprox(m + a, 1e-15));
  EXPECT_TRUE(b.covariance().isApprox(P + 0.1 * Matrix::Identity(2, 2), 1e-15));
}

// Update = information form: P+^-1 = P^-1 + H^T R^-1 H, P+^-1 m+ = P^-1 m + H^T R^-1 z.
TEST(Kalman, UpdateMatchesInformationForm) {
  Vector m(2), z(1);
  m << 1, -1;
  z << 0.7;
  Matrix P(2, 2), H(1, 2), R(1, 1);
  P << 0.5, 0.2, 0.2, 0.4;
  H << 1.0, 0.5;
  R << 0.3;
  const ploss::LinearGaussianObservation sensor(H, R);
  const auto post = ploss::kalman_update(ploss::GaussianBelief(m, P), z, sensor);
  const Eigen::Matrix2d info = P.inverse() + H.transpose() * R.inverse() * H;
  const Eigen::Vector2d mean = info.inverse() * (P.inverse() * m + H.transpose() * R.inverse() * z);
  EXPECT_TRUE(post.covariance().isApprox(info.inverse(), 1e-12));
  EXPECT_TRUE(post.mean().isApprox(mean, 1e-12));
  // Conditioning never increases the Gaussian entropy.
  EXPECT_LT(ploss::gaussian_entropy(post), ploss::gaussian_entropy(ploss::GaussianBelief(m, P)));
}

TEST(Kalman, RejectsMismatchedDimensions) {
  Vector m(2), a(3), z(3);
  m.setZero();
  a.setZero();
  z.setZero();
  const ploss::GaussianBelief b(m, Matrix::Identity(2, 2));
  EXPECT_THROW(ploss::kalman_predict(b, a, ploss::LinearGaussianMotion(2, 0.1)), ploss::Error);
  EXPECT_THROW(ploss::kalman_update(b, z, ploss::LinearGaussianObservation::identity(3, 0.1)), ploss::Error);
}
