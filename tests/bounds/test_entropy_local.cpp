// Local (cutoff) bounds on the particle entropy (bounds/entropy_local.hpp): they contain the exact
// entropy on random beliefs (1-D and 2-D, many seeds, several cutoffs, equal and unequal
// weights), equal it when the cutoff covers everything, tighten as the cutoff grows, give the same
// bits for any thread count, and refuse bad inputs.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ploss/belief/particle_belief.hpp"
#include "ploss/bounds/entropy_local.hpp"
#include "ploss/core/error.hpp"
#include "ploss/filter/particle_filter.hpp"
#include "ploss/models/linear_gaussian_motion.hpp"
#include "ploss/models/linear_gaussian_observation.hpp"
#include "ploss/models/priors.hpp"
#include "ploss/reward/particle_entropy.hpp"

namespace {
using ploss::FilterStep;
using ploss::LocalEntropyBounds;
using ploss::ParticleBelief;
using ploss::Vector;
using ploss::rng::Purpose;
using ploss::rng::Stream;

constexpr double kInf = std::numeric_limits<double>::infinity();

// One filter step from a Gaussian belief `spread` motion standard deviations wide (seeded), with
// the motion N(x + a, s2 I), a Gaussian sensor of variance obs_var, and, when `weighted`, no
// resampling (unequal propagated weights from a first update).
struct World {
  int dim;
  double s2, spread, obs_var;
  bool weighted;
};
FilterStep step_of(const World& w, int n, std::uint64_t seed, const ploss::LinearGaussianMotion& motion) {
  Stream s(seed, Purpose::kTest, {static_cast<std::uint64_t>(n), static_cast<std::uint64_t>(w.dim)});
  const ploss::GaussianPrior prior(Vector::Zero(w.dim), ploss::Matrix::Identity(w.dim, w.dim) * (w.spread * w.spread * w.s2));
  ParticleBelief b = ParticleBelief::sample(prior, n, s);
  const auto sensor = ploss::LinearGaussianObservation::identity(w.dim, w.obs_var);
  ploss::ParticleFilterParams fp;
  if (w.weighted) {  // an ESS threshold no step reaches: the weights stay unequal
    fp.resampling = ploss::ParticleFilterParams::Resampling::kWhenEssBelow;
    fp.ess_fraction = 1e-9;
  }
  Vector a = Vector::Constant(w.dim, 0.3);
  Vector x = Vector::Constant(w.dim, 0.2 * w.spread * std::sqrt(w.s2));
  if (w.weighted) b = ploss::particle_filter_step(b, a, sensor.sample(x, s), motion, sensor, s, fp).posterior;
  return ploss::particle_filter_step(b, a, sensor.sample(x, s), motion, sensor, s, fp);
}

// H_low <= H <= H_up up to the rounding of differently ordered sums (the search widens by 1e-9).
void expect_contains(const LocalEntropyBounds& b, double h, const std::string& what) {
  const double tol = 1e-12 * (1.0 + std::fabs(h));
  ASSERT_TRUE(b.evaluated) << what;
  EXPECT_LE(b.bounds.lower, h + tol) << what << " lower " << b.bounds.lower << " H " << h;
  EXPECT_LE(h, b.bounds.upper + tol) << what << " upper " << b.bounds.upper << " H " << h;
}

const std::vector<World>& worlds() {
  static const std::vector<World> w = {
      {1, 0.01, 7.0, 0.5, false}, {1, 0.1, 2.0, 0.05, true}, {2, 0.01, 7.0, 0.5, false},
      {2, 0.1, 1.5, 0.1, false},  {2, 0.04, 12.0, 2.0, true}, {3, 0.02, 5.0, 0.3, false}};
  return w;
}
}  // namespace

TEST(EntropyLocalBounds, ContainTheEntropyOnRandomBeliefs) {
  int checked = 0, narrow = 0;
  for (const World& w : worlds()) {
    const ploss::LinearGaussianMotion motion(w.dim, w.s2);
    for (std::uint64_t seed = 1; seed <= 12; ++seed) {
      const FilterStep st = step_of(w, 150 + 25 * static_cast<int>(seed % 4), seed, motion);
      const double h = ploss::particle_entropy(st, motion);
      for (double r : {0.5, 1.0, 2.0, 3.0, 4.0, 5.0}) {
        const LocalEntropyBounds b = ploss::entropy_local_bounds(st, motion, r);
        expect_contains(b, h, "dim " + std::to_string(w.dim) + " seed " + std::to_string(seed) + " r " + std::to_string(r));
        ++checked;
        if (r == 5.0 && b.bounds.upper - b.bounds.lower < 1e-3) ++narrow;
      }
    }
  }
  EXPECT_EQ(checked, 6 * 12 * 6);
  EXPECT_GE(narrow, 6 * 12 / 2);  // at r = 5 most intervals are under a milli-nat
}

