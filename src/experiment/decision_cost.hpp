#pragma once
// Internal: what a level of the ladder and what the rest of the N evaluation cost, predicted from
// unit costs measured in this run (paper, elimination; docs/DECISIONS.md "cost-aware ladder").
//
// A level n of operator (a) runs, per candidate and history, m n-particle filters along the L
// steps of the history and a reward at each: the filter part ~ m L n, the reward's kernel part
// ~ m L n^2 (the particle entropy is a double sum over the particles). The kernel's unit is one
// N-particle reward (DecideRun::unit_original_s(), kernel ~ N^2), so one simplified reward costs
// about unit (n / N)^2; the filter's unit per particle is learnt from the last level measured
// (its time less the kernel part), and before any level from the trees (N-particle filter steps).
#include <algorithm>
#include <cmath>

#include "decision_run.hpp"

namespace ploss::detail {

struct LevelCostModel {
  double filter_per_particle_s = 0;  // one particle of one filter step (of one replicate)
  double reward_N_s = 0;             // one N-particle reward
  int N = 0, m = 0, L = 0, P = 0;

  explicit LevelCostModel(const DecideRun& run)
      : reward_N_s(run.unit_original_s()), N(run.params.particles), m(run.params.repetitions),
        L(run.params.tree.horizon), P(run.P()) {
    long long beliefs = 0;
    for (int l = 1; l <= L; ++l) beliefs += beliefs_at_depth(run.params.tree, l);
    const double steps = static_cast<double>(run.K()) * static_cast<double>(beliefs);
    filter_per_particle_s = steps > 0 ? run.out.time_tree_s / (steps * N) : 0.0;
  }
  // Simplified beliefs of one level for `candidates` candidates.
  double beliefs(int candidates) const { return static_cast<double>(candidates) * P * m * L; }
  double kernel_s(int n) const { return reward_N_s * (static_cast<double>(n) / N) * (static_cast<double>(n) / N); }
  // The predicted seconds of level n on `candidates` candidates.
  double predict(int n, int candidates) const { return beliefs(candidates) * (filter_per_particle_s * n + kernel_s(n)); }
  // Learns the filter's unit from a level measured: its time less the predicted kernel part.
  void learn(int n, int candidates, double measured_s) {
    const double per = measured_s / std::max(1.0, beliefs(candidates)) - kernel_s(n);
    filter_per_particle_s = std::max(0.0, per / n);
  }
};

// What the rest of the N evaluation of `trees` (empty: every candidate) costs: the forest rebuilt
// once (the filter steps) plus one N-particle reward per belief not known yet.
inline double remaining_original_s(const DecideRun& run, const std::vector<int>& trees) {
  long long unknown = 0;
  for (int p = 0; p < run.K(); ++p) {
    if (!trees.empty() && std::find(trees.begin(), trees.end(), p) == trees.end()) continue;
    const auto& kp = run.known[ix(p)];
    for (std::size_t node = 1; node < kp.size(); ++node) unknown += kp[node] ? 0 : 1;
  }
  if (unknown == 0) return 0.0;
  return run.out.time_tree_s + run.unit_original_s() * static_cast<double>(unknown);
}

}  // namespace ploss::detail
