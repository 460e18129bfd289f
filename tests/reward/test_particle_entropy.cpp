// The Boers particle entropy: equal to a plain double loop, convergent to the Gaussian closed
// form, independent of the thread count, invariant under translation.
#include <gtest/gtest.h>
#include <omp.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "ploss/belief/particle_belief.hpp"
#include "ploss/filter/kalman_filter.hpp"
#include "ploss/filter/particle_filter.hpp"
#include "ploss/models/any_model.hpp"
#include "ploss/models/linear_gaussian_motion.hpp"
#include "ploss/models/linear_gaussian_observation.hpp"
#include "reward/kernel_hooks.hpp"  // the scalar reference kernel (not installed)
#include "ploss/models/priors.hpp"
#include "ploss/models/toy.hpp"
#include "ploss/reward/gaussian_entropy.hpp"
#include "ploss/reward/particle_entropy.hpp"

namespace {
using ploss::FilterStep;
using ploss::Matrix;
using ploss::ParticleBelief;
using ploss::Vector;
using ploss::rng::Purpose;
using ploss::rng::Stream;

// A random weighted step in d dimensions: prior and posterior particles within a unit box,
// random weights, and log-likelihoods of a Gaussian sensor, so that every exp() below is safe.
FilterStep random_step(int d, int n, std::uint64_t seed) {
  Stream s(seed, Purpose::kTest, {static_cast<std::uint64_t>(d)});
  Eigen::MatrixXd x(n, d), y(n, d);
  Eigen::VectorXd w(n), wp(n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < d; ++k) {
      x(i, k) = s.uniform();
      y(i, k) = s.uniform() + 0.3;
    }
    w[i] = s.uniform();
  }
  FilterStep step;
  step.prior = ParticleBelief(x, w);
  step.action = Vector::Constant(d, 0.3);
  step.observation = Vector::Constant(d, 0.8);
  step.log_likelihood.resize(n);
  for (int j = 0; j < n; ++j) {
    step.log_likelihood[j] = -(y.row(j).transpose() - step.observation).squaredNorm() / (2 * 0.2);
    wp[j] = step.prior.weight(j) * std::exp(step.log_likelihood[j]);
  }
  step.posterior = ParticleBelief(y, wp);
  step.log_evidence = std::log((w / w.sum()).dot(step.log_likelihood.array().exp().matrix()));
  return step;
}

// eq: differential_entropy written as plainly as possible: direct exp and log, no log-sum-exp.
template <class T>
double plain_entropy(const FilterStep& st, const T& motion) {
  const auto& w = st.prior.weights();
  const auto& wp = st.posterior.weights();
  double term1 = 0, term2 = 0, evidence = 0;
  for (int j = 0; j < st.posterior.size(); ++j) {
    term1 -= wp[j] * st.log_likelihood[j];
    double inner = 0;
    for (int i = 0; i < st.prior.size(); ++i)
      inner += w[i] * std::exp(motion.log_pdf(st.posterior.particle(j), st.prior.particle(i), st.action));
    term2 -= wp[j] * std::log(inner);
  }
  for (int i = 0; i < st.prior.size(); ++i) evidence += w[i] * std::exp(st.log_likelihood[i]);
  return term1 + term2 + std::log(evidence);
}

Matrix full_cov(int d) {
  Matrix c = Matrix::Identity(d, d) * 0.2;
  for (int k = 0; k + 1 < d; ++k) c(k, k + 1) = c(k + 1, k) = 0.05;
  return c;
}
}  // namespace

