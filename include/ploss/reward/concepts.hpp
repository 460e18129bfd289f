#pragma once
// Belief-dependent reward operators rho(b, a, z, b') (docs/METHOD.md, "Models"). A reward reads one FilterStep,
// which carries the belief before the update (the set that was propagated), the action, the
// observation and the posterior, and returns a finite double.
// Essential: operator()(const FilterStep&) const -> double. Must be thread-safe (const).
#include <concepts>

#include "ploss/filter/particle_filter.hpp"

namespace ploss {

template <class R>
concept BeliefReward = requires(const R& r, const FilterStep& s) {
  { r(s) } -> std::convertible_to<double>;
};

}  // namespace ploss
