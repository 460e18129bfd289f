#include "ploss/filter/resample.hpp"

#include <fmt/format.h>

#include <limits>
#include <vector>

#include "ploss/core/error.hpp"

namespace ploss {

std::vector<int> low_variance_resample(std::span<const double> weights, int m, rng::Stream& s) {
  detail::require(!weights.empty(), "low_variance_resample", "no weights");
  if (m < 1) detail::require(false, "low_variance_resample", fmt::format("m must be >= 1, got {}", m));
  std::vector<int> out(static_cast<std::size_t>(m));
  low_variance_resample_into(weights, s, out);
  return out;
}

namespace detail {
void low_variance_indices(std::span<const double> weights, double r, std::span<int> out) {
  const int m = static_cast<int>(out.size());
  const int n = static_cast<int>(weights.size());
  const double step = 1.0 / m;
  // Table 4.4's walk, `while (u > c && i < n - 1) c += w[++i]` with u_k = r + k / M, gives draw k
  // the first i whose running sum c_i = (((w_0 + w_1) + w_2) + ...) is >= u_k (clamped to
  // n - 1), i.e. out[k] = min(#{i : c_i < u_k}, n - 1). Both sequences are non-decreasing, so
  // #{i : c_i < u_k} = #{i : cnt_i <= k} with cnt_i = #{k' : u_k' <= c_i}, the number of points at
  // or below c_i. cnt_i is found from its estimate (c_i - r) M, then corrected against the points
  // themselves (the same doubles r + k * step as the walk's; the estimate is off by one at most,
  // rarely), and a histogram of the cnt_i and its running sum give every out[k]: O(N + M), no
  // data-dependent branch per draw (the walk's mispredicted once per draw, 10 % of a 25-particle
  // filter step). The same indices as the walk, bit for bit.
  thread_local std::vector<int> hist;  // grow-only: h[c] = #{i : cnt_i = c}, c = 0 .. M
  hist.assign(static_cast<std::size_t>(m) + 1, 0);
  auto point = [&](int k) { return r + k * step; };
  double c = 0.0;
  for (int i = 0; i < n; ++i) {
    c = i == 0 ? weights[0] : c + weights[static_cast<std::size_t>(i)];
    const double t = (c - r) * m;
    int k = !(t >= 0.0) ? 0 : t >= m ? m : static_cast<int>(t) + 1;  // NaN -> 0
    while (k > 0 && point(k - 1) > c) --k;
    while (k < m && point(k) <= c) ++k;
    ++hist[static_cast<std::size_t>(k)];
  }
  int below = 0;  // #{i : cnt_i <= k}
  for (int k = 0; k < m; ++k) {
    below += hist[static_cast<std::size_t>(k)];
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
