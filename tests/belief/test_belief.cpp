// Beliefs: particle weights (normalisation, log-domain construction, ESS), validation, the
// structure-of-arrays layout, weighted moments, sampling from a prior, and the Gaussian belief.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "ploss/belief/gaussian_belief.hpp"
#include "ploss/belief/particle_belief.hpp"
#include "ploss/core/error.hpp"
#include "ploss/models/priors.hpp"

using ploss::Error;
using ploss::Matrix;
using ploss::ParticleBelief;
using ploss::Vector;
using ploss::rng::Purpose;
using ploss::rng::Stream;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// N x d particles with distinct, recognisable coordinates: x(i, k) = 10 i + k.
ParticleBelief::Particles grid(int n, int d) {
  ParticleBelief::Particles x(n, d);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < d; ++k) x(i, k) = 10.0 * i + k;
  return x;
}

Eigen::VectorXd v(std::initializer_list<double> values) {
  Eigen::VectorXd r(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double e : values) r[i++] = e;
  return r;
}

TEST(ParticleBelief, NormalisesWeightsAndKeepsTheirRatios) {
  const ParticleBelief b(grid(4, 2), v({1.0, 2.0, 3.0, 4.0}));
  EXPECT_NEAR(b.weights().sum(), 1.0, 1e-12);
  EXPECT_NEAR(b.weight(0), 0.1, 1e-15);
  for (int i = 1; i < 4; ++i) EXPECT_NEAR(b.weight(i) / b.weight(0), i + 1.0, 1e-12);
  // set_weights normalises too.
  ParticleBelief c(grid(3, 1));
  c.set_weights(v({0.0, 5.0, 15.0}));
  EXPECT_EQ(c.weight(0), 0.0);
  EXPECT_NEAR(c.weight(1), 0.25, 1e-15);
  EXPECT_NEAR(c.weight(2), 0.75, 1e-15);
}

TEST(ParticleBelief, EffectiveSampleSize) {
  EXPECT_NEAR(ParticleBelief(grid(7, 2)).ess(), 7.0, 1e-9);
  EXPECT_NEAR(ParticleBelief(100, 3).ess(), 100.0, 1e-9);
  EXPECT_NEAR(ParticleBelief(grid(5, 1), v({0.0, 0.0, 3.0, 0.0, 0.0})).ess(), 1.0, 1e-12);
  // Two equal weights among zeros: ESS 2.
  EXPECT_NEAR(ParticleBelief(grid(4, 1), v({1.0, 0.0, 1.0, 0.0})).ess(), 2.0, 1e-12);
}

TEST(ParticleBelief, FromLogWeightsSurvivesUnderflow) {
  // exp(-1000) underflows to 0 in double: the linear-domain constructor could not be used.
  ASSERT_EQ(std::exp(-1000.0), 0.0);
  const auto b = ParticleBelief::from_log_weights(grid(2, 1), v({-1000.0, -1001.0}));
  EXPECT_NEAR(b.weights().sum(), 1.0, 1e-12);
  EXPECT_NEAR(b.weight(0) / b.weight(1), std::exp(1.0), 1e-12 * std::exp(1.0));
  EXPECT_NEAR(b.weight(0), 1.0 / (1.0 + std::exp(-1.0)), 1e-12);
  // A -inf log-weight is a zero weight.
  const auto c = ParticleBelief::from_log_weights(grid(3, 1), v({-1000.0, -kInf, -1000.0}));
  EXPECT_EQ(c.weight(1), 0.0);
  EXPECT_NEAR(c.weight(0), 0.5, 1e-15);
}

TEST(ParticleBelief, FromLogWeightsRejectsDegenerateInput) {
  EXPECT_THROW(ParticleBelief::from_log_weights(grid(2, 1), v({-kInf, -kInf})), Error);
  EXPECT_THROW(ParticleBelief::from_log_weights(grid(2, 1), v({0.0, kNaN})), Error);
  EXPECT_THROW(ParticleBelief::from_log_weights(grid(2, 1), v({0.0, kInf})), Error);
  EXPECT_THROW(ParticleBelief::from_log_weights(grid(2, 1), v({0.0})), Error);  // count mismatch
}

