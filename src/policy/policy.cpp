#include "ploss/policy/policy.hpp"

#include <fmt/format.h>

#include "ploss/core/error.hpp"

namespace ploss {

Policy Policy::open_loop(std::vector<Vector> actions, std::string name) {
  detail::require(!actions.empty(), "Policy::open_loop", "the action sequence is empty");
  const auto d = actions.front().size();
  for (std::size_t l = 0; l < actions.size(); ++l) {
    detail::require(actions[l].size() == d && d >= 1 && actions[l].allFinite(), "Policy::open_loop",
                    fmt::format("action {} must be finite and of dimension {}", l, d));
  }
  Policy p;
  p.dim_ = static_cast<int>(d);
  p.horizon_ = static_cast<int>(actions.size());
  p.actions_ = std::move(actions);
  p.name_ = std::move(name);
  return p;
}

Policy Policy::closed_loop(Fn fn, int action_dim, std::string name, int horizon) {
  detail::require(static_cast<bool>(fn), "Policy::closed_loop", "the policy function is empty");
  detail::require(action_dim >= 1 && action_dim <= kMaxDim, "Policy::closed_loop", "action dimension out of range");
  detail::require(horizon >= 0, "Policy::closed_loop", "horizon must be >= 0");
  Policy p;
  p.fn_ = std::move(fn);
  p.dim_ = action_dim;
  p.horizon_ = horizon;
  p.name_ = std::move(name);
  return p;
}

Vector Policy::action(const ParticleBelief& belief, int depth) const {
  detail::require(depth >= 0, "Policy::action", "depth must be >= 0");
  if (!fn_) {
    detail::require(depth < horizon_, "Policy::action",
                    fmt::format("policy '{}' has {} actions, asked for depth {}", name_, horizon_, depth));
    return actions_[static_cast<std::size_t>(depth)];
  }
  Vector a = fn_(belief, depth);
  detail::require(a.size() == dim_ && a.allFinite(), "Policy::action",
                  fmt::format("policy '{}' returned a non-finite action or one of dimension {} (expected {}) at depth {}",
                              name_, a.size(), dim_, depth));
  return a;
}

}  // namespace ploss
