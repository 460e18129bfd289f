// The projection phi of a return distribution, and the paper rule's decision of one level on
// given samples (pure functions; experiment/decision.hpp).
#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "decision_run.hpp"
#include "ploss/core/error.hpp"
#include "ploss/experiment/decision.hpp"

namespace ploss {

using detail::ix;

double project(std::span<const double> returns, Projection phi, double cvar_level) {
  detail::require(!returns.empty(), "project", "no returns");
  if (phi == Projection::kExpectation) {
    double s = 0;
    for (double v : returns) s += v;
    return s / static_cast<double>(returns.size());
  }
  detail::require(cvar_level > 0 && cvar_level <= 1, "decision.cvar_level",
                  fmt::format("must be in (0, 1], got {}", cvar_level));
  std::vector<double> v(returns.begin(), returns.end());
  const auto k = static_cast<std::size_t>(std::ceil(cvar_level * static_cast<double>(v.size()) - 1e-9));
  const std::size_t kk = std::max<std::size_t>(1, std::min(k, v.size()));
  std::partial_sort(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(kk), v.end());
  double s = 0;
  for (std::size_t i = 0; i < kk; ++i) s += v[i];
  return s / static_cast<double>(kk);
}

LevelDecision decide_level(const LevelSamples& s, Projection phi, double cvar_level, double delta, double risk,
                           double alpha) {
  const std::size_t K = s.g_simpl.size();
  detail::require(K >= 2 && s.lower.size() == K && s.upper.size() == K, "decide_level", "needs >= 2 candidates");
  const std::size_t P = s.g_simpl[0].size();
  for (std::size_t k = 0; k < K; ++k)
    detail::require(s.g_simpl[k].size() == P && s.lower[k].size() == P && s.upper[k].size() == P && P > 0,
                    "decide_level", "every candidate needs the same number of histories");
  LevelDecision d;
  d.objective.resize(K);
  for (std::size_t k = 0; k < K; ++k) d.objective[k] = project(s.g_simpl[k], phi, cvar_level);
  d.chosen = static_cast<int>(std::max_element(d.objective.begin(), d.objective.end()) - d.objective.begin());
  const std::size_t c = ix(d.chosen);
  d.pbloss_tdf.assign(K, 0.0);
  d.beta.assign(K, 0.0);
  std::vector<double> lb(P);
  for (std::size_t k = 0; k < K; ++k) {
    if (k == c) continue;
    for (std::size_t i = 0; i < P; ++i)
      lb[i] = pbloss_value(s.g_simpl[c][i], s.lower[c][i], s.upper[c][i], s.g_simpl[k][i], s.lower[k][i], s.upper[k][i]);
    d.pbloss_tdf[k] = tail_fraction(lb, delta);
    d.beta[k] = beta_bound(d.pbloss_tdf[k], alpha);
    d.beta_union += d.beta[k];
  }
  d.accepted = d.beta_union <= risk;
  return d;
}

}  // namespace ploss