TEST(ParticleBelief, ConstructionValidation) {
  EXPECT_THROW(ParticleBelief(grid(3, 2), v({1.0, -0.5, 1.0})), Error);  // negative weight
  ParticleBelief::Particles nan_particle = grid(3, 2);
  nan_particle(1, 1) = kNaN;
  EXPECT_THROW(ParticleBelief{nan_particle}, Error);
  EXPECT_THROW(ParticleBelief(nan_particle, v({1.0, 1.0, 1.0})), Error);
  ParticleBelief::Particles inf_particle = grid(2, 1);
  inf_particle(0, 0) = kInf;
  EXPECT_THROW(ParticleBelief{inf_particle}, Error);
  EXPECT_THROW(ParticleBelief(grid(3, 2), v({1.0, 1.0})), Error);  // weight count mismatch
  EXPECT_THROW(ParticleBelief(grid(3, 2), v({0.0, 0.0, 0.0})), Error);  // all zero
  EXPECT_THROW(ParticleBelief(grid(2, 1), v({1.0, kNaN})), Error);
  EXPECT_THROW(ParticleBelief(grid(2, 1), v({1.0, kInf})), Error);
  EXPECT_THROW(ParticleBelief(grid(2, 1), v({1.0, -kInf})), Error);
  EXPECT_THROW(ParticleBelief(grid(2, 1), v({1.0, -5e-324})), Error);  // the smallest negative
  EXPECT_THROW(ParticleBelief(grid(2, 1), v({1.0, -kNaN})), Error);
  EXPECT_NO_THROW(ParticleBelief(grid(2, 1), v({1.0, -0.0})));  // -0 >= 0
  EXPECT_NO_THROW(ParticleBelief(grid(2, 1), v({1.0, 5e-324})));
  EXPECT_NO_THROW(ParticleBelief(grid(2, 1), v({1.0, 1.7976931348623157e308})));
  for (double bad : {kInf, -kInf, kNaN, -kNaN}) {
    for (int at = 0; at < 7; ++at) {  // every position of a vectorised pass and its tail
      ParticleBelief::Particles x = grid(7, 1);
      x(at, 0) = bad;
      EXPECT_THROW(ParticleBelief{x}, Error) << at;
    }
  }
  {
    ParticleBelief::Particles x = grid(7, 1);
    x(3, 0) = -1.7976931348623157e308;
    EXPECT_NO_THROW(ParticleBelief{x});
  }
  EXPECT_THROW(ParticleBelief(grid(3, 9), v({1.0, 1.0, 1.0})), Error);  // dimension > kMaxDim
  EXPECT_THROW(ParticleBelief{grid(3, 9)}, Error);
  EXPECT_THROW(ParticleBelief(3, 9), Error);
  EXPECT_THROW(ParticleBelief(0, 2), Error);
  EXPECT_NO_THROW(ParticleBelief(grid(3, ploss::kMaxDim)));
  // A failed set_weights leaves the previous weights in place.
  ParticleBelief b(grid(2, 1), v({1.0, 3.0}));
  EXPECT_THROW(b.set_weights(v({-1.0, 1.0})), Error);
  EXPECT_NEAR(b.weight(1), 0.75, 1e-15);
}

TEST(ParticleBelief, StorageIsStructureOfArrays) {
  ParticleBelief b(grid(5, 3));
  const auto& x = b.particles();
  ASSERT_EQ(x.rows(), 5);
  ASSERT_EQ(x.cols(), 3);
  EXPECT_EQ(b.size(), 5);
  EXPECT_EQ(b.dim(), 3);
  // Coordinate k of all particles is contiguous; particle i's coordinates are N apart.
  EXPECT_EQ(&x(1, 0) - &x(0, 0), 1);
  EXPECT_EQ(&x(0, 1) - &x(0, 0), 5);
  EXPECT_EQ(&x(4, 2) - &x(0, 0), 14);
  EXPECT_EQ(x(3, 2), 32.0);
  // particle / set_particle round-trip and touch only row i.
  Vector p(3);
  p << -1.5, 2.25, 7.0;
  b.set_particle(2, p);
  EXPECT_EQ(b.particle(2), p);
  EXPECT_EQ(b.particles().row(2).transpose(), p);
  EXPECT_EQ(b.particle(1), Vector(grid(5, 3).row(1).transpose()));
  EXPECT_EQ(b.particle(3), Vector(grid(5, 3).row(3).transpose()));
}

