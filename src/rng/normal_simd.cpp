// Stream contract 2's normals in SIMD lanes: Philox4x32-10 blocks, one per 64-bit lane (the
// 32 x 32 -> 64-bit products are MulEven), then Box-Muller with portable_log
// (rng/portable_log-inl.h) and portable_sincos_turn written out operation for operation. Only
// integer operations, IEEE +, -, *, / and sqrt, no fused multiply-add (the file is compiled with
// -ffp-contract=off, CMakeLists.txt), so every target (SSSE3 ... AVX-512, scalar) gives the bits
// of the scalar box_muller_block (stream.cpp). Compiled once per x86 target through
// foreach_target.h, chosen at run time.

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "rng/normal_simd.cpp"  // found through this file's include path (src/)
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <Random123/philox.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "rng/box_muller.hpp"
#include "rng/normal_simd.hpp"
#include "rng/portable_log-inl.h"

HWY_BEFORE_NAMESPACE();
namespace ploss::detail::normal_simd::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
namespace bm = detail::box_muller;

using DU = hn::ScalableTag<std::uint64_t>;
using DD = hn::Rebind<double, DU>;
using VU = hn::Vec<DU>;
using VD = hn::Vec<DD>;

// (x + 1/2) 2^-32 for 32-bit x in 64-bit lanes: x as a double through the exponent of 2^52
// (exact for x < 2^52), then exact steps; static_cast<double>(x) + 0.5 in the scalar code.
HWY_INLINE VD HalfOffset(DD d, DU du, VU x) {
  const VD two52 = hn::Set(d, 4503599627370496.0);
  const VD xd = hn::Sub(hn::BitCast(d, hn::Or(x, hn::Set(du, 0x4330000000000000ull))), two52);
  return hn::Add(xd, hn::Set(d, 0.5));
}

// sin and cos of 2 pi (x + 1/2) 2^-32 (portable_sincos_turn's steps).
HWY_INLINE void SinCosTurn(DD d, DU du, VU x, VD& s, VD& c) {
  const VU q = hn::ShiftRight<30>(x);
  VU r = hn::And(x, hn::Set(du, 0x3FFFFFFFull));
  const auto upper = hn::TestBit(r, hn::Set(du, 0x20000000ull));  // r >= 2^29
  r = hn::IfThenElse(upper, hn::Sub(hn::Set(du, 0x3FFFFFFFull), r), r);
  const VD phi = hn::Mul(HalfOffset(d, du, r), hn::Set(d, bm::kQuadrantStep));
  const VD z = hn::Mul(phi, phi);
  VD ps = hn::Set(d, bm::kSin[bm::kSinTerms - 1]);
  for (int k = bm::kSinTerms - 2; k >= 0; --k) ps = hn::Add(hn::Mul(ps, z), hn::Set(d, bm::kSin[static_cast<std::size_t>(k)]));
  VD pc = hn::Set(d, bm::kCos[bm::kCosTerms - 1]);
  for (int k = bm::kCosTerms - 2; k >= 0; --k) pc = hn::Add(hn::Mul(pc, z), hn::Set(d, bm::kCos[static_cast<std::size_t>(k)]));
  const VD sin_phi = hn::Add(phi, hn::Mul(hn::Mul(phi, z), ps));
  const VD cos_phi = hn::Add(hn::Set(d, 1.0), hn::Mul(z, pc));
  const VU one = hn::Set(du, 1), two = hn::Set(du, 2);
  const auto odd = hn::Eq(hn::And(q, one), one);
  const auto swap = hn::Xor(hn::RebindMask(d, upper), hn::RebindMask(d, odd));
  const VD sm = hn::IfThenElse(swap, cos_phi, sin_phi), cm = hn::IfThenElse(swap, sin_phi, cos_phi);
  const auto neg_s = hn::RebindMask(d, hn::Eq(hn::And(q, two), two));
  const auto neg_c = hn::RebindMask(d, hn::Eq(hn::And(hn::Add(q, one), two), two));
  s = hn::IfThenElse(neg_s, hn::Neg(sm), sm);
  c = hn::IfThenElse(neg_c, hn::Neg(cm), cm);
}

// R(x) = sqrt(-2 ln((x + 1/2) 2^-32)).
HWY_INLINE VD Radius(DD d, DU du, VU x) {
  const VD u = hn::Mul(HalfOffset(d, du, x), hn::Set(d, bm::kWordScale));
  return hn::Sqrt(hn::Mul(hn::Set(d, -2.0), detail::HWY_NAMESPACE::PortableLogNormal(d, u)));
}

