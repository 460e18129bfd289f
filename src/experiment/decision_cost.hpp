#pragma once
// Internal: what a level of the ladder and what the rest of the N evaluation cost (paper,
// elimination; docs/DECISIONS.md, "decision.guarantee = paper (cost-aware) and elimination").
//
// A level n of operator (a) runs, per candidate and history, m n-particle filters along the L
// steps of the history and a reward at each: the filter part ~ m L n, the reward's kernel part
// ~ m L n^2 for the entropy (a double sum over the particles). The choices are made in the code's
// work units (DecideRun::level_work), so that they do not depend on the clock.
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "decision_run.hpp"

namespace ploss::detail {

// Costs in the code's work units (DecideRun::kFilterWork, reward_work), never the clock: a rule
// that skips or stops by cost must make the same choice on every machine and load (the same seed,
// the same bytes). Seconds are reported beside them, for information only.
struct LevelCostModel {
  const DecideRun& run;
  std::vector<std::pair<int, double>> measured;  // (n, seconds per candidate) of the levels run

  explicit LevelCostModel(const DecideRun& r) : run(r) {}
  // The work of level n on `candidates` candidates (m n-particle filters and rewards per belief).
  double predict(int n, int candidates) const {
    return run.level_work(n, run.params.repetitions) * candidates / run.K();
  }
  // The same in seconds from this run's unit costs (reported as predicted_time_s).
  double seconds(int n, int candidates) const {
    return run.predicted_level_s(n, run.params.repetitions) * candidates / run.K();
  }
  // Records a level measured (for the record; the predictions stay the code's).
  void learn(int n, int candidates, double secs) { measured.emplace_back(n, secs / std::max(1, candidates)); }
};

// The work of the rest of the N evaluation of `trees` (empty: every candidate): for each belief
// whose N-particle reward is not known yet, its filter step again (the rebuild) and the reward.
inline double remaining_original_work(const DecideRun& run, const std::vector<int>& trees) {
  long long unknown = 0;
  for (int p = 0; p < run.K(); ++p) {
    if (!trees.empty() && std::find(trees.begin(), trees.end(), p) == trees.end()) continue;
    const auto& kp = run.known[ix(p)];
    for (std::size_t node = 1; node < kp.size(); ++node) unknown += kp[node] ? 0 : 1;
  }
  const double N = run.params.particles;
  return static_cast<double>(unknown) * (DecideRun::kFilterWork * N) + run.original_work(static_cast<double>(unknown));
}

}  // namespace ploss::detail