TEST(ParticleBelief, WeightedMeanAndCovarianceOfAHandExample) {
  // Particles (0, 0), (2, 0), (0, 4) with weights 1/2, 1/4, 1/4:
  // mean (1/2, 1); population covariance [[3/4, -1/2], [-1/2, 3]].
  ParticleBelief::Particles x(3, 2);
  x << 0.0, 0.0, 2.0, 0.0, 0.0, 4.0;
  const ParticleBelief b(x, v({2.0, 1.0, 1.0}));
  const Vector m = b.mean();
  ASSERT_EQ(m.size(), 2);
  EXPECT_NEAR(m[0], 0.5, 1e-15);
  EXPECT_NEAR(m[1], 1.0, 1e-15);
  const Matrix c = b.covariance();
  ASSERT_EQ(c.rows(), 2);
  ASSERT_EQ(c.cols(), 2);
  EXPECT_NEAR(c(0, 0), 0.75, 1e-15);
  EXPECT_NEAR(c(1, 1), 3.0, 1e-15);
  EXPECT_NEAR(c(0, 1), -0.5, 1e-15);
  EXPECT_NEAR(c(1, 0), -0.5, 1e-15);
  // One particle with all the weight: its position, zero covariance.
  const ParticleBelief point(x, v({0.0, 0.0, 1.0}));
  EXPECT_NEAR(point.mean()[1], 4.0, 1e-15);
  EXPECT_NEAR(point.covariance().cwiseAbs().maxCoeff(), 0.0, 1e-15);
}

TEST(ParticleBelief, SampleFromGaussianPriorHasItsMoments) {
  Vector mu(2);
  mu << 1.0, -2.0;
  Matrix sigma(2, 2);
  sigma << 2.0, 0.6, 0.6, 0.5;
  const ploss::GaussianPrior prior(mu, sigma);
  const int n = 20000;
  Stream s(51, Purpose::kTest, {1});
  const ParticleBelief b = ParticleBelief::sample(prior, n, s);
  ASSERT_EQ(b.size(), n);
  ASSERT_EQ(b.dim(), 2);
  EXPECT_NEAR(b.ess(), n, 1e-6);
  // Mean: 5 standard errors, SE_k = sqrt(Sigma_kk / n).
  const Vector m = b.mean();
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(m[k], mu[k], 5.0 * std::sqrt(sigma(k, k) / n));
  // Covariance: for Gaussian samples Var(S_ij) ~ (Sigma_ii Sigma_jj + Sigma_ij^2) / n; tolerance
  // 5 such standard errors (the O(1/n) bias of the population form is far below it).
  const Matrix c = b.covariance();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const double se = std::sqrt((sigma(i, i) * sigma(j, j) + sigma(i, j) * sigma(i, j)) / n);
      EXPECT_NEAR(c(i, j), sigma(i, j), 5.0 * se) << i << "," << j;
    }
  // Deterministic: the same stream key gives the same particles.
  Stream s2(51, Purpose::kTest, {1});
  EXPECT_EQ(ParticleBelief::sample(prior, n, s2).particles(), b.particles());
}

TEST(GaussianBelief, LogDetMatchesDirectDeterminant) {
  Vector mu(3);
  mu << 0.5, -1.0, 2.0;
  Matrix sigma(3, 3);
  sigma << 2.0, 0.3, -0.4, 0.3, 1.5, 0.2, -0.4, 0.2, 0.7;
  const ploss::GaussianBelief g(mu, sigma);
  EXPECT_EQ(g.dim(), 3);
  EXPECT_EQ(g.mean(), mu);
  EXPECT_EQ(g.covariance(), sigma);
  const double direct = std::log(Eigen::MatrixXd(sigma).determinant());
  EXPECT_NEAR(g.log_det_covariance(), direct, 1e-12);
  // A scaled identity: ln det(s I_d) = d ln s.
  const ploss::GaussianBelief iso(mu, Matrix::Identity(3, 3) * 0.01);
  EXPECT_NEAR(iso.log_det_covariance(), 3.0 * std::log(0.01), 1e-12);
}

TEST(GaussianBelief, InvalidCovarianceThrows) {
  Vector mu(2);
  mu << 0.0, 0.0;
  Matrix indefinite(2, 2);
  indefinite << 1.0, 2.0, 2.0, 1.0;
  EXPECT_THROW(ploss::GaussianBelief(mu, indefinite), Error);
  Matrix asymmetric(2, 2);
  asymmetric << 1.0, 0.5, 0.0, 1.0;
  EXPECT_THROW(ploss::GaussianBelief(mu, asymmetric), Error);
  Matrix with_nan = Matrix::Identity(2, 2);
  with_nan(1, 1) = kNaN;
  EXPECT_THROW(ploss::GaussianBelief(mu, with_nan), Error);
  EXPECT_THROW(ploss::GaussianBelief(mu, Matrix::Identity(3, 3)), Error);  // size mismatch
  EXPECT_THROW(ploss::GaussianBelief(mu, Matrix::Zero(2, 2)), Error);      // singular
  Vector bad_mu(2);
  bad_mu << 0.0, kNaN;
  EXPECT_THROW(ploss::GaussianBelief(bad_mu, Matrix::Identity(2, 2)), Error);
}

}  // namespace
