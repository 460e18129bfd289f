// Counter-based streams: known answers, golden values, independence from threads, and moments.
#include <gtest/gtest.h>
#include <omp.h>

#include <hwy/targets.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "ploss/core/error.hpp"
#include "ploss/rng/portable_math.hpp"
#include "ploss/rng/stream.hpp"
#include "rng/normal_simd.hpp"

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

// The same for Philox4x32-10, the engine under the normals (stream contract 2).
TEST(Philox, KnownAnswerVectors4x32) {
  const r123::Philox4x32 philox;
  struct Kat {
    r123::Philox4x32::ctr_type c;
    r123::Philox4x32::key_type k;
    std::array<std::uint32_t, 4> out;
  };
  const Kat kats[] = {
      {{{0, 0, 0, 0}}, {{0, 0}}, {0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8}},
      {{{0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff}}, {{0xffffffff, 0xffffffff}},
       {0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd}},
      {{{0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344}}, {{0xa4093822, 0x299f31d0}},
       {0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1}},
  };
  for (const auto& t : kats) {
    const auto r = philox(t.c, t.k);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(r.v[i], t.out[static_cast<std::size_t>(i)]) << i;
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
  // Stream contract 2 (Box-Muller over Philox4x32); version 1's polar method gave 0.30432360906579209,
  // -1.0557105296334917, 0.93856991896063569.
  EXPECT_EQ(g.normal(), -0.39373697245126649);
  EXPECT_EQ(g.normal(), 0.31697477760217602);
  EXPECT_EQ(g.normal(), 0.70067801147517439);
  EXPECT_EQ(g.normal(), 0.97095816667496615);
  EXPECT_EQ(g.normal(), -0.4148779414334694);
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

namespace {
std::uint64_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }
}  // namespace

// The normals are what include/ploss/rng/stream.hpp says, computed here independently: the key
// and counter half from the stream's last word block, Random123's Philox4x32-10 blocks, and
// Box-Muller in long double with libm. The portable functions differ from libm's by an ulp or
// two (R is at most 6.8), hence the tolerance of 1e-14 absolute.
TEST(Stream, NormalsAreTheDocumentedBoxMuller) {
  for (std::uint64_t id : {0ull, 1ull, 77ull}) {
    Stream s(2024, Purpose::kTransition, {3, id, 5, ~0ull});
    const r123::Philox4x64::ctr_type hc = {{id, 5, ~0ull, ~0ull}};
    const r123::Philox4x64::key_type hk = {{2024, (std::uint64_t{3} << 32) | 3}};
    const auto h = r123::Philox4x64()(hc, hk);
    const r123::Philox4x32::key_type k = {{static_cast<std::uint32_t>(h.v[0]), static_cast<std::uint32_t>(h.v[0] >> 32)}};
    for (std::uint64_t b = 0; b < 300; ++b) {
      const r123::Philox4x32::ctr_type c = {
          {static_cast<std::uint32_t>(b), 0, static_cast<std::uint32_t>(h.v[1]), static_cast<std::uint32_t>(h.v[1] >> 32)}};
      const auto x = r123::Philox4x32()(c, k);
      for (int p = 0; p < 2; ++p) {
        const long double u = (static_cast<long double>(x.v[2 * p]) + 0.5L) / 4294967296.0L;
        const long double t = 2.0L * 3.14159265358979323846264338327950288L *
                              ((static_cast<long double>(x.v[2 * p + 1]) + 0.5L) / 4294967296.0L);
        const long double r = std::sqrt(-2.0L * std::log(u));
        EXPECT_NEAR(s.normal(), static_cast<double>(r * std::cos(t)), 1e-14) << b << " " << p;
        EXPECT_NEAR(s.normal(), static_cast<double>(r * std::sin(t)), 1e-14) << b << " " << p;
      }
    }
    EXPECT_EQ(s.normals_used(), 1200u);
  }
}

// Words and normals are two sequences of one stream: drawing one does not move the other.
TEST(Stream, WordsAndNormalsAreApart) {
  Stream mixed(5, Purpose::kTest, {1}), words = mixed, normals = mixed;
  for (int i = 0; i < 500; ++i) {
    EXPECT_EQ(mixed.next_u64(), words.next_u64());
    for (int k = 0; k < i % 5; ++k) EXPECT_EQ(bits(mixed.normal()), bits(normals.normal()));
  }
  EXPECT_EQ(mixed.blocks_used(), words.blocks_used());
  EXPECT_EQ(mixed.normals_used(), normals.normals_used());
}

// Stream::normals computes whole blocks in SIMD lanes (rng/normal_simd.cpp): on every target this
// machine runs (Highway's run-time dispatch, restricted to one target at a time), the bits of
// count calls of normal(), from every entry position in a block, and the same position after.
TEST(Stream, NormalsIsRepeatedNormalOnEveryTarget) {
  const std::vector<std::int64_t> targets = hwy::SupportedAndGeneratedTargets();
  ASSERT_FALSE(targets.empty());
  for (const std::int64_t target : targets) {
    hwy::SetSupportedTargetsForTest(target);
    for (std::size_t count : {0u, 1u, 2u, 3u, 4u, 5u, 7u, 8u, 9u, 31u, 32u, 33u, 50u, 350u, 1001u, 3000u}) {
      for (int pre = 0; pre < 6; ++pre) {  // entry normals 0..3 of a block, and a next block
        Stream s1(9, Purpose::kTest, {count, static_cast<std::uint64_t>(pre), 1}), s2 = s1;
        for (int k = 0; k < pre; ++k) EXPECT_EQ(bits(s1.normal()), bits(s2.normal()));
        std::vector<double> out(count);
        s1.normals(out.data(), count);
        for (std::size_t k = 0; k < count; ++k)
          ASSERT_EQ(bits(out[k]), bits(s2.normal())) << hwy::TargetName(target) << " " << count << " " << pre << " " << k;
        EXPECT_EQ(s1.normals_used(), s2.normals_used());
        for (int k = 0; k < 6; ++k) EXPECT_EQ(bits(s1.normal()), bits(s2.normal()));
        EXPECT_EQ(s1.next_u64(), s2.next_u64());
      }
    }
    // The lanes against the scalar block, with counters that cross 2^32 (the counter's second word),
    // for every count up to 80 and the last block's copy.
    const std::uint32_t key[2] = {7, 8}, hi[2] = {9, 10};
    const std::uint64_t first = (std::uint64_t{1} << 32) - 9;
    for (std::size_t count = 1; count <= 80; ++count) {
      std::vector<double> lanes(count);
      double last[4];
      ploss::detail::box_muller_normals(key, hi, first, count, lanes.data(), last);
      const std::uint64_t blocks = (count + 3) / 4;
      for (std::uint64_t b = 0; b < blocks; ++b) {
        double one[4];
        ploss::detail::box_muller_block(key, hi, first + b, one);
        for (std::uint64_t q = 0; q < 4; ++q) {
          if (4 * b + q < count) {
            ASSERT_EQ(bits(lanes[4 * b + q]), bits(one[q])) << count << " " << b;
          }
          if (b + 1 == blocks) {
            ASSERT_EQ(bits(last[q]), bits(one[q])) << count;
          }
        }
      }
    }
  }
  hwy::SetSupportedTargetsForTest(0);  // back to what the CPU supports
}

// Stream::normals_of_streams gives each stream the values of its own normals(count), leaving it
// where that would, on every SIMD target: streams in step (from every entry position of a block,
// a stream per lane, groups that fill and do not fill the lanes) and streams out of step (one
// after the other).
TEST(Stream, NormalsOfStreamsIsNormalsPerStream) {
  const std::vector<std::int64_t> targets = hwy::SupportedAndGeneratedTargets();
  for (const std::int64_t target : targets) {
    hwy::SetSupportedTargetsForTest(target);
    for (std::size_t ns : {1u, 2u, 7u, 8u, 9u, 16u, 17u}) {
      for (std::size_t count : {1u, 3u, 4u, 5u, 50u, 150u}) {
        for (int pre = 0; pre < 6; ++pre) {
          for (bool in_step : {true, false}) {
            std::vector<Stream> g;
            for (std::size_t r = 0; r < ns; ++r) g.emplace_back(10, Purpose::kTest, std::initializer_list<std::uint64_t>{ns, count, r});
            for (std::size_t r = 0; r < ns; ++r)  // entry positions: all alike, or the last one off
              for (int k = 0; k < pre + (!in_step && r + 1 == ns ? 1 : 0); ++k) (void)g[r].normal();
            std::vector<Stream> one = g;
            std::vector<double> out(ns * count);
            Stream::normals_of_streams(g, count, out.data());
            for (std::size_t r = 0; r < ns; ++r) {
              std::vector<double> want(count);
              one[r].normals(want.data(), count);
              for (std::size_t k = 0; k < count; ++k)
                ASSERT_EQ(bits(out[r * count + k]), bits(want[k]))
                    << hwy::TargetName(target) << " ns " << ns << " count " << count << " pre " << pre << " r " << r;
              EXPECT_EQ(g[r].normals_used(), one[r].normals_used());
              for (int k = 0; k < 6; ++k) EXPECT_EQ(bits(g[r].normal()), bits(one[r].normal()));
              EXPECT_EQ(g[r].next_u64(), one[r].next_u64());
            }
          }
        }
      }
    }
  }
  hwy::SetSupportedTargetsForTest(0);  // back to what the CPU supports
}

// Box-Muller with 32-bit uniforms: |x| <= sqrt(-2 ln 2^-33) = 6.77, and the tail probabilities of
// N(0, 1) within 5 binomial standard errors (fixed seed).
TEST(Stream, NormalTails) {
  constexpr int n = 1000000;
  Stream s(6, Purpose::kTest);
  std::vector<double> x(n);
  s.normals(x.data(), n);
  int beyond2 = 0, beyond3 = 0;
  double worst = 0;
  for (double v : x) {
    beyond2 += std::fabs(v) > 2.0;
    beyond3 += std::fabs(v) > 3.0;
    worst = std::max(worst, std::fabs(v));
  }
  EXPECT_LE(worst, std::sqrt(-2.0 * std::log(std::ldexp(1.0, -33))));
  for (auto [count, p] : {std::pair{beyond2, 0.0455002638963584}, std::pair{beyond3, 0.0026997960632602}})
    EXPECT_NEAR(static_cast<double>(count) / n, p, 5 * std::sqrt(p * (1 - p) / n));
}
