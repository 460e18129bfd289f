#pragma once
// Internal: the stages of a decision as types. A stage is the unit of a checkpoint (decision_run.hpp,
// DecideRun::stage): its key names what it computed, its values are one of the payloads below,
// flattened to doubles in the layout given with each. The key's text is what a checkpoint stores;
// StageKey::parse reads it back and refuses anything it would not write itself, and value_count
// tells how many values a stage of that key holds, so that a checkpoint's stage is checked before
// a rule indexes it.
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ploss/engine/forest_pass.hpp"
#include "ploss/experiment/decision.hpp"

namespace ploss::detail {

// The sizes a key's indexes must fit (the call's K candidates and P histories and its parameters).
struct StageShape {
  const DecisionParams& params;
  int K = 0, P = 0;
};

struct StageKey {
  enum class Kind {
    kLevel,       // "level l" or "level l of p q ...": level l's samples (LevelSamplesPayload)
    kLevelMeans,  // "level l means": the mean of level l's m replicates (LevelMeansPayload)
    kOriginal,    // "original i j ..." or "original i j ... of p q ...": N rewards (OriginalRewardsPayload)
    kExactRound,  // "exact round 0 n = n0" (ExactFirstRoundPayload), "exact round r n = n p:b ..." (ExactRoundPayload)
  };
  Kind kind = Kind::kLevel;
  int level = 0;                  // kLevel, kLevelMeans: the index into decision.levels
  std::vector<int> histories;     // kOriginal: ascending
  std::vector<int> trees;         // kLevel, kOriginal: the candidates computed, ascending (empty: all K)
  int round = 0, n = 0;           // kExactRound
  std::vector<std::pair<int, long long>> beliefs;  // kExactRound, round >= 1: (tree, node), ascending

  static StageKey of_level(int level, std::vector<int> trees = {});
  static StageKey of_level_means(int level);
  static StageKey of_original(std::vector<int> histories, std::vector<int> trees = {});
  static StageKey of_exact_round(int round, int n, std::vector<std::pair<int, long long>> beliefs = {});

  // Throws Error("checkpoint: damaged (...)") unless `name` is a key of one of the kinds above,
  // written as to_string writes it, with indexes in range for `shape`.
  static StageKey parse(std::string_view name, const StageShape& shape);
  // The number of values a stage of this key holds.
  long long value_count(const StageShape& shape) const;
  // In words, for the progress line ("level 1" -> "n = 50", "original 3 7" -> "N = 1500 on 2 histories").
  std::string label(const DecisionParams& params) const;

  friend bool operator==(const StageKey&, const StageKey&) = default;
};

std::string to_string(const StageKey& key);

// kLevel: g_simpl, then lower, then upper, each [k][i] for every candidate (those not computed: zeros).
struct LevelSamplesPayload {
  static std::vector<double> encode(const HistorySamples& hs);
  static LevelSamples decode(const std::vector<double>& v, int K, int P);
};

// kLevelMeans: [k * P + i], the mean of the m simplified returns of history i of candidate k.
struct LevelMeansPayload {
  std::vector<double> values;
  int P = 0;
  double at(int k, int i) const { return values[static_cast<std::size_t>(k) * static_cast<std::size_t>(P) +
                                                static_cast<std::size_t>(i)]; }
};

// kOriginal: the N rewards of the beliefs on the key's histories (the root aside), per tree named
// (all K without " of"), per node in index order; then the pass's seconds.
struct OriginalRewardsPayload {
  std::vector<double> rewards;
  double time_original_s = 0;
  double time_tree_s = 0;  // the pass's filter steps (held for the record; no rule reads it)
  std::vector<double> encode() const;
  static OriginalRewardsPayload decode(const std::vector<double>& v);
};

// kExactRound, round 0: the belief bounds of the build, lo[p][node] then hi[p][node] per tree;
// then the seconds of the bounds and of the N rewards computed with them.
struct ExactFirstRoundPayload {
  std::vector<std::vector<double>> lo, hi;
  double time_belief_bounds_s = 0, time_original_s = 0;
  std::vector<double> encode() const;
  static ExactFirstRoundPayload decode(const std::vector<double>& v, int K, long long nodes);
};

// kExactRound, round >= 1: lo and hi of each belief of the key, in its order; then the pass's
// seconds.
struct ExactRoundPayload {
  std::vector<double> lo, hi;
  double time_belief_bounds_s = 0, time_original_s = 0;
  double time_tree_s = 0;  // the pass's filter steps (held for the record; no rule reads it)
  std::vector<double> encode() const;
  static ExactRoundPayload decode(const std::vector<double>& v);
};

}  // namespace ploss::detail
