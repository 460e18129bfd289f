#pragma once
// The low-variance resampler's counts in SIMD lanes (src/filter/resample_simd.cpp, Highway with
// run-time dispatch). The counts are integers defined by comparisons of the same doubles on every
// target, so every target gives the same counts as the scalar points_at_or_below.

namespace ploss::detail {

// #{k in 0 .. M - 1 : r + k * step <= c} (the points at or below c), from its estimate
// (c - r) M, corrected against the points themselves: the walk's doubles r + k * step. For any c
// (NaN gives 0).
inline int points_at_or_below(double c, double r, double step, int m) {
  auto point = [&](int k) { return r + k * step; };
  const double t = (c - r) * m;
  int k = !(t >= 0.0) ? 0 : t >= m ? m : static_cast<int>(t) + 1;  // NaN -> 0
  while (k > 0 && point(k - 1) > c) --k;
  while (k < m && point(k) <= c) ++k;
  return k;
}

// ct[i] = points_at_or_below(c_i, r, step, m) for i < n, m >= 1, with the running sums
// c_0 = w_0, c_i = c_{i-1} + w_i (the walk's order and bits).
void running_sum_counts(const double* w, int n, double r, double step, int m, int* ct);

}  // namespace ploss::detail
