#pragma once
// Internal: what a level of the ladder and what the rest of the N evaluation cost, predicted from
// unit costs measured in this run (paper, elimination; docs/DECISIONS.md, "decision.guarantee =
// paper (cost-aware) and elimination").
//
// A level n of operator (a) runs, per candidate and history, m n-particle filters along the L
// steps of the history and a reward at each: the filter part ~ m L n, the reward's kernel part
// ~ m L n^2 (the particle entropy is a double sum over the particles): per candidate,
// t(n) = A n + B n^2. Before any level, A from the trees' N-particle filter steps (per particle)
// and B from one N-particle reward (DecideRun::unit_original_s()) / N^2; then learnt from the
// levels measured (LevelCostModel::learn).
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "decision_run.hpp"

namespace ploss::detail {

struct LevelCostModel {
  // Per candidate: t(n) = A n + B n^2 (the filter part and the kernel part of a level).
  double A = 0, B = 0;
  double unit_filter_s = 0, unit_kernel_s = 0;  // the unit costs' split, for one level measured
  std::vector<std::pair<int, double>> measured;  // (n, seconds per candidate) of the levels run

  explicit LevelCostModel(const DecideRun& run) {
    const int N = run.params.particles, m = run.params.repetitions, L = run.params.tree.horizon;
    long long beliefs = 0;
    for (int l = 1; l <= L; ++l) beliefs += beliefs_at_depth(run.params.tree, l);
    // Simplified beliefs of one level, per candidate.
    const double per = static_cast<double>(run.P()) * m * L;
    // Filter: the trees' N-particle steps per particle; kernel: one N-particle reward / N^2.
    const double steps = static_cast<double>(run.K()) * static_cast<double>(beliefs);
    unit_filter_s = steps > 0 ? per * run.out.time_tree_s / (steps * N) : 0.0;
    unit_kernel_s = per * run.unit_original_s() / (static_cast<double>(N) * N);
    A = unit_filter_s;
    B = unit_kernel_s;
  }
  // The predicted seconds of level n on `candidates` candidates.
  double predict(int n, int candidates) const {
    return candidates * (A * n + B * static_cast<double>(n) * n);
  }
  // Learns from a level measured. Two levels or more: A and B through the last two (when both
  // come out >= 0); one: its time split between the parts as the unit costs split it (so the
  // prediction scales between linearly and quadratically in n, whatever the units' errors).
  void learn(int n, int candidates, double seconds) {
    measured.emplace_back(n, seconds / std::max(1, candidates));
    const auto [n2, t2] = measured.back();
    if (measured.size() >= 2) {
      const auto [n1, t1] = measured[measured.size() - 2];
      const double a = static_cast<double>(n1), b = static_cast<double>(n2);
      const double det = a * b * b - b * a * a;
      const double Bf = (a * t2 - b * t1) / det, Af = (t1 - Bf * a * a) / a;
      if (det != 0 && Af >= 0 && Bf >= 0) {
        A = Af;
        B = Bf;
        return;
      }
    }
    const double f = unit_filter_s * n2, k = unit_kernel_s * static_cast<double>(n2) * n2;
    const double w = f + k > 0 ? k / (f + k) : 0.0;
    A = (1 - w) * t2 / n2;
    B = w * t2 / (static_cast<double>(n2) * n2);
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