// Fast isotropic path, generic full-covariance path, Laplace and a type-erased model: all equal
// the plain double loop to 1e-12 relative, for d = 1, 2, 3.
TEST(ParticleEntropy, EqualsPlainDoubleLoop) {
  for (int d = 1; d <= 3; ++d) {
    for (std::uint64_t seed = 0; seed < 3; ++seed) {
      const auto st = random_step(d, 120 + 7 * static_cast<int>(seed), seed);
      const ploss::LinearGaussianMotion iso(d, 0.15);
      const ploss::LinearGaussianMotion full(full_cov(d));
      const ploss::LaplaceMotion laplace(d, 0.4);
      const ploss::AnyTransition any(full);
      ASSERT_TRUE(iso.isotropic_variance().has_value());
      if (d > 1) {
        ASSERT_FALSE(full.isotropic_variance().has_value());  // a 1x1 covariance is isotropic
      }
      const double r_iso = plain_entropy(st, iso), r_full = plain_entropy(st, full), r_lap = plain_entropy(st, laplace);
      EXPECT_NEAR(ploss::particle_entropy(st, iso), r_iso, 1e-12 * std::fabs(r_iso)) << "d " << d;
      EXPECT_NEAR(ploss::particle_entropy(st, full), r_full, 1e-12 * std::fabs(r_full)) << "d " << d;
      EXPECT_NEAR(ploss::particle_entropy(st, laplace), r_lap, 1e-12 * std::fabs(r_lap)) << "d " << d;
      EXPECT_NEAR(ploss::particle_entropy(st, any), r_full, 1e-12 * std::fabs(r_full)) << "d " << d;
      const auto t = ploss::particle_entropy_terms(st, iso);
      EXPECT_DOUBLE_EQ(t.value(), ploss::particle_entropy(st, iso));
      EXPECT_DOUBLE_EQ(ploss::EntropyReward(iso)(st), -ploss::particle_entropy(st, iso));
    }
  }
}

// On a linear-Gaussian step the exact posterior is the Kalman posterior, whose entropy is
// closed-form and does not depend on z. Over 16 seeds the estimator's root-mean-square error
// shrinks as N goes 250 -> 1000 -> 4000 (its Monte Carlo spread falls like 1/sqrt(N): measured
// about 0.04, 0.022 and 0.012 nats, so each ratio is ~2 while the RMSE over 16 seeds has a
// relative standard error of ~18%); at N = 4000 it is below 0.03 nats, 2.5 times the spread
// (the posterior entropy is 0.94 nats).
TEST(ParticleEntropy, ConvergesToGaussianClosedForm) {
  const ploss::LinearGaussianMotion motion(2, 0.1);
  const auto sensor = ploss::LinearGaussianObservation::identity(2, 0.2);
  Vector m0(2), a(2), z(2);
  m0 << 0, 0;
  a << 1, 0;
  z << 1.2, -0.1;
  const Matrix P0 = Matrix::Identity(2, 2) * 0.5;
  const double exact = ploss::gaussian_entropy(
      ploss::kalman_step(ploss::GaussianBelief(m0, P0), a, z, motion, sensor));
  constexpr int kSeeds = 16;
  std::vector<double> rmse;
  for (int n : {250, 1000, 4000}) {
    double sum2 = 0;
    for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
      Stream ps(seed, Purpose::kPrior, {static_cast<std::uint64_t>(n)});
      const auto b = ParticleBelief::sample(ploss::GaussianPrior(m0, P0), n, ps);
      Stream s(seed, Purpose::kTransition, {static_cast<std::uint64_t>(n)});
      const double e = ploss::particle_entropy(ploss::particle_filter_step(b, a, z, motion, sensor, s), motion) - exact;
      sum2 += e * e;
    }
    rmse.push_back(std::sqrt(sum2 / kSeeds));
  }
  EXPECT_GT(rmse[0], rmse[1]);
  EXPECT_GT(rmse[1], rmse[2]);
  EXPECT_LT(rmse[2], 0.03) << "rmse " << rmse[0] << " " << rmse[1] << " " << rmse[2] << " exact " << exact;
}

TEST(ParticleEntropy, SameBitsForOneAndTwoThreads) {
  const auto st = random_step(2, 700, 42);
  const ploss::LinearGaussianMotion motion(2, 0.15);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const double h1 = ploss::particle_entropy(st, motion);
  omp_set_num_threads(2);
  const double h2 = ploss::particle_entropy(st, motion);
  omp_set_num_threads(saved);
  EXPECT_EQ(h1, h2);
}

