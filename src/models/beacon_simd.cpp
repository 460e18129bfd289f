// The beacon model's nearest-beacon search over a whole particle set, vectorised with Highway:
// one particle per lane, the beacons broadcast. Compiled once per x86 target through
// foreach_target.h (as reward/kernel_simd.cpp), the best target chosen at run time. Only
// subtractions, multiplies, adds and min: with -ffp-contract=off (CMakeLists.txt) the results are
// the same bits on every target and equal to the scalar loop at the end.

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "models/beacon_simd.cpp"  // found through this file's include path (src/)
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <cstddef>
#include <limits>

#include "models/beacon_simd.hpp"

HWY_BEFORE_NAMESPACE();
namespace ploss::detail::beacon_simd::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void SqDistances(const double* x, std::ptrdiff_t ld, int n, int d, const double* bc, int nb, const double* z,
                 double* d2o, double* r2o) {
  const hn::ScalableTag<double> D;
  const int L = static_cast<int>(hn::Lanes(D));
  const double inf = std::numeric_limits<double>::infinity();
  int j = 0;
  for (; j + L <= n; j += L) {
    auto best = hn::Set(D, inf);
    for (int b = 0; b < nb; ++b) {
      auto diff = hn::Sub(hn::LoadU(D, x + j), hn::Set(D, bc[b]));
      auto acc = hn::Mul(diff, diff);
      for (int k = 1; k < d; ++k) {
        diff = hn::Sub(hn::LoadU(D, x + k * ld + j), hn::Set(D, bc[k * nb + b]));
        acc = hn::Add(acc, hn::Mul(diff, diff));
      }
      best = hn::Min(best, acc);
    }
    auto diff = hn::Sub(hn::Set(D, z[0]), hn::LoadU(D, x + j));
    auto r2 = hn::Mul(diff, diff);
    for (int k = 1; k < d; ++k) {
      diff = hn::Sub(hn::Set(D, z[k]), hn::LoadU(D, x + k * ld + j));
      r2 = hn::Add(r2, hn::Mul(diff, diff));
    }
    hn::StoreU(best, D, d2o + j);
    hn::StoreU(r2, D, r2o + j);
  }
  for (; j < n; ++j) {  // the same arithmetic, one particle at a time
    double best = inf;
    for (int b = 0; b < nb; ++b) {
      double diff = x[j] - bc[b];
      double acc = diff * diff;
      for (int k = 1; k < d; ++k) {
        diff = x[k * ld + j] - bc[k * nb + b];
        acc = acc + diff * diff;
      }
      best = acc < best ? acc : best;
    }
    double diff = z[0] - x[j];
    double r2 = diff * diff;
    for (int k = 1; k < d; ++k) {
      diff = z[k] - x[k * ld + j];
      r2 = r2 + diff * diff;
    }
    d2o[j] = best;
    r2o[j] = r2;
  }
}

}  // namespace ploss::detail::beacon_simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace ploss::detail {
namespace beacon_simd {
HWY_EXPORT(SqDistances);
// Unqualified HWY_DYNAMIC_DISPATCH inside this namespace (works with HWY_COMPILE_ONLY_STATIC too).
void sq_distances(const double* x, std::ptrdiff_t ld, int n, int d, const double* bc, int nb, const double* z,
                  double* d2, double* r2) {
  HWY_DYNAMIC_DISPATCH(SqDistances)(x, ld, n, d, bc, nb, z, d2, r2);
}
}  // namespace beacon_simd

void beacon_sq_distances(const double* x, std::ptrdiff_t ld, int n, int d, const double* beacons, int nb,
                         const double* z, double* d2, double* r2) {
  beacon_simd::sq_distances(x, ld, n, d, beacons, nb, z, d2, r2);
}
}  // namespace ploss::detail
#endif  // HWY_ONCE
