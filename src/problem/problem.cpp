#include "ploss/problem/problem.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <vector>

#include "ploss/core/error.hpp"
#include "ploss/reward/particle_entropy.hpp"
#include "ploss/reward/state_rewards.hpp"

namespace ploss {

double RewardSpec::operator()(const FilterStep& step, const AnyTransition& motion) const {
  if (kind == Kind::kCustom) return custom(step);
  if (kind == Kind::kWeighted) return weighted_sum(step, motion, nullptr);
  return term_reward(kind, step, motion);
}

double RewardSpec::weighted_sum(const FilterStep& step, const AnyTransition& motion, const double* entropy) const {
  // sum_t w_t rho_t in the terms' order; weight-0 terms are not evaluated (and add nothing).
  double sum = 0;
  bool first = true;
  for (const Term& t : terms) {
    if (t.weight == 0) continue;
    const double v =
        t.weight * (t.kind == Kind::kEntropy && entropy ? -*entropy : term_reward(t.kind, step, motion));
    sum = first ? v : sum + v;
    first = false;
  }
  return sum;
}

double RewardSpec::term_reward(Kind k, const FilterStep& step, const AnyTransition& motion) const {
  switch (k) {
    case Kind::kEntropy:
      return -particle_entropy(step, motion, precision);
    case Kind::kMeanState:
      return MeanStateReward(vector)(step);
    case Kind::kGoalDistance:
      return GoalDistanceReward(vector)(step);
    default:
      throw Error("RewardSpec: a reward term must be entropy, mean_state or goal_distance");
  }
}

bool RewardSpec::has_entropy() const {
  if (kind == Kind::kEntropy) return true;
  if (kind != Kind::kWeighted) return false;
  return std::any_of(terms.begin(), terms.end(), [](const Term& t) { return t.kind == Kind::kEntropy && t.weight != 0; });
}

bool RewardSpec::has_state_term() const {
  if (kind == Kind::kMeanState || kind == Kind::kGoalDistance) return true;
  if (kind != Kind::kWeighted) return false;
  return std::any_of(terms.begin(), terms.end(),
                     [](const Term& t) { return t.kind != Kind::kEntropy && t.weight != 0; });
}

void RewardSpec::operator()(std::span<const FilterStep* const> steps, const AnyTransition& motion, double* out) const {
  if (kind == Kind::kEntropy) {
    particle_entropies(steps, motion, precision, out);
    for (std::size_t r = 0; r < steps.size(); ++r) out[r] = -out[r];
    return;
  }
  if (kind == Kind::kWeighted && has_entropy()) {
    // The entropies of the group in one call (the same bits as one at a time), then the sum in
    // the order of the scalar call.
    thread_local std::vector<double> h;
    h.resize(steps.size());
    particle_entropies(steps, motion, precision, h.data());
    for (std::size_t r = 0; r < steps.size(); ++r) out[r] = weighted_sum(*steps[r], motion, &h[r]);
    return;
  }
  for (std::size_t r = 0; r < steps.size(); ++r) out[r] = (*this)(*steps[r], motion);
}

std::string RewardSpec::name() const { return to_string(kind); }

bool RewardSpec::splits() const { return kind == Kind::kWeighted && has_entropy() && has_state_term(); }

double RewardSpec::state_part(const FilterStep& step, const AnyTransition& motion) const {
  if (!splits()) return 0.0;
  double sum = 0;
  bool first = true;
  for (const Term& t : terms) {
    if (t.weight == 0 || t.kind == Kind::kEntropy) continue;
    const double v = t.weight * term_reward(t.kind, step, motion);
    sum = first ? v : sum + v;
    first = false;
  }
  return sum;
}

RewardSpec RewardSpec::simplified_part() const {
  RewardSpec s = *this;
  if (!splits()) return s;
  for (Term& t : s.terms)
    if (t.kind != Kind::kEntropy) t.weight = 0;
  return s;
}

void Problem::validate() const {
  const int d = prior.dim();
  detail::require(transition.state_dim() == d, "Problem",
                  fmt::format("transition state dimension {} differs from the prior's {}", transition.state_dim(), d));
  detail::require(observation.state_dim() == d, "Problem",
                  fmt::format("observation state dimension {} differs from the prior's {}", observation.state_dim(), d));
  if (reward.kind == RewardSpec::Kind::kMeanState || reward.kind == RewardSpec::Kind::kGoalDistance) {
    detail::require(reward.vector.size() == d && reward.vector.allFinite(), "Problem",
                    fmt::format("the {} reward needs a finite vector of dimension {}", reward.name(), d));
  }
  if (reward.kind == RewardSpec::Kind::kWeighted) {
    detail::require(!reward.terms.empty(), "Problem", "the weighted reward needs at least one term");
    int state_terms = 0;
    for (const auto& t : reward.terms) {
      detail::require(t.kind == RewardSpec::Kind::kEntropy || t.kind == RewardSpec::Kind::kMeanState ||
                          t.kind == RewardSpec::Kind::kGoalDistance,
                      "Problem",
                      fmt::format("a weighted reward's term is entropy, mean_state or goal_distance, not {}",
                                  to_string(t.kind)));
      detail::require(std::isfinite(t.weight), "Problem",
                      fmt::format("the weight of the weighted reward's {} term is {}", to_string(t.kind), t.weight));
      state_terms += t.kind != RewardSpec::Kind::kEntropy ? 1 : 0;
    }
    detail::require(state_terms <= 1, "Problem", "a weighted reward has at most one state term (one vector)");
    if (state_terms == 1)
      detail::require(reward.vector.size() == d && reward.vector.allFinite(), "Problem",
                      fmt::format("the weighted reward's state term needs a finite vector of dimension {}", d));
  }
  if (reward.kind == RewardSpec::Kind::kCustom) {
    detail::require(static_cast<bool>(reward.custom), "Problem", "the custom reward function is empty");
  }
  detail::check_params(filter);
}

}  // namespace ploss
