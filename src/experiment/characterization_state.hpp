#pragma once
// CharacterizationRun's state (internal, not installed): shared by the run's stages
// (characterization.cpp) and its checkpoint payload (characterization_checkpoint.cpp).
#include <array>
#include <atomic>
#include <cstddef>
#include <vector>

#include "ploss/engine/forest_pass.hpp"
#include "ploss/experiment/characterization.hpp"

namespace ploss {

namespace detail {
inline std::size_t idx(long long v) { return static_cast<std::size_t>(v); }
}  // namespace detail

struct CharacterizationRun::State {
  State(Problem pr, Policy a, Policy b, CharacterizationParams c)
      : problem(std::move(pr)), pi(std::move(a)), pi_prime(std::move(b)), params(std::move(c)) {}
  Problem problem;
  Policy pi, pi_prime;
  CharacterizationParams params;
  ProgressFn progress;
  const std::atomic<bool>* cancel = nullptr;
  TreeLevelVisitor extra;
  const Communicator* comm = &serial_communicator();
  WorkStats work;       // this rank's share of the distributed work, this process only
  LoadBalance balance;  // the ranks' shares, learnt stage by stage (not checkpointed)
  ParticleBelief root;

  // Stage "trees": the forest pass with K = 2.
  bool built = false;
  std::array<BeliefTree, 2> trees;
  ForestProducts products;
  FilterCounters tree_counters;

  // Stage "level k".
  std::vector<char> done;
  std::vector<LevelResult> levels;

  int m() const { return params.simplification.repetitions; }
  int K() const { return static_cast<int>(params.simplification.n.size()); }
  BoundKind kind() const { return params.bounds.kind; }
  // The bounds' time of level k in the tree stage (minmax: the shared pass, under every n).
  double time_bounds_tree(int k) const { return products.time_bounds_s[detail::idx(k)] + products.time_bounds_shared_s; }
  ForestPass pass() const { return ForestPass(problem, forest_pass_params(params, params.simplification)); }
  ExecutionContext context() {
    return forest_context(ExecutionContext{comm, 0, cancel, progress}, params, balance, work);
  }
  // The filter counters of both trees: the sum of their non-root nodes' reports.
  FilterCounters counters_of_trees() const {
    FilterCounters c;
    for (const auto& t : trees)
      for (const auto& node : t.nodes)
        if (node.depth > 0) c.add(node.report);
    return c;
  }
  void build();
  void level(int k);
  void finalize(LevelResult& lr) const;
};

}  // namespace ploss
