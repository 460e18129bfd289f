#include "ploss/filter/resample.hpp"

#include <fmt/format.h>

#include <limits>
#include <vector>

#include "ploss/core/error.hpp"
#include "filter/resample_simd.hpp"

namespace ploss {

std::vector<int> low_variance_resample(std::span<const double> weights, int m, rng::Stream& s) {
  detail::require(!weights.empty(), "low_variance_resample", "no weights");
  if (m < 1) detail::require(false, "low_variance_resample", fmt::format("m must be >= 1, got {}", m));
  std::vector<int> out(static_cast<std::size_t>(m));
  low_variance_resample_into(weights, s, out);
  return out;
}

namespace detail {
void low_variance_indices_histogram(std::span<const double> weights, double r, std::span<int> out) {
  const int m = static_cast<int>(out.size());
  const int n = static_cast<int>(weights.size());
  const double step = 1.0 / m;
  thread_local std::vector<int> hist;  // grow-only: h[c] = #{i : cnt_i = c}, c = 0 .. M
  hist.assign(static_cast<std::size_t>(m) + 1, 0);
  double c = 0.0;
  for (int i = 0; i < n; ++i) {
    c = i == 0 ? weights[0] : c + weights[static_cast<std::size_t>(i)];
    ++hist[static_cast<std::size_t>(points_at_or_below(c, r, step, m))];
  }
  int below = 0;  // #{i : cnt_i <= k}
  for (int k = 0; k < m; ++k) {
    below += hist[static_cast<std::size_t>(k)];
    out[static_cast<std::size_t>(k)] = below < n - 1 ? below : n - 1;
  }
}

void low_variance_indices(std::span<const double> weights, double r, std::span<int> out) {
  const int m = static_cast<int>(out.size());
  const int n = static_cast<int>(weights.size());
  const double step = 1.0 / m;
  // Table 4.4's walk, `while (u > c && i < n - 1) c += w[++i]` with u_k = r + k / M, gives draw k
  // the first i whose running sum c_i = (((w_0 + w_1) + w_2) + ...) is >= u_k (clamped to
  // n - 1), i.e. out[k] = min(#{i : c_i < u_k}, n - 1). Both sequences are non-decreasing, so
  // #{i : c_i < u_k} = #{i : cnt_i <= k} with cnt_i = #{k' : u_k' <= c_i}, the number of points at
  // or below c_i (points_at_or_below). The walk mispredicted once per draw (10 % of a
  // 25-particle filter step); this is O(N + M) without a data-dependent branch per draw, and
  // gives the walk's indices bit for bit.
  //
  // With cnt_i non-decreasing in i (always, for weights >= 0: rounding is monotonic, so the
  // running sums never decrease), #{i : cnt_i <= k} = 1 + max{i : cnt_i <= k} is the running
  // maximum of last[v] = 1 + max{i : cnt_i = v} (0 when no cnt_i is v) over v <= k. The stores
  // last[cnt_i] = i + 1 depend on no load, where a histogram's increments of one slot wait on
  // each other. Two passes: the running sums (the one serial chain, in the walk's order) with
  // their counts, vector by vector in SIMD lanes (the counts of one vector overlap the next one's
  // chain); then the stores and the running maximum. Counts that decrease somewhere (negative or
  // NaN weights, outside the contract) take the histogram, which needs no order.
  thread_local std::vector<int> cnt, last;
  if (cnt.size() < static_cast<std::size_t>(n)) cnt.resize(static_cast<std::size_t>(n));
  int* ct = cnt.data();
  running_sum_counts(weights.data(), n, r, step, m, ct);  // resample_simd.cpp
  last.assign(static_cast<std::size_t>(m) + 1, 0);
  int* lp = last.data();
  int decreasing = 0, prev = 0;
  for (int i = 0; i < n; ++i) {
    const int k = ct[i];
    decreasing |= k < prev;
    prev = k;
    lp[k] = i + 1;
  }
  if (decreasing) {
    low_variance_indices_histogram(weights, r, out);
    return;
  }
  int below = 0;  // #{i : cnt_i <= k}
  for (int k = 0; k < m; ++k) {
    below = lp[k] > below ? lp[k] : below;
    out[static_cast<std::size_t>(k)] = below < n - 1 ? below : n - 1;
  }
}
}  // namespace detail

void low_variance_resample_into(std::span<const double> weights, rng::Stream& s, std::span<int> out) {
  detail::require(!weights.empty(), "low_variance_resample", "no weights");
  const int m = static_cast<int>(out.size());
  if (m < 1) detail::require(false, "low_variance_resample", fmt::format("m must be >= 1, got {}", m));
  detail::low_variance_indices(weights, s.uniform() * (1.0 / m), out);
}

}  // namespace ploss