// Moving every particle, the observation and the sensor's frame by the same vector leaves H.
TEST(ParticleEntropy, TranslationInvariant) {
  const ploss::LinearGaussianMotion motion(2, 0.1);
  const auto sensor = ploss::LinearGaussianObservation::identity(2, 0.2);
  Stream ps(9, Purpose::kPrior);
  const auto b = ParticleBelief::sample(ploss::UniformBoxPrior(Vector::Zero(2), Vector::Ones(2)), 400, ps);
  Vector a(2), z(2), shift(2);
  a << 1, 0;
  z << 1.4, 0.6;
  shift << 100, -50;
  ParticleBelief moved = b;
  moved.mutable_particles().rowwise() += shift.transpose();
  Stream s1(9, Purpose::kTransition), s2(9, Purpose::kTransition);
  const double h = ploss::particle_entropy(ploss::particle_filter_step(b, a, z, motion, sensor, s1), motion);
  const double hm =
      ploss::particle_entropy(ploss::particle_filter_step(moved, a, z + shift, motion, sensor, s2), motion);
  EXPECT_NEAR(h, hm, 1e-9);
}

// The opt-in single-precision kernel (scenario.reward_precision = "float"): H within 2e-5 nats of
// the double kernel on steps of 25 to 1500 particles (measured at most 2.9e-6 on scenario 1,
// docs/PERFORMANCE.md; float rounds each distance to ~6e-8 relative), and really computed in
// float (it differs from the double H somewhere).
TEST(ParticleEntropy, FloatKernelWithinItsPrecision) {
  const ploss::LinearGaussianMotion motion(2, 0.1);
  bool differs = false;
  for (int n : {25, 175, 1500}) {
    for (std::uint64_t seed = 0; seed < 3; ++seed) {
      const auto st = random_step(2, n, 50 + seed);
      const double hd = ploss::particle_entropy(st, motion, ploss::KernelPrecision::kDouble);
      const double hf = ploss::particle_entropy(st, motion, ploss::KernelPrecision::kFloat);
      EXPECT_NEAR(hf, hd, 2e-5) << "n " << n << " seed " << seed;
      differs = differs || hf != hd;
      EXPECT_DOUBLE_EQ(ploss::EntropyReward(motion, ploss::KernelPrecision::kFloat)(st), -hf);
    }
  }
  EXPECT_TRUE(differs) << "the float kernel gave the double bits everywhere";
}

// The SIMD kernel's fallback: a posterior particle so far from every mean that its one-pass sum
// underflows (distance > 11.9 for s2 = 0.1) is recomputed with two passes. Far and near
// particles share SIMD blocks (every other one is far, distances 15 to 100), and the counts
// 1..19 cover whole blocks and tails of every lane width: each out_j equals the scalar max-shift
// reference to 1e-12 relative (double) and 1e-5 relative (float, whose fallback starts at -87).
TEST(ParticleEntropy, SimdFarParticleFallbackMatchesReference) {
  const double s2 = 0.1;
  Stream s(77, Purpose::kTest);
  for (int d : {1, 2, 3}) {
    for (int n_out : {1, 2, 5, 8, 13, 19}) {
      const int n_in = 40;
      Eigen::MatrixXd means(n_in, d), next(n_out, d);
      Eigen::VectorXd log_w(n_in);
      for (int i = 0; i < n_in; ++i) {
        for (int k = 0; k < d; ++k) means(i, k) = s.uniform();
        log_w[i] = std::log(s.uniform());
      }
      for (int j = 0; j < n_out; ++j) {
        const double far = (j % 2 == 0 && n_out > 1) ? 0.0 : s.uniform(15.0, 100.0);
        for (int k = 0; k < d; ++k) next(j, k) = s.uniform() + (k == 0 ? far : 0.0);
      }
      Eigen::VectorXd ref, got(n_out), got_f(n_out);
      ploss::detail::isotropic_kernel_log_sums_reference(means, log_w, next, s2, ref);
      ploss::detail::isotropic_kernel_log_sums(means, log_w, next, s2, got);
      ploss::detail::isotropic_kernel_log_sums_f32(means, log_w, next, s2, got_f);
      for (int j = 0; j < n_out; ++j) {
        ASSERT_TRUE(std::isfinite(got[j])) << "d " << d << " j " << j;
        EXPECT_NEAR(got[j], ref[j], 1e-12 * std::fabs(ref[j])) << "d " << d << " n_out " << n_out << " j " << j;
        EXPECT_NEAR(got_f[j], ref[j], 1e-5 * std::fabs(ref[j])) << "float d " << d << " n_out " << n_out << " j " << j;
      }
      if (n_out > 1) {
        EXPECT_LT(ref[1], -1000.0) << "particle 1 must be far (fallback lanes)";
      }
    }
  }
}

