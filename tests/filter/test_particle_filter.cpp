// The bootstrap particle filter: agreement with the Kalman filter, degenerate updates reported
// without NaN, and the documented order of random draws.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>

#include <cmath>
#include <limits>

#include "ploss/belief/particle_belief.hpp"
#include "ploss/filter/kalman_filter.hpp"
#include "ploss/filter/particle_filter.hpp"
#include "ploss/models/any_model.hpp"
#include "ploss/models/beacon_observation.hpp"
#include "ploss/models/linear_gaussian_motion.hpp"
#include "ploss/models/linear_gaussian_observation.hpp"
#include "ploss/models/priors.hpp"
#include "ploss/reward/particle_entropy.hpp"
#include "core/simd_exp.hpp"  // exp_nonpositive: weigh's exponential (not installed)

namespace {
using ploss::Matrix;
using ploss::ParticleBelief;
using ploss::Vector;
using ploss::rng::Purpose;
using ploss::rng::Stream;

Vector vec(std::initializer_list<double> v) {
  Vector x(static_cast<Eigen::Index>(v.size()));
  Eigen::Index k = 0;
  for (double e : v) x[k++] = e;
  return x;
}

bool same_bits(const ParticleBelief& a, const ParticleBelief& b) {
  return a.particles() == b.particles() && a.weights() == b.weights();
}

// A sensor that explains nothing: every log-likelihood is -inf.
struct BlindSensor {
  int state_dim() const { return 1; }
  int obs_dim() const { return 1; }
  Vector sample(const Vector& x, Stream&) const { return x; }
  double log_pdf(const Vector&, const Vector&) const { return -std::numeric_limits<double>::infinity(); }
};
}  // namespace

// Five steps on a 2-D linear-Gaussian model with N = 20000 particles: the weighted mean and
// covariance stay within Monte Carlo error of the Kalman filter's. The error of a mean estimate
// from an ESS-particle weighted set is sqrt(P_kk / ESS); resampling ancestry and the accumulation
// over steps inflate it by at most sqrt(3) here, hence tol = 5 sqrt(3 P_kk / ESS) (5 standard
// errors); for a variance, the standard error is P_kk sqrt(2 / ESS), same inflation.
TEST(ParticleFilter, ConvergesToKalmanOnLinearGaussian) {
  const int n = 20000;
  const ploss::LinearGaussianMotion motion(2, 0.1);
  const auto sensor = ploss::LinearGaussianObservation::identity(2, 0.2);
  const Matrix P0 = Matrix::Identity(2, 2) * 0.5;
  ploss::GaussianBelief kf(vec({0, 0}), P0);
  Stream prior_stream(10, Purpose::kPrior);
  ParticleBelief pf = ParticleBelief::sample(ploss::GaussianPrior(vec({0, 0}), P0), n, prior_stream);
  Stream truth(10, Purpose::kObservation);
  Vector x = ploss::GaussianPrior(vec({0, 0}), P0).sample(truth);
  for (int t = 0; t < 5; ++t) {
    const Vector a = vec({1.0, 0.5 * t});
    x = motion.sample(x, a, truth);
    const Vector z = sensor.sample(x, truth);
    kf = ploss::kalman_step(kf, a, z, motion, sensor);
    Stream s(10, Purpose::kTransition, {0, static_cast<std::uint64_t>(t)});
    const auto step = ploss::particle_filter_step(pf, a, z, motion, sensor, s);
    pf = step.posterior;
    const double ess = step.report.posterior_ess;
    // The tolerances below scale with 1/ess; this guard only keeps the normal approximation of the
    // weighted estimates sound (ESS depends on how far the drawn z falls from the prediction).
    ASSERT_GT(ess, 0.1 * n);
    const Vector m = pf.mean();
    const Matrix C = pf.covariance();
    for (int k = 0; k < 2; ++k) {
      const double Pkk = kf.covariance()(k, k);
      EXPECT_NEAR(m[k], kf.mean()[k], 5 * std::sqrt(3 * Pkk / ess)) << "step " << t << " coord " << k;
      EXPECT_NEAR(C(k, k), Pkk, 5 * Pkk * std::sqrt(3 * 2.0 / ess)) << "step " << t << " coord " << k;
    }
    EXPECT_NEAR(C(0, 1), kf.covariance()(0, 1), 5 * std::sqrt(3 * kf.covariance()(0, 0) * kf.covariance()(1, 1) / ess));
  }
}

