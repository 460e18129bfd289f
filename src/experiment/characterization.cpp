#include "ploss/experiment/characterization.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>

#include "ploss/core/communicator.hpp"
#include "ploss/core/error.hpp"
#include "ploss/engine/forest_pass.hpp"
#include "core/release_memory.hpp"
#include "characterization_state.hpp"

namespace ploss {

void CharacterizationParams::validate() const {
  detail::require(particles >= 2, "belief.particles", fmt::format("must be >= 2, got {}", particles));
  tree.validate();
  simplification.validate(particles);
  bounds.validate();
  detail::require(std::isfinite(delta_step) && delta_step > 0, "characterization.delta_step",
                  fmt::format("must be finite and > 0, got {}", delta_step));
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

using detail::idx;

}  // namespace


CharacterizationRun::CharacterizationRun(Problem problem, Policy pi, Policy pi_prime, CharacterizationParams params) {
  params.validate();
  problem.validate();
  (void)check_bounds_fit(problem, params.bounds.kind);
  s_ = std::make_unique<State>(std::move(problem), std::move(pi), std::move(pi_prime), std::move(params));
  s_->root = draw_root_belief(s_->problem, s_->params);
  s_->done.assign(idx(s_->K()), 0);
  s_->levels.resize(idx(s_->K()));
  for (int k = 0; k < s_->K(); ++k) s_->levels[idx(k)].n = s_->params.simplification.n[idx(k)];
}

CharacterizationRun::~CharacterizationRun() = default;
CharacterizationRun::CharacterizationRun(CharacterizationRun&&) noexcept = default;
CharacterizationRun& CharacterizationRun::operator=(CharacterizationRun&&) noexcept = default;

void CharacterizationRun::set_progress(ProgressFn progress) { s_->progress = std::move(progress); }
void CharacterizationRun::set_cancel_flag(const std::atomic<bool>* flag) { s_->cancel = flag; }
void CharacterizationRun::set_tree_visitor(TreeLevelVisitor visitor) { s_->extra = std::move(visitor); }
void CharacterizationRun::set_communicator(const Communicator* comm) {
  s_->comm = comm ? comm : &serial_communicator();
}
const Communicator& CharacterizationRun::communicator() const { return *s_->comm; }
const WorkStats& CharacterizationRun::work() const { return s_->work; }
bool CharacterizationRun::trees_built() const { return s_->built; }
int CharacterizationRun::level_count() const { return s_->K(); }
bool CharacterizationRun::level_done(int k) const { return s_->done.at(idx(k)) != 0; }
const CharacterizationParams& CharacterizationRun::params() const { return s_->params; }
const ParticleBelief& CharacterizationRun::root() const { return s_->root; }
const std::array<BeliefTree, 2>& CharacterizationRun::trees() const {
  detail::require(s_->built, "CharacterizationRun::trees", "the trees are not built yet");
  return s_->trees;
}

bool CharacterizationRun::complete() const {
  if (!s_->built) return false;
  for (char d : s_->done)
    if (!d) return false;
  return true;
}

void CharacterizationRun::build_trees() {
  if (!s_->built) s_->build();
}

void CharacterizationRun::run_level(int k) {
  detail::require(k >= 0 && k < s_->K(), "CharacterizationRun::run_level", "level index out of range");
  build_trees();
  if (!s_->done[idx(k)]) s_->level(k);
}

void CharacterizationRun::run_all() {
  build_trees();
  for (int k = 0; k < s_->K(); ++k) run_level(k);
}

// The trees, the original returns and the per-belief work of (b) and of the probability-one
// bounds (the forest pass with K = 2). A cancelled stage leaves the run unchanged.
void CharacterizationRun::State::build() {
  ForestProducts out;
  auto forest = pass().build({pi, pi_prime}, root, context(), out, extra);
  // The build freed a level of FilterSteps (tens of MB at the paper's sizes) in small blocks that
  // the checkpoint payload and the simplified path cannot reuse: hand them back, so the peak is
  // the trees' alone (docs/PERFORMANCE.md, "Memory"). Not in the tree build itself: a planner that
  // builds trees at every step reuses those pages, and trimming them made it fault every page in
  // again at every step (about 4x the filter steps' own time in the loop at N = 1000).
  detail::release_free_memory();
  // Commit.
  std::move(forest.begin(), forest.end(), trees.begin());
  products = std::move(out);
  tree_counters = counters_of_trees();
  built = true;
}

// One simplification level: the m simplified returns per history, the bounds and the losses.
void CharacterizationRun::State::level(int k) {
  const ForestPass fp = pass();
  const LevelReplicates reps = fp.replicates(trees, root, products, k, context());
  const auto t_b = Clock::now();
  const HistorySamples hs = fp.samples(trees, products, reps, k);
  LevelResult lr;
  lr.n = params.simplification.n[idx(k)];
  lr.time_simplified_s = products.time_simplified_s[idx(k)] + reps.time_s;
  lr.simplified_counters = reps.counters;
  const int P = trees[0].leaf_count();
  lr.pairs.resize(idx(P));
  for (int i = 0; i < P; ++i) {
    PairSample& s = lr.pairs[idx(i)];
    s.g = trees[0].original_return(i);
    s.g_prime = trees[1].original_return(i);
    s.g_simpl = hs.g_simpl[0][idx(i)];
    s.g_simpl_prime = hs.g_simpl[1][idx(i)];
    s.se = hs.se[0][idx(i)];
    s.se_prime = hs.se[1][idx(i)];
    s.l = hs.lower[0][idx(i)];
    s.u = hs.upper[0][idx(i)];
    s.l_prime = hs.lower[1][idx(i)];
    s.u_prime = hs.upper[1][idx(i)];
    s.loss = ploss_value(s.g, s.g_prime, s.g_simpl, s.g_simpl_prime);
    s.loss_bound = pbloss_value(s.g_simpl, s.l, s.u, s.g_simpl_prime, s.l_prime, s.u_prime);
  }
  lr.time_bounds_s = time_bounds_tree(k) + seconds_since(t_b);
  finalize(lr);
  levels[idx(k)] = std::move(lr);
  done[idx(k)] = 1;
  if (progress) progress("characterization", k + 1, K());
}

// The statistics of a level, from its pairs (also after loading a checkpoint).
void CharacterizationRun::State::finalize(LevelResult& lr) const {
  const double alpha = params.bounds.effective_alpha();
  const auto column = [&](double PairSample::*field) {
    std::vector<double> v(lr.pairs.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = lr.pairs[i].*field;
    return v;
  };
  const auto L = column(&PairSample::loss), Lb = column(&PairSample::loss_bound);
  const auto gs = column(&PairSample::g_simpl), gsp = column(&PairSample::g_simpl_prime);
  const auto g = column(&PairSample::g), gp = column(&PairSample::g_prime);
  const auto l0 = column(&PairSample::l), u0 = column(&PairSample::u);
  const auto l1 = column(&PairSample::l_prime), u1 = column(&PairSample::u_prime);
  lr.tdf = tdf_curve(L, Lb, alpha, params.delta_step);
  lr.delta_star = delta_star(gs, gsp);
  auto at = [&](double delta, double& pl, double& pb, double& beta) {
    pl = tail_fraction(L, delta);
    pb = tail_fraction(Lb, delta);
    beta = beta_bound(pb, alpha);
  };
  at(0.5 * lr.delta_star, lr.ploss_tdf_half, lr.pbloss_tdf_half, lr.beta_half);
  at(lr.delta_star, lr.ploss_tdf_star, lr.pbloss_tdf_star, lr.beta_star);
  at(0.0, lr.ploss_tdf_zero, lr.pbloss_tdf_zero, lr.beta_zero);
  lr.coverage = coverage(g, l0, u0);
  lr.coverage_prime = coverage(gp, l1, u1);
  lr.bound_dominates = fraction_bound_dominates(L, Lb);
  const double N = params.particles, n = lr.n;
  lr.speedup_predicted = N * N / (n * n * m());
  lr.speedup_measured = lr.time_simplified_s > 0 ? products.time_original_s / lr.time_simplified_s : 0.0;
}

Characterization CharacterizationRun::result() const {
  Characterization c;
  c.alpha = s_->params.bounds.effective_alpha();
  if (s_->kind() == BoundKind::kClt) {
    c.z = s_->params.bounds.z_value();
    c.kappa = clt_kappa(s_->params.simplification.op);
  }
  c.pairs = s_->built ? s_->trees[0].leaf_count() : 0;
  c.time_tree_s = s_->products.time_tree_s;
  c.time_original_s = s_->products.time_original_s;
  c.tree_counters = s_->tree_counters;
  c.work = s_->work;
  c.time_total_s = c.time_tree_s + c.time_original_s;
  for (int k = 0; k < s_->K(); ++k) {
    if (!s_->done[idx(k)]) continue;
    c.levels.push_back(s_->levels[idx(k)]);
    c.time_total_s += c.levels.back().time_simplified_s + c.levels.back().time_bounds_s;
  }
  return c;
}

Characterization characterize(const Problem& problem, const Policy& pi, const Policy& pi_prime,
                              const CharacterizationParams& params, const ProgressFn& progress) {
  CharacterizationRun run(problem, pi, pi_prime, params);
  run.set_progress(progress);
  run.run_all();
  return run.result();
}

Characterization characterize(const Problem& problem, const Policy& pi, const Policy& pi_prime,
                              const CharacterizationParams& params, const ExecutionContext& ctx,
                              const CheckpointHooks& hooks, const TreeLevelVisitor& visit) {
  CharacterizationParams p = params;
  if (ctx.threads > 0) p.threads = ctx.threads;
  CharacterizationRun run(problem, pi, pi_prime, std::move(p));
  run.set_communicator(ctx.comm);
  run.set_cancel_flag(ctx.cancel);
  run.set_progress(ctx.progress);
  run.set_tree_visitor(visit);
  if (!hooks.resume.empty())  // every rank takes the same bytes, or none does
    agreed(run.communicator(), [&] { run.resume(hooks.resume, hooks.fingerprint); });
  // A checkpoint after every stage: the trees, then each level.
  auto stage_done = [&] {
    if (hooks.on_checkpoint) hooks.on_checkpoint([&] { return run.seal(hooks.fingerprint); });
  };
  if (!run.trees_built()) {
    run.build_trees();
    stage_done();
  }
  for (int k = 0; k < run.level_count(); ++k)
    if (!run.level_done(k)) {
      run.run_level(k);
      stage_done();
    }
  return run.result();
}

void check_checkpoint(std::string_view file, const Problem& problem, const Policy& pi, const Policy& pi_prime,
                      const CharacterizationParams& params, std::string_view fingerprint) {
  CharacterizationRun(problem, pi, pi_prime, params).resume(file, fingerprint);
}

}  // namespace ploss