// The replicate-lane kernel: m kernels of one size with the replicates in the
// SIMD lanes give, replicate by replicate, the bits of one isotropic_kernel_log_sums call each,
// in double and in float, with far particles (the two-pass fallback) in some replicates and not
// in others, for m that do and do not fill the last block of lanes, and every dimension path
// (d = 1, 2, 3 unrolled, d = 5 generic).
TEST(ParticleEntropy, ReplicateLaneKernelSameBitsAsOneCallPerReplicate) {
  const double s2 = 0.1;
  Stream s(91, Purpose::kTest);
  for (int d : {1, 2, 3, 5}) {
    for (int m : {1, 2, 7, 13, 50}) {
      for (int n : {2, 9, 25}) {
        std::vector<Eigen::MatrixXd> means(static_cast<std::size_t>(m)), next(static_cast<std::size_t>(m));
        std::vector<Eigen::VectorXd> log_w(static_cast<std::size_t>(m));
        for (int r = 0; r < m; ++r) {
          auto& mu = means[static_cast<std::size_t>(r)];
          auto& x = next[static_cast<std::size_t>(r)];
          auto& lw = log_w[static_cast<std::size_t>(r)];
          mu.resize(n, d);
          x.resize(n, d);
          lw.resize(n);
          const double shift = s.uniform(-5.0, 5.0);  // replicates at different places
          for (int i = 0; i < n; ++i) {
            for (int k = 0; k < d; ++k) mu(i, k) = shift + s.uniform();
            lw[i] = r % 4 == 1 ? std::log(1.0 / n) : std::log(s.uniform());
          }
          for (int j = 0; j < n; ++j) {
            const double far = (r % 3 == 2 && j % 2 == 1) ? s.uniform(15.0, 100.0) : 0.0;
            for (int k = 0; k < d; ++k) x(j, k) = shift + s.uniform() + (k == 0 ? far : 0.0);
          }
        }
        for (auto prec : {ploss::KernelPrecision::kDouble, ploss::KernelPrecision::kFloat}) {
          std::vector<Eigen::VectorXd> got(static_cast<std::size_t>(m), Eigen::VectorXd(n));
          std::vector<ploss::detail::ReplicateKernelInput> in;
          for (int r = 0; r < m; ++r) {
            const auto u = static_cast<std::size_t>(r);
            in.push_back({means[u].data(), n, log_w[u].data(), next[u].data(), n, got[u].data()});
          }
          ploss::detail::isotropic_kernel_log_sums_replicates(in, n, n, d, s2, prec);
          for (int r = 0; r < m; ++r) {
            const auto u = static_cast<std::size_t>(r);
            Eigen::VectorXd want(n);
            ploss::detail::isotropic_kernel_log_sums(
                ploss::detail::KernelView{means[u].data(), n, log_w[u].data(), n, d, next[u].data(), n, n, s2, want.data()},
                prec);
            for (int j = 0; j < n; ++j)
              ASSERT_EQ(std::bit_cast<std::uint64_t>(got[u][j]), std::bit_cast<std::uint64_t>(want[j]))
                  << "d " << d << " m " << m << " n " << n << " r " << r << " j " << j << " float "
                  << (prec == ploss::KernelPrecision::kFloat) << ": " << got[u][j] << " vs " << want[j];
          }
        }
      }
    }
  }
}

