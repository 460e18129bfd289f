#include "ploss/filter/resample.hpp"

#include <fmt/format.h>

#include "ploss/core/error.hpp"

namespace ploss {

std::vector<int> low_variance_resample(std::span<const double> weights, int m, rng::Stream& s) {
  detail::require(!weights.empty(), "low_variance_resample", "no weights");
  if (m < 1) detail::require(false, "low_variance_resample", fmt::format("m must be >= 1, got {}", m));
  const int n = static_cast<int>(weights.size());
  const double step = 1.0 / m;
  const double r = s.uniform() * step;
  std::vector<int> out(static_cast<std::size_t>(m));
  int i = 0;
  double c = weights[0];
  for (int k = 0; k < m; ++k) {
    const double u = r + k * step;
    while (u > c && i < n - 1) c += weights[++i];
    out[static_cast<std::size_t>(k)] = i;
  }
  return out;
}

}  // namespace ploss
