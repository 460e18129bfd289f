// The steps `ploss run` and `ploss decide` take from their shared settings (forest_setup.hpp).
#include "ploss/experiment/forest_setup.hpp"

#include "ploss/rng/stream.hpp"

namespace ploss {

ForestPassParams forest_pass_params(const ForestSetup& setup, const SimplificationParams& simplification) {
  ForestPassParams fp;
  fp.seed = setup.seed;
  fp.particles = setup.particles;
  fp.tree = setup.tree;
  fp.levels = simplification.n;
  fp.repetitions = simplification.repetitions;
  fp.op = simplification.op;
  fp.bounds = setup.bounds;
  return fp;
}

ParticleBelief draw_root_belief(const Problem& problem, const ForestSetup& setup) {
  rng::Stream prior_stream(setup.seed, rng::Purpose::kPrior);
  return ParticleBelief::sample(problem.prior, setup.particles, prior_stream);
}

ExecutionContext forest_context(const ExecutionContext& caller, const ForestSetup& setup, LoadBalance& balance,
                                WorkStats& work) {
  ExecutionContext ctx = caller;
  if (ctx.threads <= 0) ctx.threads = setup.threads;
  if (!ctx.balance) ctx.balance = &balance;
  ctx.work = &work;
  return ctx;
}

}  // namespace ploss