// particle_entropies: the entropies of several steps in one call, the bits of particle_entropy
// of each, whichever kernel layout it picks (m = 50 at n = 25 takes the replicate lanes, m = 3
// at n = 64 one call per step), and through the type-erased transition.
TEST(ParticleEntropy, EntropiesOfSeveralStepsSameBitsAsOneByOne) {
  const ploss::LinearGaussianMotion motion(2, 0.1);
  const ploss::AnyTransition any(motion);
  const auto obs = ploss::LinearGaussianObservation::identity(2, 0.3);
  EXPECT_TRUE(ploss::detail::replicate_lanes_pay(50, 25, 25, ploss::KernelPrecision::kDouble));
  EXPECT_FALSE(ploss::detail::replicate_lanes_pay(3, 64, 64, ploss::KernelPrecision::kDouble));
  for (auto [m, n] : {std::pair{50, 25}, std::pair{3, 64}, std::pair{9, 5}}) {
    std::vector<ploss::FilterStep> st;
    ploss::ParticleFilterParams fp;
    fp.resampling = ploss::ParticleFilterParams::Resampling::kWhenEssBelow;  // unequal prior weights
    for (int r = 0; r < m; ++r) {
      Stream s(300 + static_cast<std::uint64_t>(r), Purpose::kTest);
      auto b = ParticleBelief::sample(ploss::UniformBoxPrior(Vector::Zero(2), Vector::Ones(2)), n, s);
      Vector a(2), z(2);
      a << 0.5, 0.1;
      z << 0.7, 0.4;
      auto s1 = ploss::particle_filter_step(b, a, z, motion, obs, s, fp);
      st.push_back(ploss::particle_filter_step(s1.posterior, a, z, motion, obs, s, fp));
    }
    std::vector<const ploss::FilterStep*> ptrs;
    for (const auto& x : st) ptrs.push_back(&x);
    for (auto prec : {ploss::KernelPrecision::kDouble, ploss::KernelPrecision::kFloat}) {
      std::vector<double> h1(static_cast<std::size_t>(m)), h2(static_cast<std::size_t>(m));
      ploss::particle_entropies(ptrs, motion, prec, h1.data());
      ploss::particle_entropies(ptrs, any, prec, h2.data());
      for (int r = 0; r < m; ++r) {
        const double want = ploss::particle_entropy(st[static_cast<std::size_t>(r)], motion, prec);
        EXPECT_EQ(std::bit_cast<std::uint64_t>(h1[static_cast<std::size_t>(r)]), std::bit_cast<std::uint64_t>(want));
        EXPECT_EQ(std::bit_cast<std::uint64_t>(h2[static_cast<std::size_t>(r)]), std::bit_cast<std::uint64_t>(want));
      }
    }
  }
}

