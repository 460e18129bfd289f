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

void low_variance_resample_into(std::span<const double> weights, rng::Stream& s, std::span<int> out) {
  detail::require(!weights.empty(), "low_variance_resample", "no weights");
  const int m = static_cast<int>(out.size());
  if (m < 1) detail::require(false, "low_variance_resample", fmt::format("m must be >= 1, got {}", m));
  const int n = static_cast<int>(weights.size());
  const double step = 1.0 / m;
  const double r = s.uniform() * step;
  // Table 4.4's walk, `while (u > c && i < n - 1) c += w[++i]`, without its data-dependent
  // branches (mispredicted about once per draw: 10 % of a 25-particle filter step): the running
  // sums c_i = (((w_0 + w_1) + w_2) + ...) are formed once, in the walk's order (the same
  // doubles), and since they never decrease, the walk from i stops at the first i' >= i with
  // c_i' >= u, i.e. after as many steps as there are c < u in the following ones; those are
  // counted kW at a time, branch-free. The same indices as the walk, bit for bit.
  constexpr int kW = 8;
  thread_local std::vector<double> cum;  // c_0 .. c_{n-1}, then kW sentinels +inf
  cum.resize(static_cast<std::size_t>(n) + kW);
  double c = weights[0];
  cum[0] = c;
  for (int i = 1; i < n; ++i) cum[static_cast<std::size_t>(i)] = c += weights[static_cast<std::size_t>(i)];
  for (int t = 0; t < kW; ++t) cum[static_cast<std::size_t>(n + t)] = std::numeric_limits<double>::infinity();
  const double* C = cum.data();
  int i = 0;
  for (int k = 0; k < m; ++k) {
    const double u = r + k * step;
    for (;;) {
      int cnt = 0;
      for (int t = 0; t < kW; ++t) cnt += C[i + t] < u ? 1 : 0;
      i += cnt;
      if (cnt < kW) break;
    }
    out[static_cast<std::size_t>(k)] = i < n - 1 ? i : n - 1;
    if (i > n - 1) i = n - 1;
  }
}

}  // namespace ploss
