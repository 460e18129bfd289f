// Compiled with -ffp-contract=off (see CMakeLists.txt): the bits must not depend on FMA.
#include "ploss/rng/stream.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "ploss/core/error.hpp"
#include "ploss/rng/portable_math.hpp"
#include "normal_simd.hpp"

namespace ploss::rng {

namespace {
StreamKey make_key(std::uint64_t seed, Purpose purpose, std::initializer_list<std::uint64_t> ids) {
  detail::require(ids.size() <= 4, "rng::Stream", "at most 4 ids, got " + std::to_string(ids.size()));
  StreamKey k;
  k.seed = seed;
  k.purpose = purpose;
  std::size_t i = 0;
  for (auto id : ids) k.ids[i++] = id;
  return k;
}
}  // namespace

Stream::Stream(std::uint64_t seed, Purpose purpose, std::initializer_list<std::uint64_t> ids)
    : Stream(make_key(seed, purpose, ids)) {}

Stream::Stream(const StreamKey& key) : key_(key) {
  detail::require(key.ids[0] < (std::uint64_t{1} << 32), "rng::Stream",
                  "ids[0] must be < 2^32, got " + std::to_string(key.ids[0]));
  pkey_ = {{key.seed, (static_cast<std::uint64_t>(key.purpose) << 32) | key.ids[0]}};
  ctr_ = {{key.ids[1], key.ids[2], key.ids[3], 0}};
}

void Stream::refill() {
  const Philox::ctr_type out = philox_(ctr_, pkey_);
  for (int i = 0; i < 4; ++i) block_[i] = out.v[i];
  ctr_.v[3] += 1;
  pos_ = 0;
}

namespace {
// Philox4x64-10 of the blocks with counters {c0, c1, c2, c3 + b}, b = 0 .. count - 1, into out
// (4 words a block): Random123's rounds written out (philox.h: two 64 x 64 -> 128 products per
// round, then the key bump by the Weyl constants), three blocks at a time so that their independent
// chains of multiplications overlap (one block's ten rounds are a serial chain of about 5 cycles
// each). The same words as philox_(ctr, key), block by block (test: Stream.NextU64sIsRepeatedNextU64).
void philox_blocks(const Stream::Philox::key_type& key, const Stream::Philox::ctr_type& ctr, std::size_t count,
                   std::uint64_t* out) {
  __extension__ typedef unsigned __int128 u128;  // GCC and Clang; what r123 mulhilo64 uses
  constexpr std::size_t G = 3;
  std::size_t b = 0;
  for (; b + G <= count; b += G) {
    std::uint64_t x0[G], x1[G], x2[G], x3[G];
    for (std::size_t g = 0; g < G; ++g) {
      x0[g] = ctr.v[0];
      x1[g] = ctr.v[1];
      x2[g] = ctr.v[2];
      x3[g] = ctr.v[3] + b + g;
    }
    std::uint64_t k0 = key.v[0], k1 = key.v[1];
    for (int r = 0; r < 10; ++r) {
      if (r > 0) {
        k0 += PHILOX_W64_0;
        k1 += PHILOX_W64_1;
      }
      for (std::size_t g = 0; g < G; ++g) {
        const u128 p0 = static_cast<u128>(PHILOX_M4x64_0) * x0[g];
        const u128 p1 = static_cast<u128>(PHILOX_M4x64_1) * x2[g];
        x0[g] = static_cast<std::uint64_t>(p1 >> 64) ^ x1[g] ^ k0;
        x1[g] = static_cast<std::uint64_t>(p1);
        x2[g] = static_cast<std::uint64_t>(p0 >> 64) ^ x3[g] ^ k1;
        x3[g] = static_cast<std::uint64_t>(p0);
      }
    }
    for (std::size_t g = 0; g < G; ++g) {
      std::uint64_t* o = out + 4 * (b + g);
      o[0] = x0[g];
      o[1] = x1[g];
      o[2] = x2[g];
      o[3] = x3[g];
    }
  }
  const Stream::Philox philox;
  for (; b < count; ++b) {
    Stream::Philox::ctr_type c = ctr;
    c.v[3] += b;
    const auto r = philox(c, key);
    for (int i = 0; i < 4; ++i) out[4 * b + static_cast<std::size_t>(i)] = r.v[i];
  }
}
}  // namespace

void Stream::next_u64s(std::uint64_t* out, std::size_t count) {
  std::size_t i = 0;
  while (i < count && pos_ < 4) out[i++] = block_[static_cast<std::size_t>(pos_++)];
  const std::size_t full = (count - i) / 4;
  if (full > 0) {
    philox_blocks(pkey_, ctr_, full, out + i);
    ctr_.v[3] += full;  // pos_ is 4: the next word is the next block's first
    i += 4 * full;
  }
  if (i < count) {
    refill();
    while (i < count) out[i++] = block_[static_cast<std::size_t>(pos_++)];
  }
}

void Stream::seek_word(std::uint64_t w) {
  ctr_.v[3] = w / 4;
  pos_ = 4;
  if (w % 4 != 0) {
    refill();  // block w / 4
    pos_ = static_cast<int>(w % 4);
  }
}

std::uint64_t Stream::below(std::uint64_t n) {
  detail::require(n > 0, "rng::Stream::below", "n must be > 0");
  // Reject the lowest (2^64 mod n) values so that every residue is equally likely.
  const std::uint64_t threshold = (0 - n) % n;
  for (;;) {
    const std::uint64_t r = next_u64();
    if (r >= threshold) return r % n;
  }
}

double Stream::normal() {
  if (has_cached_normal_) {
    has_cached_normal_ = false;
    return cached_normal_;
  }
  // Marsaglia polar: (u, v) uniform in the unit disc, s = u^2 + v^2;
  // u sqrt(-2 ln s / s) and v sqrt(-2 ln s / s) are independent N(0, 1).
  for (;;) {
    const double u = 2.0 * uniform() - 1.0;
    const double v = 2.0 * uniform() - 1.0;
    const double s = u * u + v * v;
    if (s >= 1.0 || s == 0.0) continue;
    const double f = std::sqrt(-2.0 * portable_log(s) / s);
    cached_normal_ = v * f;
    has_cached_normal_ = true;
    return u * f;
  }
}

void Stream::normals(double* out, std::size_t count) {
  std::size_t i = 0;
  if (count > 0 && has_cached_normal_) {
    has_cached_normal_ = false;
    out[i++] = cached_normal_;
  }
  const std::size_t pairs = (count - i + 1) / 2;
  if (pairs == 0) return;
  // normal()'s draws in normal()'s order, in bulk: candidate pair j of a batch is words 2j, 2j+1
  // of the stream from the batch's start; the accepted candidates' (u, v, s) and indices are
  // packed in SIMD lanes (rng/normal_simd.cpp, the same bits as normal()'s expressions); a batch
  // draws a few more candidates than it needs (each is accepted with probability pi/4), and the
  // stream is then moved back to just after the last candidate used, where normal() would have
  // left it. Then every pair's factor sqrt(-2 ln s / s) in SIMD lanes.
  thread_local std::vector<double> buf;          // grow-only: u, v, s (then f), j
  thread_local std::vector<std::uint64_t> words;  // grow-only: a batch's candidates
  const std::size_t cap = 3 * pairs + 64;        // >= acc + (a batch's candidates) + a vector
  if (buf.size() < 4 * cap) buf.resize(4 * cap);
  double* bu = buf.data();
  double* bv = bu + cap;
  double* bs = bv + cap;
  double* bj = bs + cap;
  std::size_t acc = 0;
  while (acc < pairs) {
    const std::size_t want = pairs - acc;
    // Each candidate is accepted with probability pi / 4 = 0.785, so 1.3 want + 6 candidates give
    // want with probability about 0.98 (for want = 25 and for want = 1500; mean 1.02 want + 4.7, sd
    // 0.48 sqrt(1.3 want)), drawing 0.03 want + 6 more than needed; the rest takes another batch.
    // Rounded up to whole vectors of up to 8 lanes: no candidate takes polar_accept's scalar tail.
    const std::size_t cand = (want + (want * 3) / 10 + 6 + 7) / 8 * 8;
    if (words.size() < 2 * cand) words.resize(2 * cand);
    const std::uint64_t start = word_position();
    next_u64s(words.data(), 2 * cand);
    const std::size_t k = static_cast<std::size_t>(
        detail::polar_accept(words.data(), static_cast<int>(cand), bu + acc, bv + acc, bs + acc, bj + acc));
    if (acc + k >= pairs) {
      const auto last = static_cast<std::uint64_t>(bj[pairs - 1]);  // its candidate index in the batch
      const std::uint64_t w = start + 2 * (last + 1), first = w / 4 * 4;
      if (w % 4 != 0 && first >= start && first + 4 <= start + 2 * cand) {  // its block is in the batch
        for (int q = 0; q < 4; ++q) block_[static_cast<std::size_t>(q)] = words[first - start + static_cast<std::uint64_t>(q)];
        ctr_.v[3] = w / 4 + 1;
        pos_ = static_cast<int>(w % 4);
      } else {
        seek_word(w);
      }
      acc = pairs;
    } else {
      acc += k;
    }
  }
  // Padded to whole vectors of up to 8 lanes with a harmless s (the lanes are independent), so
  // that no pair takes the scalar tail.
  const std::size_t padded = (pairs + 7) / 8 * 8;
  for (std::size_t p = pairs; p < padded; ++p) bs[p] = 0.5;
  detail::polar_factors(bs, bs, static_cast<int>(padded));
  for (std::size_t p = 0; p < pairs; ++p) {
    out[i++] = bu[p] * bs[p];
    if (i < count) {
      out[i++] = bv[p] * bs[p];
    } else {
      cached_normal_ = bv[p] * bs[p];
      has_cached_normal_ = true;
    }
  }
}

double Stream::laplace(double b) {
  // Inverse CDF: u uniform in (-1/2, 1/2), x = -b sgn(u) ln(1 - 2|u|).
  const double u = uniform() - 0.5;
  const double mag = -b * portable_log(1.0 - 2.0 * std::fabs(u));
  return u < 0 ? -mag : mag;
}

}  // namespace ploss::rng