TEST(EntropyLocalBounds, EqualTheEntropyWhenTheCutoffCoversEverything) {
  for (const World& w : worlds()) {
    const ploss::LinearGaussianMotion motion(w.dim, w.s2);
    const FilterStep st = step_of(w, 120, 7, motion);
    const double h = ploss::particle_entropy(st, motion);
    for (double r : {kInf, 100.0}) {
      const LocalEntropyBounds b = ploss::entropy_local_bounds(st, motion, r);
      ASSERT_TRUE(b.evaluated);
      EXPECT_EQ(b.kernel_terms, 120LL * 120);  // every window is every mean
      EXPECT_EQ(b.bounds.lower, b.bounds.upper) << "no tail";
      EXPECT_NEAR(b.bounds.lower, h, 1e-12 * (1.0 + std::fabs(h)));  // the same terms, summed in another order
    }
  }
}

TEST(EntropyLocalBounds, TightenAsTheCutoffGrows) {
  // Integer steps keep each mean's shell radius from shrinking: both ends move monotonically.
  for (const World& w : worlds()) {
    const ploss::LinearGaussianMotion motion(w.dim, w.s2);
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const FilterStep st = step_of(w, 200, 100 + seed, motion);
      LocalEntropyBounds prev = ploss::entropy_local_bounds(st, motion, 1.0);
      for (double r = 2.0; r <= 7.0; r += 1.0) {
        const LocalEntropyBounds b = ploss::entropy_local_bounds(st, motion, r);
        const double tol = 1e-12 * (1.0 + std::fabs(b.bounds.lower));
        EXPECT_GE(b.bounds.lower, prev.bounds.lower - tol) << "r " << r;
        EXPECT_LE(b.bounds.upper, prev.bounds.upper + tol) << "r " << r;
        EXPECT_GE(b.kernel_terms, prev.kernel_terms) << "r " << r;
        prev = b;
      }
    }
  }
}

TEST(EntropyLocalBounds, CostFewerTermsOnWideBeliefs) {
  // Beliefs 7 motion standard deviations wide (the light-dark world's prior): at r = 5 the
  // windows hold a small part of the N^2 terms, and a max_cost below their cost skips the kernel
  // (or, where the means' spread says so, the windows themselves).
  const World w{2, 0.01, 7.0, 0.5, false};
  const ploss::LinearGaussianMotion motion(2, w.s2);
  const FilterStep st = step_of(w, 1000, 3, motion);
  const LocalEntropyBounds b = ploss::entropy_local_bounds(st, motion, 5.0);
  ASSERT_TRUE(b.evaluated);
  EXPECT_LT(b.kernel_terms, 1000LL * 1000 / 2);
  const LocalEntropyBounds skipped =
      ploss::entropy_local_bounds(st, motion, 5.0, ploss::local_bounds_cost(b.kernel_terms, 1000) - 1);
  EXPECT_FALSE(skipped.evaluated);
  EXPECT_TRUE(skipped.kernel_terms == b.kernel_terms || skipped.kernel_terms == 0);
  EXPECT_FALSE(ploss::entropy_local_bounds(st, motion, 5.0, 1000.0 * 1000 / 20).evaluated);  // the spread alone
}

TEST(EntropyLocalBounds, SameBitsForAnyThreadCount) {
  const World w{2, 0.01, 7.0, 0.5, true};
  const ploss::LinearGaussianMotion motion(2, w.s2);
  const FilterStep st = step_of(w, 1500, 5, motion);  // windows above 2^16 terms: blocks in parallel
  const int saved = omp_get_max_threads();
  std::vector<LocalEntropyBounds> r;
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    r.push_back(ploss::entropy_local_bounds(st, motion, 4.0));
  }
  omp_set_num_threads(saved);
  ASSERT_GT(r[0].kernel_terms, 1 << 16);
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(r[0].bounds.lower, r[static_cast<std::size_t>(k)].bounds.lower);
    EXPECT_EQ(r[0].bounds.upper, r[static_cast<std::size_t>(k)].bounds.upper);
  }
}

TEST(EntropyLocalBounds, BadInputsThrow) {
  const World w{2, 0.01, 7.0, 0.5, false};
  const ploss::LinearGaussianMotion motion(2, w.s2);
  const FilterStep st = step_of(w, 50, 1, motion);
  EXPECT_THROW((void)ploss::entropy_local_bounds(st, motion, 0.0), ploss::Error);
  EXPECT_THROW((void)ploss::entropy_local_bounds(st, motion, -1.0), ploss::Error);
  ploss::Matrix q(2, 2);
  q << 0.1, 0.03, 0.03, 0.05;
  const ploss::LinearGaussianMotion anisotropic(q);
  EXPECT_FALSE(ploss::local_bounds_apply(anisotropic));
  EXPECT_TRUE(ploss::local_bounds_apply(motion));
  EXPECT_THROW((void)ploss::entropy_local_bounds(st, anisotropic, 4.0), ploss::Error);
}
