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
  // normal()'s draws in normal()'s order: the accepted (u, v, s) of each pair first (the
  // rejection loop consumes the same uniforms), then every pair's factor sqrt(-2 ln s / s) in SIMD
  // lanes with the same bits as the scalar expression (rng/normal_simd.cpp).
  thread_local std::vector<double> buf;  // grow-only: u, v, s (then f)
  if (buf.size() < 3 * pairs) buf.resize(3 * pairs);
  double* bu = buf.data();
  double* bv = bu + pairs;
  double* bs = bv + pairs;
  for (std::size_t p = 0; p < pairs;) {
    const double u = 2.0 * uniform() - 1.0;
    const double v = 2.0 * uniform() - 1.0;
    const double s = u * u + v * v;
    if (s >= 1.0 || s == 0.0) continue;
    bu[p] = u;
    bv[p] = v;
    bs[p] = s;
    ++p;
  }
  detail::polar_factors(bs, bs, static_cast<int>(pairs));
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
