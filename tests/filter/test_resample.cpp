// The low-variance resampler: copy counts are floor or ceil of M w_i, and their expectation is
// exactly M w_i.
#include <gtest/gtest.h>
#include <algorithm>

#include <cmath>
#include <vector>

#include <hwy/targets.h>
#include "ploss/core/error.hpp"
#include "filter/resample_simd.hpp"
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
            ploss::detail::low_variance_indices_histogram(w, rt, out);
            ASSERT_EQ(out, walk(w, m, rt)) << "histogram: n " << n << " kind " << kind << " m " << m << " i " << i;
          }
        }
      }
    }
  }
  EXPECT_GT(ties, 1000);
}

// Outside the contract (a negative or a NaN weight) the running sums may decrease. The running
// maximum of the stores last[cnt_i] = i + 1 then gives other indices than the histogram of the
// counts, which needs no order; low_variance_indices must detect it and give the histogram's.
TEST(LowVarianceResample, DecreasingRunningSumsTakeTheHistogram) {
  const std::vector<std::vector<double>> cases{
      {0.5, -0.3, 0.4, 0.4},                            // a negative weight: c drops below points
      {0.2, 0.2, std::nan(""), 0.3, 0.3},               // NaN: its count is 0, after counts > 0
      {0.9, -0.8, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.3}};  // a drop across several points
  // The running-maximum form without the check, from brute-force counts.
  auto running_max = [](const std::vector<double>& w, double r, int m) {
    const int n = static_cast<int>(w.size());
    std::vector<int> last(static_cast<std::size_t>(m) + 1, 0), out(static_cast<std::size_t>(m));
    double c = 0;
    for (int i = 0; i < n; ++i) {
      c = i == 0 ? w[0] : c + w[static_cast<std::size_t>(i)];
      int cnt = 0;
      for (int k = 0; k < m; ++k) cnt += r + k * (1.0 / m) <= c;
      last[static_cast<std::size_t>(cnt)] = i + 1;
    }
    int below = 0;
    for (int k = 0; k < m; ++k) {
      below = std::max(below, last[static_cast<std::size_t>(k)]);
      out[static_cast<std::size_t>(k)] = std::min(below, n - 1);
    }
    return out;
  };
  int differ = 0;  // cases where the check matters
  for (const auto& w : cases)
    for (int m : {1, 3, 4, 9, 20})
      for (double r01 : {0.05, 0.5, 0.95}) {
        const double r = r01 / m;
        std::vector<int> got(static_cast<std::size_t>(m)), hist(static_cast<std::size_t>(m));
        ploss::detail::low_variance_indices(w, r, got);
        ploss::detail::low_variance_indices_histogram(w, r, hist);
        EXPECT_EQ(got, hist) << "m " << m << " r " << r;
        differ += running_max(w, r, m) != hist;
      }
  EXPECT_GT(differ, 0);
}

// The resampler's running sums and counts in SIMD lanes (resample_simd.cpp) equal the scalar
// points_at_or_below of the running sums in the walk's order, on every SIMD target this build
// has: random, peaked and zero weights, a negative and a NaN weight, and offsets r that put a
// point exactly on a running sum or one ulp either side of it.
TEST(LowVarianceResample, CountsAreTheScalarCountsOnEveryTarget) {
  const std::vector<std::int64_t> targets = hwy::SupportedAndGeneratedTargets();
  ASSERT_FALSE(targets.empty());
  for (const std::int64_t target : targets) {
    hwy::SetSupportedTargetsForTest(target);
    ploss::rng::Stream g(43, ploss::rng::Purpose::kTest);
    int ties = 0;
    for (int n : {1, 3, 8, 9, 25, 64, 175}) {
      for (int kind = 0; kind < 4; ++kind) {
        std::vector<double> w(static_cast<std::size_t>(n));
        for (int i = 0; i < n; ++i) {
          const double u = g.uniform();
          w[static_cast<std::size_t>(i)] = kind == 1 ? std::exp(-40.0 * u) : kind == 2 && i % 5 != 0 ? 0.0 : u;
        }
        if (kind == 3 && n > 2) {
          w[1] = -0.5;  // outside the contract: the running sums decrease
          w[static_cast<std::size_t>(n - 1)] = std::nan("");
        }
        double total = 0;
        for (double v : w) total += std::isfinite(v) ? v : 0.0;
        std::vector<double> c(w.size());
        for (int i = 0; i < n; ++i) c[static_cast<std::size_t>(i)] = i == 0 ? w[0] : c[static_cast<std::size_t>(i - 1)] + w[static_cast<std::size_t>(i)];
        for (int m : {1, 2, n, 2 * n + 3}) {
          const double step = 1.0 / m;
          std::vector<double> offsets{g.uniform() * step, g.uniform() * step};
          for (int i = 0; i < n; i += 3) {  // a point on c_i, and one ulp either side
            const double ci = c[static_cast<std::size_t>(i)] / total * 0.999;
            if (!(ci > 0)) continue;
            const int k = static_cast<int>(ci * m);
            const double r0 = ci - k * step;
            if (!(r0 > 0.0 && r0 < step)) continue;
            offsets.insert(offsets.end(), {r0, std::nextafter(r0, 0.0), std::nextafter(r0, 1.0)});
          }
          for (double r : offsets) {
            // the same weights, scaled so that their sums meet the points (c_i / total scaled)
            std::vector<double> ws(w.size()), cs(w.size());
            for (int i = 0; i < n; ++i) ws[static_cast<std::size_t>(i)] = w[static_cast<std::size_t>(i)] / total * 0.999;
            for (int i = 0; i < n; ++i) cs[static_cast<std::size_t>(i)] = i == 0 ? ws[0] : cs[static_cast<std::size_t>(i - 1)] + ws[static_cast<std::size_t>(i)];
            std::vector<int> got(w.size());
            ploss::detail::running_sum_counts(ws.data(), n, r, step, m, got.data());
            for (int i = 0; i < n; ++i) {
              const double ci = cs[static_cast<std::size_t>(i)];
              int brute = 0;  // the definition
              for (int k = 0; k < m; ++k) brute += r + k * step <= ci;
              ties += r + (brute - 1) * step == ci;
              ASSERT_EQ(got[static_cast<std::size_t>(i)], ploss::detail::points_at_or_below(ci, r, step, m))
                  << hwy::TargetName(target) << " n " << n << " kind " << kind << " m " << m << " i " << i;
              ASSERT_EQ(got[static_cast<std::size_t>(i)], brute) << hwy::TargetName(target) << " n " << n << " m " << m;
            }
          }
        }
      }
    }
    EXPECT_GT(ties, 50) << hwy::TargetName(target);  // points exactly on running sums were tried
  }
  hwy::SetSupportedTargetsForTest(0);  // back to what the CPU supports
}