// a b for a, b < 2^32 in 64-bit lanes: the 32 x 32 -> 64-bit products of the even 32-bit lanes.
HWY_INLINE VU MulLow32(VU a, VU b) {
#if HWY_TARGET == HWY_SCALAR
  return hn::Mul(a, b);  // one 64-bit lane: the product itself
#else
  const hn::Repartition<std::uint32_t, DU> d32;
  return hn::MulEven(hn::BitCast(d32, a), hn::BitCast(d32, b));
#endif
}

// Philox4x32-10's round keys (Random123's philox.h: the key bumped by the Weyl constants after
// each round, mod 2^32), one vector per round, for keys given per lane (values < 2^32 in 64-bit
// lanes). Computed once per call, not once per block.
struct RoundKeys {
  VU k0[10], k1[10];
};
HWY_INLINE void SetRoundKeys(DU du, VU k0, VU k1, RoundKeys& rk) {
  const VU lo32 = hn::Set(du, 0xFFFFFFFFull);
  const VU w0 = hn::Set(du, PHILOX_W32_0), w1 = hn::Set(du, PHILOX_W32_1);
  for (int r = 0; r < 10; ++r) {
    rk.k0[r] = k0;
    rk.k1[r] = k1;
    k0 = hn::And(hn::Add(k0, w0), lo32);
    k1 = hn::And(hn::Add(k1, w1), lo32);
  }
}

// Philox4x32-10's ten rounds on the counter (x0, x1, x2, x3) (values < 2^32 in 64-bit lanes):
// two 32 x 32 -> 64-bit products per round.
HWY_INLINE void Philox4x32Rounds(DU du, const RoundKeys& rk, VU& x0, VU& x1, VU& x2, VU& x3) {
  const VU lo32 = hn::Set(du, 0xFFFFFFFFull);
  const VU m0 = hn::Set(du, PHILOX_M4x32_0), m1 = hn::Set(du, PHILOX_M4x32_1);
  for (int r = 0; r < 10; ++r) {
    const VU p0 = MulLow32(m0, x0);  // lanes hold x < 2^32
    const VU p1 = MulLow32(m1, x2);
    const VU n0 = hn::Xor(hn::Xor(hn::ShiftRight<32>(p1), x1), rk.k0[r]);
    const VU n2 = hn::Xor(hn::Xor(hn::ShiftRight<32>(p0), x3), rk.k1[r]);
    x1 = hn::And(p1, lo32);
    x3 = hn::And(p0, lo32);
    x0 = n0;
    x2 = n2;
  }
}

// Block b = first + lane of one stream: the counter {b mod 2^32, b >> 32, c2, c3}.
HWY_INLINE void Philox4x32(DU du, std::uint64_t first, const RoundKeys& rk, std::uint32_t c2, std::uint32_t c3,
                           VU& x0, VU& x1, VU& x2, VU& x3) {
  const VU b = hn::Add(hn::Set(du, first), hn::Iota(du, 0));
  x0 = hn::And(b, hn::Set(du, 0xFFFFFFFFull));
  x1 = hn::ShiftRight<32>(b);
  x2 = hn::Set(du, c2);
  x3 = hn::Set(du, c3);
  Philox4x32Rounds(du, rk, x0, x1, x2, x3);
}

// The same block b of several streams, a stream per lane: the counter {b mod 2^32, b >> 32,
// c2[lane], c3[lane]} under the lanes' round keys.
HWY_INLINE void Philox4x32Keys(DU du, std::uint64_t b, const RoundKeys& rk, VU c2, VU c3, VU& x0, VU& x1, VU& x2,
                               VU& x3) {
  x0 = hn::Set(du, b & 0xFFFFFFFFull);
  x1 = hn::Set(du, b >> 32);
  x2 = c2;
  x3 = c3;
  Philox4x32Rounds(du, rk, x0, x1, x2, x3);
}

