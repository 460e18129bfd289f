#pragma once
// ForestSetup: the settings that `ploss run` (CharacterizationParams) and `ploss decide`
// (DecisionParams) share, as one base struct of both, and the steps both take from it before
// their own work: the parameters of the forest pass, the root belief and the execution context.
// Each of those steps is written once here, so that the two commands cannot drift apart (the
// same seed gives the same root belief and the same trees in both).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ploss/belief/particle_belief.hpp"
#include "ploss/bounds/return_bounds.hpp"
#include "ploss/core/distributed.hpp"
#include "ploss/core/execution.hpp"
#include "ploss/engine/forest_pass.hpp"
#include "ploss/problem/problem.hpp"
#include "ploss/simplify/simplification.hpp"
#include "ploss/tree/belief_tree.hpp"

namespace ploss {

// The shared settings. Invariants (checked by the derived structs' validate functions, each
// error naming the config key): particles >= 2, tree and bounds valid. threads changes no result:
// every draw is keyed, so the same seed gives the same bits on any thread count.
struct ForestSetup {
  std::uint64_t seed = 1;  // run.seed: every stream of the run is keyed by it
  int particles = 1500;    // belief.particles (N) >= 2
  TreeParams tree;         // tree.*
  BoundParams bounds;      // bounds.*
  int threads = 0;         // run.threads; <= 0: OpenMP's default
};

// The forest pass of a run with this setup and these simplification levels (in the order the
// run uses them), replicates and operator. The pass's decide-only knobs keep their defaults
// (every original reward, no per-belief bounds); a rule changes them on the result.
ForestPassParams forest_pass_params(const ForestSetup& setup, const SimplificationParams& simplification);

// The root belief b_0 of a run: N = setup.particles draws from the problem's prior on the stream
// (setup.seed, kPrior). Both commands draw it here; a caller that holds its own root belief
// passes that instead to what takes one.
ParticleBelief draw_root_belief(const Problem& problem, const ForestSetup& setup);

// The context a run's stages run on: the caller's ranks, cancel flag and progress; the caller's
// threads, or setup.threads where the caller names none; the caller's load balance, or `balance`
// where it has none; and `work` (this rank's share of the run's work) as its account.
ExecutionContext forest_context(const ExecutionContext& caller, const ForestSetup& setup, LoadBalance& balance,
                                WorkStats& work);

}  // namespace ploss