// An observation 50 sensor standard deviations from every particle: every likelihood underflows
// in the linear domain (ln O < -1250), yet the log-domain update stays finite, concentrates on
// the particle nearest to z, and is reported.
TEST(ParticleFilter, FarObservationIsFiniteAndReported) {
  const ploss::LinearGaussianMotion motion(2, 0.1);
  const double sensor_var = 0.01;
  const auto sensor = ploss::LinearGaussianObservation::identity(2, sensor_var);
  Stream ps(3, Purpose::kPrior);
  const auto b = ParticleBelief::sample(ploss::UniformBoxPrior(vec({0, 0}), vec({1, 1})), 500, ps);
  const Vector a = vec({1, 0});
  // The propagated particles lie near [1, 2] x [0, 1] (motion sd 0.32), so z = (12, 0.5) is about
  // 10 away: ~100 sensor standard deviations (0.1). The assertion below checks at least 50.
  const Vector z = vec({12.0, 0.5});
  Stream s(3, Purpose::kTransition);
  const auto step = ploss::particle_filter_step(b, a, z, motion, sensor, s);
  const double far = (step.posterior.particles().col(0).array() - z[0]).abs().minCoeff();
  ASSERT_GT(far, 50 * std::sqrt(sensor_var));
  EXPECT_TRUE(step.report.likelihood_underflow);
  EXPECT_FALSE(step.report.no_support);
  EXPECT_TRUE(step.report.ess_collapse);
  EXPECT_TRUE(step.posterior.weights().allFinite());
  EXPECT_NEAR(step.posterior.weights().sum(), 1.0, 1e-12);
  EXPECT_TRUE(std::isfinite(step.log_evidence));
  Eigen::Index best_w, best_ll;
  step.posterior.weights().maxCoeff(&best_w);
  step.log_likelihood.maxCoeff(&best_ll);
  EXPECT_EQ(best_w, best_ll);
  const double H = ploss::particle_entropy(step, motion);
  EXPECT_TRUE(std::isfinite(H));
  ploss::FilterCounters counters;
  counters.add(step.report);
  EXPECT_EQ(counters.likelihood_underflow, 1);
  EXPECT_EQ(counters.ess_collapse, 1);
}

TEST(ParticleFilter, NoSupportKeepsPriorWeightsWithoutNaN) {
  const ploss::LinearGaussianMotion motion(1, 0.1);
  Stream ps(4, Purpose::kPrior);
  const auto b = ParticleBelief::sample(ploss::UniformBoxPrior(vec({0}), vec({1})), 50, ps);
  Stream s(4, Purpose::kTransition);
  const auto step = ploss::particle_filter_step(b, vec({1}), vec({0}), motion, BlindSensor{}, s);
  EXPECT_TRUE(step.report.no_support);
  EXPECT_TRUE(step.posterior.weights().isApprox(step.prior.weights(), 1e-14));
  EXPECT_FALSE(std::isnan(step.log_evidence));
}

// Documented draw order: the resampler's uniform, then particle 0, 1, ... transition noise.
TEST(ParticleFilter, DrawOrderIsResampleThenPropagate) {
  const ploss::LinearGaussianMotion motion(2, 0.1);
  const auto sensor = ploss::LinearGaussianObservation::identity(2, 0.2);
  Eigen::MatrixXd x(4, 2);
  x << 0, 0, 1, 0, 0, 1, 1, 1;
  const ParticleBelief b(x, Eigen::Vector4d(0.1, 0.2, 0.3, 0.4));
  const Vector a = vec({0.5, 0.5}), z = vec({1, 1});
  Stream s1(8, Purpose::kTransition);
  const auto step = ploss::particle_filter_step(b, a, z, motion, sensor, s1);

  Stream s2(8, Purpose::kTransition);
  const auto idx = ploss::low_variance_resample(std::span<const double>(b.weights().data(), 4), 4, s2);
  ParticleBelief expect_prior(4, 2);
  for (int k = 0; k < 4; ++k) expect_prior.set_particle(k, b.particle(idx[static_cast<std::size_t>(k)]));
  const auto expect_post = ploss::propagate(expect_prior, a, motion, s2);
  EXPECT_TRUE(same_bits(step.prior, expect_prior));
  EXPECT_EQ(step.posterior.particles(), expect_post.particles());
  EXPECT_TRUE(step.report.resampled);
}

