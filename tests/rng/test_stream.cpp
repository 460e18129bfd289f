// Counter-based streams: known answers, golden values, independence from threads, and moments.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "ploss/core/error.hpp"
#include "ploss/rng/stream.hpp"

using ploss::rng::Purpose;
using ploss::rng::Stream;

// Random123's own known-answer vectors for Philox4x64-10 (its kat_vectors file): the engine
// under our streams is the published one.
TEST(Philox, KnownAnswerVectors) {
  r123::Philox4x64 philox;
  {
    const r123::Philox4x64::ctr_type c = {{0, 0, 0, 0}};
    const r123::Philox4x64::key_type k = {{0, 0}};
    const auto r = philox(c, k);
    EXPECT_EQ(r.v[0], 0x16554d9eca36314cULL);
    EXPECT_EQ(r.v[1], 0xdb20fe9d672d0fdcULL);
    EXPECT_EQ(r.v[2], 0xd7e772cee186176bULL);
    EXPECT_EQ(r.v[3], 0x7e68b68aec7ba23bULL);
  }
  {
    const r123::Philox4x64::ctr_type c = {{0x243f6a8885a308d3ULL, 0x13198a2e03707344ULL, 0xa4093822299f31d0ULL,
                                           0x082efa98ec4e6c89ULL}};
    const r123::Philox4x64::key_type k = {{0x452821e638d01377ULL, 0xbe5466cf34e90c6cULL}};
    const auto r = philox(c, k);
    EXPECT_EQ(r.v[0], 0xa528f45403e61d95ULL);
    EXPECT_EQ(r.v[1], 0x38c72dbd566e9788ULL);
    EXPECT_EQ(r.v[2], 0xa5a1610e72fd18b5ULL);
    EXPECT_EQ(r.v[3], 0x57bd43b5e52b7fe6ULL);
  }
}

// Golden numbers: the documented first draws of Stream(2024, Purpose::kTest, {1, 2, 3}). Any
// change to the key layout, the uniform conversion or the normal method changes them, and with
// them every result ploss has ever published for a seed. Exact comparison: the draws are
// specified to the bit.
TEST(Stream, GoldenValues) {
  Stream s(2024, Purpose::kTest, {1, 2, 3});
  EXPECT_EQ(s.next_u64(), 0x9a37e026600c0919ULL);
  EXPECT_EQ(s.next_u64(), 0x250c3d90337998f7ULL);
  EXPECT_EQ(s.uniform(), 0.59092747649061683);
  EXPECT_EQ(s.uniform(), 0.99703287191723289);
  Stream g(2024, Purpose::kTest, {1, 2, 3});
  EXPECT_EQ(g.normal(), 0.30432360906579209);
  EXPECT_EQ(g.normal(), -1.0557105296334917);
  EXPECT_EQ(g.normal(), 0.93856991896063569);
}

TEST(Stream, SameKeySameNumbersDifferentKeyDifferentNumbers) {
  Stream a(7, Purpose::kTransition, {0, 5, 2});
  Stream b(7, Purpose::kTransition, {0, 5, 2});
  Stream other_seed(8, Purpose::kTransition, {0, 5, 2});
  Stream other_purpose(7, Purpose::kObservation, {0, 5, 2});
  Stream other_id(7, Purpose::kTransition, {0, 5, 3});
  int equal_other = 0;
  for (int i = 0; i < 1000; ++i) {
    const auto va = a.next_u64();
    EXPECT_EQ(va, b.next_u64());
    const auto vs = other_seed.next_u64(), vp = other_purpose.next_u64(), vi = other_id.next_u64();
    equal_other += (va == vs) + (va == vp) + (va == vi);
  }
  EXPECT_EQ(equal_other, 0);  // a 64-bit collision has probability ~1e-16 here
}

TEST(Stream, RejectsBadKeys) {
  EXPECT_THROW(Stream(1, Purpose::kTest, {std::uint64_t{1} << 32}), ploss::Error);
  EXPECT_THROW(Stream(1, Purpose::kTest, {1, 2, 3, 4, 5}), ploss::Error);
  Stream s(1, Purpose::kTest);
  EXPECT_THROW(s.below(0), ploss::Error);
}

