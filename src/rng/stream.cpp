// Compiled with -ffp-contract=off (see CMakeLists.txt): the bits must not depend on FMA.
#include "ploss/rng/stream.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "ploss/core/error.hpp"
#include "ploss/rng/portable_math.hpp"
#include "box_muller.hpp"
#include "normal_simd.hpp"

namespace ploss::rng {

namespace {
StreamKey make_key(std::uint64_t seed, Purpose purpose, std::initializer_list<std::uint64_t> ids) {
  // The messages are built only on failure: a stream is made per filter step.
  if (ids.size() > 4) detail::require(false, "rng::Stream", "at most 4 ids, got " + std::to_string(ids.size()));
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
  if (key.ids[0] >= (std::uint64_t{1} << 32))
    detail::require(false, "rng::Stream", "ids[0] must be < 2^32, got " + std::to_string(key.ids[0]));
  pkey_ = {{key.seed, (static_cast<std::uint64_t>(key.purpose) << 32) | key.ids[0]}};
  ctr_ = {{key.ids[1], key.ids[2], key.ids[3], 0}};
}

void Stream::refill() {
  const Philox::ctr_type out = philox_(ctr_, pkey_);
  for (int i = 0; i < 4; ++i) block_[i] = out.v[i];
  ctr_.v[3] += 1;
  pos_ = 0;
}

}  // namespace ploss::rng

namespace ploss::detail {
// Stream contract 2's normals of one block (include/ploss/rng/stream.hpp); normal_simd.cpp
// does the same steps in lanes.
void box_muller_block(const std::uint32_t key[2], const std::uint32_t ctr_hi[2], std::uint64_t b, double out[4]) {
  const r123::Philox4x32 philox;
  const r123::Philox4x32::ctr_type c = {{static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(b >> 32), ctr_hi[0], ctr_hi[1]}};
  const r123::Philox4x32::key_type k = {{key[0], key[1]}};
  const auto x = philox(c, k);
  for (int p = 0; p < 2; ++p) {
    // R = sqrt(-2 ln U), U = (x + 1/2) 2^-32 in (0, 1) exactly; the angle 2 pi (x' + 1/2) 2^-32.
    const double u = (static_cast<double>(x.v[2 * p]) + 0.5) * box_muller::kWordScale;
    const double r = std::sqrt(-2.0 * rng::portable_log(u));
    double sn = 0.0, cs = 0.0;
    rng::portable_sincos_turn(x.v[2 * p + 1], &sn, &cs);
    out[2 * p] = r * cs;
    out[2 * p + 1] = r * sn;
  }
}
}  // namespace ploss::detail

namespace ploss::rng {

std::uint64_t Stream::below(std::uint64_t n) {
  detail::require(n > 0, "rng::Stream::below", "n must be > 0");
  // Reject the lowest (2^64 mod n) values so that every residue is equally likely.
  const std::uint64_t threshold = (0 - n) % n;
  for (;;) {
    const std::uint64_t r = next_u64();
    if (r >= threshold) return r % n;
  }
}

void Stream::key_normals() {
  // h = the stream's last word block (the words never reach it: 2^64 - 1 blocks).
  Philox::ctr_type c = ctr_;
  c.v[3] = ~std::uint64_t{0};
  const Philox::ctr_type h = philox_(c, pkey_);
  normal_key_ = {static_cast<std::uint32_t>(h.v[0]), static_cast<std::uint32_t>(h.v[0] >> 32)};
  normal_ctr_ = {static_cast<std::uint32_t>(h.v[1]), static_cast<std::uint32_t>(h.v[1] >> 32)};
  normals_keyed_ = true;
}

double Stream::normal() {
  if (normal_pos_ == 4) {
    if (!normals_keyed_) key_normals();
    detail::box_muller_block(normal_key_.data(), normal_ctr_.data(), normal_block_++, normal_cache_.data());
    normal_pos_ = 0;
  }
  return normal_cache_[static_cast<std::size_t>(normal_pos_++)];
}

void Stream::normals(double* out, std::size_t count) {
  std::size_t i = 0;
  while (i < count && normal_pos_ < 4) out[i++] = normal_cache_[static_cast<std::size_t>(normal_pos_++)];
  if (i == count) return;
  if (!normals_keyed_) key_normals();
  // The rest from whole blocks in SIMD lanes; the last block's unused variates stay for the next
  // draws, as normal() would keep them.
  const std::size_t rest = count - i;
  detail::box_muller_normals(normal_key_.data(), normal_ctr_.data(), normal_block_, rest, out + i, normal_cache_.data());
  normal_block_ += (rest + 3) / 4;
  normal_pos_ = rest % 4 == 0 ? 4 : static_cast<int>(rest % 4);
}

void Stream::normals_of_streams(std::span<Stream> streams, std::size_t count, double* out) {
  if (streams.empty() || count == 0) return;
  for (Stream& s : streams)
    if (!s.normals_keyed_) s.key_normals();
  const int pos = streams[0].normal_pos_;
  const std::uint64_t block = streams[0].normal_block_;
  bool lockstep = streams.size() > 1;
  for (const Stream& s : streams) lockstep = lockstep && s.normal_pos_ == pos && s.normal_block_ == block;
  if (!lockstep) {
    for (std::size_t r = 0; r < streams.size(); ++r) streams[r].normals(out + r * count, count);
    return;
  }
  // The cached variates of the current block first (the same number in every stream).
  const std::size_t cached = std::min(count, static_cast<std::size_t>(4 - pos));
  for (std::size_t r = 0; r < streams.size(); ++r) {
    Stream& s = streams[r];
    for (std::size_t k = 0; k < cached; ++k) out[r * count + k] = s.normal_cache_[static_cast<std::size_t>(s.normal_pos_++)];
  }
  const std::size_t rest = count - cached;
  if (rest == 0) return;
  thread_local std::vector<std::uint64_t> keys;
  thread_local std::vector<double> last;
  keys.resize(4 * streams.size());
  last.resize(4 * streams.size());
  for (std::size_t r = 0; r < streams.size(); ++r) {
    const Stream& s = streams[r];
    keys[4 * r] = s.normal_key_[0];
    keys[4 * r + 1] = s.normal_key_[1];
    keys[4 * r + 2] = s.normal_ctr_[0];
    keys[4 * r + 3] = s.normal_ctr_[1];
  }
  detail::box_muller_streams({keys.data(), streams.size(), block, rest, out + cached, count, last.data()});
  for (std::size_t r = 0; r < streams.size(); ++r) {  // as normals() leaves a stream
    Stream& s = streams[r];
    for (std::size_t k = 0; k < 4; ++k) s.normal_cache_[k] = last[4 * r + k];
    s.normal_block_ += (rest + 3) / 4;
    s.normal_pos_ = rest % 4 == 0 ? 4 : static_cast<int>(rest % 4);
  }
}

double Stream::laplace(double b) {
  // Inverse CDF: u uniform in (-1/2, 1/2), x = -b sgn(u) ln(1 - 2|u|).
  const double u = uniform() - 0.5;
  const double mag = -b * portable_log(1.0 - 2.0 * std::fabs(u));
  return u < 0 ? -mag : mag;
}

}  // namespace ploss::rng