// exp_nonpositive over an array (whole vectors, then the n % L last elements in one padded
// vector) gives every element the bits of a call on that element alone (the old tail, one
// vector per element), in place too; double and float, every n around the lane counts; and
// exp_nonpositive_sum the same values with their sum in index order.
TEST(ParticleEntropy, ExpNonPositiveArrayIsPerElement) {
  Stream s(77, Purpose::kTest);
  for (int n = 1; n <= 70; ++n) {
    std::vector<double> x(static_cast<std::size_t>(n)), y(x.size());
    std::vector<float> xf(x.size()), yf(x.size());
    for (int i = 0; i < n; ++i) {
      x[static_cast<std::size_t>(i)] = i % 11 == 3 ? -750.0 : -40.0 * s.uniform();  // 0 below -708 too
      xf[static_cast<std::size_t>(i)] = static_cast<float>(x[static_cast<std::size_t>(i)]);
    }
    ploss::detail::exp_nonpositive(x.data(), y.data(), n);
    ploss::detail::exp_nonpositive(xf.data(), yf.data(), n);
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      double one = 0.0;
      float onef = 0.0f;
      ploss::detail::exp_nonpositive(&x[k], &one, 1);
      ploss::detail::exp_nonpositive(&xf[k], &onef, 1);
      EXPECT_EQ(std::bit_cast<std::uint64_t>(y[k]), std::bit_cast<std::uint64_t>(one)) << "n " << n << " i " << i;
      EXPECT_EQ(std::bit_cast<std::uint32_t>(yf[k]), std::bit_cast<std::uint32_t>(onef)) << "n " << n << " i " << i;
      EXPECT_NEAR(y[k], std::exp(x[k]), 4e-16 * std::exp(x[k]));  // 1 ulp (bench/entropy_precision --check)
    }
    // exp_nonpositive_sum: the same values, and their sum in index order.
    std::vector<double> y2(x.size());
    const double sum = ploss::detail::exp_nonpositive_sum(x.data(), y2.data(), n);
    double ref = 0.0;
    for (int i = 0; i < n; ++i) ref += y[static_cast<std::size_t>(i)];
    EXPECT_EQ(std::bit_cast<std::uint64_t>(sum), std::bit_cast<std::uint64_t>(ref)) << "n " << n;
    EXPECT_EQ(y2, y) << "n " << n;
    std::vector<double> z = x;  // in place
    ploss::detail::exp_nonpositive(z.data(), z.data(), n);
    for (int i = 0; i < n; ++i)
      EXPECT_EQ(std::bit_cast<std::uint64_t>(z[static_cast<std::size_t>(i)]),
                std::bit_cast<std::uint64_t>(y[static_cast<std::size_t>(i)]));
  }
}

// weighted_neg_sums gives each sum the bits of weighted_neg_sum, for any number of sums around
// its block of eight: terms with w = 0 are skipped even where v is -inf or NaN (a particle with
// zero likelihood), a sum of no term stays +0.0, and -0.0 partial sums keep their sign.
TEST(ParticleEntropy, WeightedNegSumsAreWeightedNegSum) {
  Stream s(78, Purpose::kTest);
  const double inf = std::numeric_limits<double>::infinity();
  for (int m : {1, 7, 8, 9, 16, 17, 100}) {
    for (int n : {0, 1, 5, 33}) {
      std::vector<std::vector<double>> w(static_cast<std::size_t>(m)), v(w.size());
      for (int r = 0; r < m; ++r) {
        for (int j = 0; j < n; ++j) {
          const double u = s.uniform();
          const int kind = static_cast<int>(s.below(6));
          w[static_cast<std::size_t>(r)].push_back(kind == 0 ? 0.0 : kind == 1 ? 1e-300 : u);
          v[static_cast<std::size_t>(r)].push_back(kind == 0 ? (u < 0.5 ? -inf : std::nan(""))
                                                   : kind == 2 ? -0.0
                                                   : kind == 3 ? 1e300 : s.normal());
        }
      }
      std::vector<const double*> wp, vp;
      for (int r = 0; r < m; ++r) {
        wp.push_back(w[static_cast<std::size_t>(r)].data());
        vp.push_back(v[static_cast<std::size_t>(r)].data());
      }
      std::vector<double> got(static_cast<std::size_t>(m));
      ploss::detail::weighted_neg_sums(wp, vp, n, got.data());
      for (int r = 0; r < m; ++r)
        ASSERT_EQ(std::bit_cast<std::uint64_t>(got[static_cast<std::size_t>(r)]),
                  std::bit_cast<std::uint64_t>(ploss::detail::weighted_neg_sum(wp[static_cast<std::size_t>(r)],
                                                                               vp[static_cast<std::size_t>(r)], n)))
            << "m " << m << " n " << n << " r " << r;
    }
  }
}