TEST(ParticleFilter, SameKeySameBitsAndEssThresholdSkipsResampling) {
  const ploss::LinearGaussianMotion motion(2, 0.1);
  const auto sensor = ploss::LinearGaussianObservation::identity(2, 0.2);
  Stream ps(5, Purpose::kPrior);
  const auto b = ParticleBelief::sample(ploss::UniformBoxPrior(vec({0, 0}), vec({1, 1})), 300, ps);
  const Vector a = vec({1, 0}), z = vec({1.5, 0.5});
  Stream s1(5, Purpose::kTransition, {0, 1}), s2(5, Purpose::kTransition, {0, 1}), s3(5, Purpose::kTransition, {0, 2});
  const auto r1 = ploss::particle_filter_step(b, a, z, motion, sensor, s1);
  const auto r2 = ploss::particle_filter_step(b, a, z, motion, sensor, s2);
  const auto r3 = ploss::particle_filter_step(b, a, z, motion, sensor, s3);
  EXPECT_TRUE(same_bits(r1.posterior, r2.posterior));
  EXPECT_FALSE(same_bits(r1.posterior, r3.posterior));

  // Uniform weights have ESS = N: with an ESS threshold the input is propagated as it is.
  ploss::ParticleFilterParams p;
  p.resampling = ploss::ParticleFilterParams::Resampling::kWhenEssBelow;
  const ploss::ParticleFilter filter(motion, sensor, p);
  Stream s4(6, Purpose::kTransition), s5(6, Purpose::kTransition);
  const auto r4 = filter.step(b, a, z, s4);
  EXPECT_FALSE(r4.report.resampled);
  EXPECT_EQ(r4.posterior.particles(), ploss::propagate(b, a, motion, s5).particles());

  p.ess_fraction = 0.0;
  EXPECT_THROW((void)ploss::ParticleFilter(motion, sensor, p), ploss::Error);
}

// Variance floors reached are counted: particles propagated onto a beacon have their noise
// clamped to the floor (the beacon model's at_variance_floor), particles far away do not.
TEST(ParticleFilter, VarianceFloorHitsAreReported) {
  ploss::BeaconObservationParams p;
  p.beacons = {vec({0.5, 0.5})};
  p.var_floor = 0.01;  // w d2 <= 0.01 within d = sqrt(0.1) ~ 0.32 of the beacon
  const ploss::BeaconObservation sensor(p);
  const ploss::LinearGaussianMotion motion(2, 0.001);
  Stream ps(7, Purpose::kPrior);
  const auto near = ParticleBelief::sample(ploss::UniformBoxPrior(vec({0.4, 0.4}), vec({0.6, 0.6})), 200, ps);
  const auto far = ParticleBelief::sample(ploss::UniformBoxPrior(vec({5, 5}), vec({6, 6})), 200, ps);
  Stream s1(7, Purpose::kTransition), s2(7, Purpose::kTransition);
  const auto a = vec({0, 0});
  const auto st_near = ploss::particle_filter_step(near, a, vec({0.5, 0.5}), motion, sensor, s1);
  const auto st_far = ploss::particle_filter_step(far, a, vec({5.5, 5.5}), motion, sensor, s2);
  EXPECT_EQ(st_near.report.variance_floor_hits, 200);
  EXPECT_EQ(st_far.report.variance_floor_hits, 0);
  // Through the type-erased wrapper too, and summed by the counters.
  Stream s3(7, Purpose::kTransition);
  const auto st_any = ploss::particle_filter_step(near, a, vec({0.5, 0.5}), ploss::AnyTransition(motion),
                                                  ploss::AnyObservation(sensor), s3);
  EXPECT_EQ(st_any.report.variance_floor_hits, 200);
  ploss::FilterCounters c;
  c.add(st_near.report);
  c.add(st_far.report);
  EXPECT_EQ(c.variance_floor, 1);
}

