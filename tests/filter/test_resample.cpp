// The low-variance resampler: copy counts are floor or ceil of M w_i, and their expectation is
// exactly M w_i.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ploss/core/error.hpp"
#include "ploss/filter/resample.hpp"
#include "ploss/rng/stream.hpp"

namespace {
using ploss::rng::Purpose;
using ploss::rng::Stream;

std::vector<double> random_weights(int n, std::uint64_t seed) {
  Stream s(seed, Purpose::kTest, {1});
  std::vector<double> w(static_cast<std::size_t>(n));
  double total = 0;
  for (auto& x : w) total += (x = s.uniform() * s.uniform());  // skewed weights
  for (auto& x : w) x /= total;
  return w;
}

std::vector<int> counts(const std::vector<int>& idx, int n) {
  std::vector<int> c(static_cast<std::size_t>(n), 0);
  for (int i : idx) ++c[static_cast<std::size_t>(i)];
  return c;
}
}  // namespace

TEST(LowVarianceResample, CopyCountsAreFloorOrCeilOfMw) {
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const int n = 137;
    for (int m : {137, 50, 400}) {
      const auto w = random_weights(n, seed);
      Stream s(seed, Purpose::kResample);
      const auto idx = ploss::low_variance_resample(w, m, s);
      ASSERT_EQ(static_cast<int>(idx.size()), m);
      const auto c = counts(idx, n);
      for (int i = 0; i < n; ++i) {
        const double mw = m * w[static_cast<std::size_t>(i)];
        // 1e-9 absorbs rounding of the cumulative sum when m w_i is within 1e-9 of an integer.
        EXPECT_GE(c[static_cast<std::size_t>(i)], std::floor(mw - 1e-9)) << "seed " << seed << " i " << i;
        EXPECT_LE(c[static_cast<std::size_t>(i)], std::ceil(mw + 1e-9)) << "seed " << seed << " i " << i;
      }
      for (std::size_t k = 1; k < idx.size(); ++k) EXPECT_LE(idx[k - 1], idx[k]);  // non-decreasing
    }
  }
}

// count_i = floor(M w_i) + Bernoulli(frac(M w_i)), so its mean over S seeds is M w_i within
// 5 sqrt(f (1 - f) / S) (5 standard errors).
TEST(LowVarianceResample, MeanCountOverSeedsIsMw) {
  const int n = 40, m = 40, seeds = 4000;
  const auto w = random_weights(n, 123);
  std::vector<double> mean(static_cast<std::size_t>(n), 0.0);
  for (int seed = 0; seed < seeds; ++seed) {
    Stream s(static_cast<std::uint64_t>(seed), Purpose::kResample);
    const auto c = counts(ploss::low_variance_resample(w, m, s), n);
    for (int i = 0; i < n; ++i) mean[static_cast<std::size_t>(i)] += c[static_cast<std::size_t>(i)] / double(seeds);
  }
  for (int i = 0; i < n; ++i) {
    const double mw = m * w[static_cast<std::size_t>(i)], f = mw - std::floor(mw);
    EXPECT_NEAR(mean[static_cast<std::size_t>(i)], mw, 5 * std::sqrt(f * (1 - f) / seeds) + 1e-9) << "i " << i;
  }
}

TEST(LowVarianceResample, NeverPicksZeroWeightAndValidates) {
  const std::vector<double> w = {0.0, 0.5, 0.0, 0.5, 0.0};
  Stream s(1, Purpose::kResample);
  for (int i : ploss::low_variance_resample(w, 1000, s)) EXPECT_TRUE(i == 1 || i == 3);
  EXPECT_THROW(ploss::low_variance_resample(std::vector<double>{}, 3, s), ploss::Error);
  EXPECT_THROW(ploss::low_variance_resample(w, 0, s), ploss::Error);
}

// The branch-free walk gives the textbook walk's indices (Thrun et al., table 4.4, written out
// here as the reference) exactly, for uniform, peaked and sparse weights (runs of zeros longer
// than the counting window), M below, equal to and above N, and N = 1.
TEST(LowVarianceResample, SameIndicesAsTheTextbookWalk) {
  auto walk = [](const std::vector<double>& w, int m, double r) {
    std::vector<int> out(static_cast<std::size_t>(m));
    const int n = static_cast<int>(w.size());
    const double step = 1.0 / m;
    int i = 0;
    double c = w[0];
    for (int k = 0; k < m; ++k) {
      const double u = r + k * step;
      while (u > c && i < n - 1) c += w[static_cast<std::size_t>(++i)];
      out[static_cast<std::size_t>(k)] = i;
    }
    return out;
  };
  ploss::rng::Stream g(41, ploss::rng::Purpose::kTest);
  int ties = 0;  // offsets that do put a point on a running sum
  for (int n : {1, 2, 7, 8, 9, 25, 64, 175}) {
    for (int kind = 0; kind < 4; ++kind) {
      std::vector<double> w(static_cast<std::size_t>(n));
      double sum = 0;
      for (int i = 0; i < n; ++i) {
        double v = g.uniform();
        if (kind == 1) v = std::exp(-40.0 * v);                    // peaked
        if (kind == 2) v = (i % 13 == 5 || i == n - 1) ? v : 0.0;  // runs of 12 zeros
        if (kind == 3) v = 1.0;                                    // uniform
        w[static_cast<std::size_t>(i)] = v;
        sum += v;
      }
      for (double& v : w) v /= sum;
      for (int m : {1, 2, n, n + 1, 2 * n + 3, 3 * n}) {
        ploss::rng::Stream s(static_cast<std::uint64_t>(n * 10 + kind), ploss::rng::Purpose::kTest), t = s;
        const auto got = ploss::low_variance_resample(w, m, s);
        const double r = t.uniform() * (1.0 / m);
        EXPECT_EQ(got, walk(w, m, r)) << "n " << n << " kind " << kind << " m " << m;
        // Ties: offsets that put a point r + k / M exactly on a running sum c_i (the walk stops
        // there: c_i >= u), and offsets one ulp either side of it.
        double c = 0;
        for (int i = 0; i < n; ++i) {
          c = i == 0 ? w[0] : c + w[static_cast<std::size_t>(i)];
          const double step = 1.0 / m;
          const int k = static_cast<int>(c * m);
          double r0 = c - k * step;
          ties += r0 > 0.0 && r0 < step && r0 + k * step == c;
          for (double rt : {r0, std::nextafter(r0, 0.0), std::nextafter(r0, 1.0)}) {
            if (!(rt > 0.0 && rt < step)) continue;
            std::vector<int> out(static_cast<std::size_t>(m));
            ploss::detail::low_variance_indices(w, rt, out);
            ASSERT_EQ(out, walk(w, m, rt)) << "n " << n << " kind " << kind << " m " << m << " i " << i;
          }
        }
      }
    }
  }
  EXPECT_GT(ties, 1000);
}