// The same key gives the same numbers whichever thread asks and in whatever order: 64 streams
// drawn serially, then by 2 OpenMP threads in reverse order, agree bit for bit.
TEST(Stream, IdenticalFromOneAndTwoThreads) {
  constexpr int kStreams = 64, kDraws = 200;
  auto draw = [](int id) {
    Stream s(99, Purpose::kReplicate, {0, static_cast<std::uint64_t>(id)});
    std::vector<double> v(kDraws);
    for (auto& x : v) x = s.normal() + s.uniform();
    return v;
  };
  std::vector<std::vector<double>> serial(kStreams), threaded(kStreams);
  for (int id = 0; id < kStreams; ++id) serial[id] = draw(id);
#pragma omp parallel for num_threads(2) schedule(dynamic, 1)
  for (int k = 0; k < kStreams; ++k) threaded[kStreams - 1 - k] = draw(kStreams - 1 - k);
  for (int id = 0; id < kStreams; ++id) EXPECT_EQ(serial[id], threaded[id]) << "stream " << id;
}

// Moments with tolerances of 5 standard errors of the estimate (fixed seed).
TEST(Stream, UniformMoments) {
  constexpr int n = 400000;
  Stream s(3, Purpose::kTest);
  double sum = 0, sum2 = 0, lo = 1, hi = 0;
  for (int i = 0; i < n; ++i) {
    const double u = s.uniform();
    sum += u;
    sum2 += u * u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.5, 5 * std::sqrt(1.0 / 12 / n));
  EXPECT_NEAR(var, 1.0 / 12, 5 * std::sqrt(1.0 / 180 / n));  // Var(U^2 - ...) ~ 1/180 for U(0,1)
  EXPECT_GT(lo, 0.0);  // open interval
  EXPECT_LT(hi, 1.0);
}

TEST(Stream, NormalMoments) {
  constexpr int n = 400000;
  Stream s(4, Purpose::kTest);
  double sum = 0, sum2 = 0, sum4 = 0;
  int inside = 0;
  for (int i = 0; i < n; ++i) {
    const double x = s.normal();
    sum += x;
    sum2 += x * x;
    sum4 += x * x * x * x;
    inside += std::fabs(x) < 1.0;
  }
  EXPECT_NEAR(sum / n, 0.0, 5 / std::sqrt(n));
  EXPECT_NEAR(sum2 / n, 1.0, 5 * std::sqrt(2.0 / n));    // Var(X^2) = 2
  EXPECT_NEAR(sum4 / n, 3.0, 5 * std::sqrt(96.0 / n));   // Var(X^4) = 105 - 9 = 96
  const double p = 0.682689492137;                        // P(|X| < 1)
  EXPECT_NEAR(static_cast<double>(inside) / n, p, 5 * std::sqrt(p * (1 - p) / n));
}

TEST(Stream, LaplaceMoments) {
  constexpr int n = 200000;
  constexpr double b = 0.7;
  Stream s(5, Purpose::kTest);
  double sum = 0, sum2 = 0, abs_sum = 0;
  for (int i = 0; i < n; ++i) {
    const double x = s.laplace(b);
    sum += x;
    sum2 += x * x;
    abs_sum += std::fabs(x);
  }
  // Var X = 2 b^2, E|X| = b, Var |X| = b^2, Var X^2 = E X^4 - (2b^2)^2 = 24 b^4 - 4 b^4 = 20 b^4.
  EXPECT_NEAR(sum / n, 0.0, 5 * std::sqrt(2 * b * b / n));
  EXPECT_NEAR(sum2 / n, 2 * b * b, 5 * std::sqrt(20 * b * b * b * b / n));
  EXPECT_NEAR(abs_sum / n, b, 5 * std::sqrt(b * b / n));
}

// below(k) is uniform on {0..k-1}: every count within 5 binomial standard deviations.
TEST(Stream, BelowIsUniform) {
  constexpr int n = 120000, k = 6;
  Stream s(6, Purpose::kTest);
  std::vector<int> count(k, 0);
  for (int i = 0; i < n; ++i) {
    const auto v = s.below(k);
    ASSERT_LT(v, static_cast<std::uint64_t>(k));
    ++count[v];
  }
  const double p = 1.0 / k, sd = std::sqrt(n * p * (1 - p));
  for (int c : count) EXPECT_NEAR(c, n * p, 5 * sd);
}