// The filter weighs with log_pdf_floored (one nearest-beacon search per particle): it must be
// log_pdf bit for bit, with the flag of at_variance_floor, for both laws and behind AnyObservation.
TEST(ParticleFilter, FlooredLogPdfIsLogPdfBitForBit) {
  for (auto law : {ploss::BeaconNoise::kCapped, ploss::BeaconNoise::kQuadratic}) {
    ploss::BeaconObservationParams p;
    p.beacons = {vec({0.5, 0.5}), vec({2.0, 1.0})};
    p.law = law;
    p.var_floor = 0.01;
    const ploss::BeaconObservation sensor(p);
    const ploss::AnyObservation any(sensor);
    Stream s(3, Purpose::kPrior);
    int floored_seen = 0;
    for (int k = 0; k < 2000; ++k) {
      const auto x = vec({3 * s.uniform() - 0.5, 2 * s.uniform() - 0.5});
      const auto z = vec({3 * s.uniform() - 0.5, 2 * s.uniform() - 0.5});
      bool f1 = false, f2 = false;
      const double a = sensor.log_pdf_floored(z, x, f1);
      const double b = any.log_pdf_floored(z, x, f2);
      EXPECT_EQ(std::bit_cast<std::uint64_t>(a), std::bit_cast<std::uint64_t>(sensor.log_pdf(z, x)));
      EXPECT_EQ(std::bit_cast<std::uint64_t>(b), std::bit_cast<std::uint64_t>(a));
      EXPECT_EQ(f1, sensor.at_variance_floor(x));
      EXPECT_EQ(f2, f1);
      floored_seen += f1;
    }
    EXPECT_GT(floored_seen, 0) << "the test needs states at the floor";
  }
}

namespace {
// weigh as it was written before its equal-weights passes (one loop: ln w_i per run of equal
// weights, the running max, the NaN flag; then exp_nonpositive and the sum in index order):
// the reference for the bits of the posterior weights, the evidence and the report.
ploss::FilterStep weigh_reference(const ploss::FilterStep& in, const ploss::ParticleFilterParams& p) {
  ploss::FilterStep step = in;
  const int n = step.prior.size();
  std::vector<double> lw(static_cast<std::size_t>(n));
  double m = -std::numeric_limits<double>::infinity();
  bool nan = false;
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    lw[k] = std::log(step.prior.weight(i)) + step.log_likelihood[i];
    m = lw[k] > m ? lw[k] : m;
    nan = nan || std::isnan(lw[k]);
  }
  step.report.max_log_likelihood = step.log_likelihood.maxCoeff();
  step.report.likelihood_underflow =
      step.report.max_log_likelihood < std::log(std::numeric_limits<double>::min());
  if (!nan && std::isfinite(m)) {
    Eigen::VectorXd e(n);
    for (int i = 0; i < n; ++i) {
      const double x = lw[static_cast<std::size_t>(i)] - m;
      ploss::detail::exp_nonpositive(&x, &e[i], 1);
    }
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += e[i];
    step.log_evidence = m + std::log(sum);
    step.posterior.set_weights(e);
  } else {
    step.report.no_support = true;
    step.posterior.set_weights(step.prior.weights());
    step.log_evidence = std::numeric_limits<double>::lowest();
  }
  step.report.posterior_ess = step.posterior.ess();
  step.report.ess_collapse = step.report.posterior_ess < p.ess_collapse_fraction * n;
  return step;
}
}  // namespace

