#pragma once
// The normal sampler of stream contract 2 (docs/DECISIONS.md, "Randomness"): Box-Muller over
// Philox4x32-10 blocks. Shared by the scalar path (stream.cpp, portable_math.cpp) and the SIMD
// lanes (normal_simd.cpp) so that both use the same constants in the same order of operations;
// every file that includes it is compiled with -ffp-contract=off (CMakeLists.txt).

#include <array>
#include <cstddef>
#include <cstdint>

namespace ploss::detail::box_muller {

// Taylor coefficients, as the compiler rounds them: sin phi = phi + phi z S(z), with
// S(z) = sum_{k=1..8} (-1)^k z^(k-1) / (2k+1)!, and cos phi = 1 + z C(z), with
// C(z) = sum_{k=1..9} (-1)^k z^(k-1) / (2k)!, z = phi^2. For |phi| <= pi/4 the first omitted terms
// are below 1e-19 (phi^19 / 19! and phi^20 / 20!): the truncation is far under half an ulp.
inline constexpr int kSinTerms = 8;
inline constexpr int kCosTerms = 9;
inline constexpr std::array<double, kSinTerms> kSin = [] {
  std::array<double, kSinTerms> c{};
  double f = 1.0;  // (2k+1)!
  for (int k = 1; k <= kSinTerms; ++k) {
    f *= (2.0 * k) * (2.0 * k + 1.0);
    c[static_cast<std::size_t>(k - 1)] = (k % 2 ? -1.0 : 1.0) / f;
  }
  return c;
}();
inline constexpr std::array<double, kCosTerms> kCos = [] {
  std::array<double, kCosTerms> c{};
  double f = 1.0;  // (2k)!
  for (int k = 1; k <= kCosTerms; ++k) {
    f *= (2.0 * k - 1.0) * (2.0 * k);
    c[static_cast<std::size_t>(k - 1)] = (k % 2 ? -1.0 : 1.0) / f;
  }
  return c;
}();

// (pi / 2) 2^-30: the angle of one step of a quadrant's 30-bit fraction (rounded once).
inline constexpr double kQuadrantStep = 1.57079632679489661923 / 1073741824.0;
// 2^-32: a 32-bit word x maps to the uniform (x + 1/2) 2^-32 in (0, 1), exactly.
inline constexpr double kWordScale = 1.0 / 4294967296.0;

}  // namespace ploss::detail::box_muller
