#pragma once
// A planning problem as the experiment layer sees it (the P rho-POMDP of eq:ExtendedPOMDP): the
// models behind the type-erased wrappers, the prior of the root belief, the belief-dependent
// reward and the filter's parameters.
#include <functional>
#include <span>
#include <vector>
#include <string>

#include "ploss/core/names.hpp"
#include "ploss/core/types.hpp"
#include "ploss/filter/particle_filter.hpp"
#include "ploss/models/any_model.hpp"
#include "ploss/reward/particle_entropy.hpp"

namespace ploss {

// The reward operator rho(b, a, z, b') of the problem. Kinds the bounds know about are named, so
// that the probability-one bounds can check they apply; kCustom takes any function.
struct RewardSpec {
  enum class Kind {
    kEntropy,       // rho = -H, the Boers particle entropy (eq: differential_entropy)
    kMeanState,     // rho = c . sum_j w'_j x'_j (the toy example's sample mean)
    kGoalDistance,  // rho = -sum_j w'_j |x'_j - goal|
    kCustom,        // rho = custom(step)
    kWeighted,      // rho = sum_t w_t rho_t over `terms` (e.g. -w_g E|x - goal| - lambda H)
  };
  // One term of a kWeighted reward: a kind among kEntropy, kMeanState, kGoalDistance (its vector
  // is the spec's `vector`) and its weight.
  struct Term {
    Kind kind = Kind::kEntropy;
    double weight = 1.0;
  };
  Kind kind = Kind::kEntropy;
  Vector vector;  // c for kMeanState, the goal for kGoalDistance (and for such a term of kWeighted)
  std::function<double(const FilterStep&)> custom;
  // kWeighted: the terms, summed in this order; a term of weight 0 is not evaluated, so a sum whose
  // other weights are 0 and whose one term has weight 1 is that term's reward, bit for bit.
  std::vector<Term> terms;
  // kEntropy: the kernel's arithmetic; kDouble (default) is byte-reproducible, kFloat is
  // 2.5x faster with |error on H| <= 3e-6 nats (docs/PERFORMANCE.md).
  KernelPrecision precision = KernelPrecision::kDouble;

  static RewardSpec entropy() { return {}; }
  static RewardSpec mean_state(Vector c) { return {Kind::kMeanState, std::move(c), {}, {}, KernelPrecision::kDouble}; }
  static RewardSpec goal_distance(Vector goal) {
    return {Kind::kGoalDistance, std::move(goal), {}, {}, KernelPrecision::kDouble};
  }
  static RewardSpec custom_reward(std::function<double(const FilterStep&)> f) {
    return {Kind::kCustom, {}, std::move(f), {}, KernelPrecision::kDouble};
  }
  // The weighted sum; `vector` is the goal or direction of its state term (at most one state term).
  static RewardSpec weighted(std::vector<Term> terms, Vector vector) {
    return {Kind::kWeighted, std::move(vector), {}, std::move(terms), KernelPrecision::kDouble};
  }
  // Whether rho contains the O(N^2) entropy (kEntropy, or a kWeighted term of nonzero weight):
  // the cost models and the entropy kernel's grouping read it.
  bool has_entropy() const;
  // Whether rho contains a state term (kMeanState, kGoalDistance, or such a nonzero term).
  bool has_state_term() const;

  // rho of one filter step; `motion` is the problem's transition (the entropy needs it).
  double operator()(const FilterStep& step, const AnyTransition& motion) const;
  // rho of several filter steps, out[r] = (*this)(*steps[r], motion) bit for bit; the entropy's
  // kernels run together (particle_entropies).
  void operator()(std::span<const FilterStep* const> steps, const AnyTransition& motion, double* out) const;
  std::string name() const;  // the kind's name (kRewardKindNames)

  // The simplification replaces only what costs: a kWeighted reward with both an entropy term
  // (O(N^2)) and a state term (O(N)) splits into
  //   rho(b) = state_part(b) + simplified_part()(b)      (up to rounding),
  // and a simplified belief b_n of the N-particle belief b is rewarded with
  //   state_part(b) + simplified_part()(b_n),
  // so the state terms stay exact and only the entropy is estimated from n particles.
  bool splits() const;
  // sum_t w_t rho_t over the state terms, in the terms' order (0 unless splits()).
  double state_part(const FilterStep& step, const AnyTransition& motion) const;
  // This spec with its state terms' weights set to 0 (a copy of it unless splits()).
  RewardSpec simplified_part() const;

 private:
  double term_reward(Kind k, const FilterStep& step, const AnyTransition& motion) const;
  // kWeighted's sum; `entropy` (non-null): H of the step, computed already.
  double weighted_sum(const FilterStep& step, const AnyTransition& motion, const double* entropy) const;
};

// scenario.reward's names; "custom" is set from code (RewardSpec::custom_reward), not in a config.
inline constexpr NameTable<RewardSpec::Kind, 5> kRewardKindNames{{{RewardSpec::Kind::kEntropy, "entropy"},
                                                                  {RewardSpec::Kind::kMeanState, "mean_state"},
                                                                  {RewardSpec::Kind::kGoalDistance, "goal_distance"},
                                                                  {RewardSpec::Kind::kCustom, "custom"},
                                                                  {RewardSpec::Kind::kWeighted, "weighted"}}};
inline std::string to_string(RewardSpec::Kind k) { return std::string(name_of(kRewardKindNames, k)); }

struct Problem {
  AnyTransition transition;
  AnyObservation observation;
  AnyPrior prior;
  RewardSpec reward;
  ParticleFilterParams filter;
  std::string name = "problem";

  // Throws Error if the models' dimensions disagree or the reward is unusable.
  void validate() const;
};

}  // namespace ploss