void BoxMullerStreams(const BoxMullerStreamsArgs& a) {
  const DU du;
  const DD d;
  const std::size_t L = hn::Lanes(du);
  const std::size_t blocks = (a.count + 3) / 4;
  HWY_ALIGN double tmp[4 * HWY_MAX_BYTES / sizeof(double)];
  HWY_ALIGN std::uint64_t kb[4][HWY_MAX_BYTES / sizeof(std::uint64_t)];
  for (std::size_t r0 = 0; r0 < a.streams; r0 += L) {
    const std::size_t lanes = a.streams - r0 < L ? a.streams - r0 : L;
    // This vector's streams' keys (a short last vector repeats its last stream: computed, not stored).
    for (std::size_t l = 0; l < L; ++l) {
      const std::size_t r = r0 + (l < lanes ? l : lanes - 1);
      kb[0][l] = a.keys[4 * r];
      kb[1][l] = a.keys[4 * r + 1];
      kb[2][l] = a.keys[4 * r + 2];
      kb[3][l] = a.keys[4 * r + 3];
    }
    RoundKeys rk;
    SetRoundKeys(du, hn::Load(du, kb[0]), hn::Load(du, kb[1]), rk);
    const VU c2 = hn::Load(du, kb[2]), c3 = hn::Load(du, kb[3]);
    for (std::size_t b = 0; b < blocks; ++b) {
      VU x0, x1, x2, x3;
      Philox4x32Keys(du, a.first + b, rk, c2, c3, x0, x1, x2, x3);
      const VD ra = Radius(d, du, x0), rb = Radius(d, du, x2);
      VD sa, ca, sb, cb;
      SinCosTurn(d, du, x1, sa, ca);
      SinCosTurn(d, du, x3, sb, cb);
      hn::StoreInterleaved4(hn::Mul(ra, ca), hn::Mul(ra, sa), hn::Mul(rb, cb), hn::Mul(rb, sb), d, tmp);
      const std::size_t q = 4 * b, take = a.count - q < 4 ? a.count - q : 4;
      if (take == 4) {  // a whole block per stream: four doubles each, a fixed-size copy
        for (std::size_t l = 0; l < lanes; ++l) std::memcpy(a.out + (r0 + l) * a.stride + q, tmp + 4 * l, 4 * sizeof(double));
      } else {
        for (std::size_t l = 0; l < lanes; ++l)
          for (std::size_t k = 0; k < take; ++k) a.out[(r0 + l) * a.stride + q + k] = tmp[4 * l + k];
      }
      if (b + 1 == blocks)
        for (std::size_t l = 0; l < lanes; ++l) std::memcpy(a.last + 4 * (r0 + l), tmp + 4 * l, 4 * sizeof(double));
    }
  }
}

void BoxMullerNormals(const std::uint32_t* key, const std::uint32_t* ctr_hi, std::uint64_t first, std::size_t count,
                      double* out, double* last_block) {
  const DU du;
  const DD d;
  const std::size_t L = hn::Lanes(du);
  const std::size_t blocks = (count + 3) / 4;
  HWY_ALIGN double tail[4 * HWY_MAX_BYTES / sizeof(double)];
  RoundKeys rk;
  SetRoundKeys(du, hn::Set(du, key[0]), hn::Set(du, key[1]), rk);
  for (std::size_t b = 0; b < blocks; b += L) {
    VU x0, x1, x2, x3;
    Philox4x32(du, first + b, rk, ctr_hi[0], ctr_hi[1], x0, x1, x2, x3);
    const VD ra = Radius(d, du, x0), rb = Radius(d, du, x2);
    VD sa, ca, sb, cb;
    SinCosTurn(d, du, x1, sa, ca);
    SinCosTurn(d, du, x3, sb, cb);
    const bool whole = 4 * (b + L) <= count;  // all of this vector's normals go to out
    double* o = whole ? out + 4 * b : tail;
    hn::StoreInterleaved4(hn::Mul(ra, ca), hn::Mul(ra, sa), hn::Mul(rb, cb), hn::Mul(rb, sb), d, o);
    if (!whole)
      for (std::size_t k = 4 * b; k < count; ++k) out[k] = tail[k - 4 * b];
    if (b + L >= blocks)  // the last block is in this vector
      for (std::size_t q = 0; q < 4; ++q) last_block[q] = o[4 * (blocks - 1 - b) + q];
  }
}

}  // namespace ploss::detail::normal_simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace ploss::detail {
namespace normal_simd {
HWY_EXPORT(BoxMullerNormals);
HWY_EXPORT(BoxMullerStreams);
}  // namespace normal_simd
void box_muller_normals(const std::uint32_t key[2], const std::uint32_t ctr_hi[2], std::uint64_t first,
                        std::size_t count, double* out, double last_block[4]) {
  if (count == 0) return;
  HWY_DYNAMIC_DISPATCH(normal_simd::BoxMullerNormals)(key, ctr_hi, first, count, out, last_block);
}
void box_muller_streams(const BoxMullerStreamsArgs& a) {
  if (a.count == 0 || a.streams == 0) return;
  HWY_DYNAMIC_DISPATCH(normal_simd::BoxMullerStreams)(a);
}
}  // namespace ploss::detail
#endif  // HWY_ONCE