// weigh's equal-weights passes (every step after resampling) and its general loop give the
// reference's bits: random log-likelihoods, -inf among them, all -inf, a NaN, a +inf, signed
// zeros, values below ln DBL_MIN; equal weights of several n in turn (the kept ln w) and unequal
// weights; every n around the SIMD lane counts.
TEST(ParticleFilter, WeighIsTheOneLoopReference) {
  const ploss::ParticleFilterParams params;
  Stream s(91, Purpose::kTest);
  const double inf = std::numeric_limits<double>::infinity();
  int cases = 0;
  for (int n : {1, 2, 3, 7, 8, 9, 16, 25, 33, 100, 175}) {
    for (int variant = 0; variant < 8; ++variant) {
      for (bool equal : {true, false}) {
        ploss::FilterStep step;
        step.prior = ParticleBelief(n, 1);
        if (!equal) {
          Eigen::VectorXd w(n);
          for (int i = 0; i < n; ++i) w[i] = 0.1 + s.uniform();
          step.prior.set_weights(w);
        }
        step.posterior = step.prior;
        step.log_likelihood.resize(n);
        for (int i = 0; i < n; ++i) step.log_likelihood[i] = -40.0 * s.uniform();
        auto& ll = step.log_likelihood;
        switch (variant) {
          case 1: ll[n / 2] = -inf; break;
          case 2: ll.setConstant(-inf); break;
          case 3: ll[n - 1] = std::numeric_limits<double>::quiet_NaN(); break;
          case 4: ll[0] = inf; break;
          case 5: ll.setConstant(-0.0); ll[n - 1] = 0.0; break;
          case 6: ll.array() -= 800.0; break;  // every likelihood below DBL_MIN
          case 7: ll.setConstant(-0.0); break;
          default: break;
        }
        const ploss::FilterStep ref = weigh_reference(step, params);
        ploss::detail::weigh(step, params);
        ++cases;
        EXPECT_EQ(std::bit_cast<std::uint64_t>(step.log_evidence), std::bit_cast<std::uint64_t>(ref.log_evidence))
            << "n " << n << " variant " << variant << " equal " << equal;
        for (int i = 0; i < n; ++i)
          EXPECT_EQ(std::bit_cast<std::uint64_t>(step.posterior.weight(i)),
                    std::bit_cast<std::uint64_t>(ref.posterior.weight(i)))
              << "n " << n << " variant " << variant << " equal " << equal << " i " << i;
        EXPECT_EQ(step.report.no_support, ref.report.no_support);
        EXPECT_EQ(step.report.likelihood_underflow, ref.report.likelihood_underflow);
        EXPECT_EQ(step.report.ess_collapse, ref.report.ess_collapse);
        EXPECT_EQ(std::bit_cast<std::uint64_t>(step.report.posterior_ess),
                  std::bit_cast<std::uint64_t>(ref.report.posterior_ess));
        EXPECT_EQ(std::bit_cast<std::uint64_t>(step.report.max_log_likelihood),
                  std::bit_cast<std::uint64_t>(ref.report.max_log_likelihood));
      }
    }
  }
  EXPECT_EQ(cases, 11 * 8 * 2);
}

// propagate_into into a belief of b's shape (weights copied, particles written by sample_n) and
// into a fresh one (a copy of b first) give the same bits.
TEST(ParticleFilter, PropagateIntoReusedStorageIsPropagate) {
  const ploss::AnyTransition motion{ploss::LinearGaussianMotion(2, 0.1)};
  Stream ps(5, Purpose::kPrior);
  ParticleBelief b = ParticleBelief::sample(ploss::UniformBoxPrior(vec({0, 0}), vec({1, 1})), 37, ps);
  Eigen::VectorXd w(37);
  for (int i = 0; i < 37; ++i) w[i] = 1.0 + i % 5;
  b.set_weights(w);
  ParticleBelief reused = ParticleBelief::sample(ploss::UniformBoxPrior(vec({3, 3}), vec({4, 4})), 37, ps);
  Stream s1(6, Purpose::kTransition), s2(6, Purpose::kTransition);
  ploss::propagate_into(b, vec({1, 0}), motion, s1, reused);
  const ParticleBelief fresh = ploss::propagate(b, vec({1, 0}), motion, s2);
  EXPECT_TRUE(same_bits(reused, fresh));
  EXPECT_EQ(reused.weights(), b.weights());
  ParticleBelief wrong(3, 2);
  EXPECT_THROW(wrong.copy_weights(b), ploss::Error);
}
