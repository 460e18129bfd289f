#pragma once
// The beacon model's batched log-likelihood (src/models/beacon_simd.cpp, Highway with run-time
// dispatch): the same bits as the scalar BeaconObservation::log_pdf on every SIMD target.
#include <cstddef>

namespace ploss::detail {

struct BeaconLogPdfArgs {
  const double* x = nullptr;        // particles, column-major: coordinate k of particle j at x[k * ld + j]
  std::ptrdiff_t ld = 0;
  int n = 0;                        // particles
  int d = 0;                        // dimension
  const double* beacons = nullptr;  // coordinate k of beacon b at beacons[k * nb + b]
  int nb = 0;
  const double* z = nullptr;        // the observation
  double w = 0;                     // noise scale
  bool capped = true;               // law: w min(1, d2) (capped) or w d2
  double var_floor = 0;
  double* out = nullptr;            // out[j] = ln N(z; x_j, v(x_j) I)
};

// out[j] = -1/2 |z - x_j|^2 / v_j - d/2 (ln 2 pi + ln v_j), v_j = max(floor, law(d2_j)), d2_j the
// squared distance to the nearest beacon; returns how many particles have law(d2_j) <= floor.
// Squared norms are summed over k in order with separate multiplies and adds, ln is portable_log
// (rng/portable_log-inl.h), and the file is compiled with -ffp-contract=off: every target gives
// the bits of the scalar code (for d <= 3, where Eigen's squaredNorm sums in the same order).
int beacon_log_pdf_n(const BeaconLogPdfArgs& a);

}  // namespace ploss::detail
