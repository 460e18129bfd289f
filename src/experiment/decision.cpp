#include "ploss/experiment/decision.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>

#include "ploss/core/error.hpp"
#include "ploss/engine/forest_pass.hpp"

namespace ploss {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
std::size_t ix(long long v) { return static_cast<std::size_t>(v); }

}  // namespace

double project(std::span<const double> returns, Projection phi, double cvar_level) {
  detail::require(!returns.empty(), "project", "no returns");
  if (phi == Projection::kExpectation) {
    double s = 0;
    for (double v : returns) s += v;
    return s / static_cast<double>(returns.size());
  }
  detail::require(cvar_level > 0 && cvar_level <= 1, "decision.cvar_level",
                  fmt::format("must be in (0, 1], got {}", cvar_level));
  std::vector<double> v(returns.begin(), returns.end());
  const auto k = static_cast<std::size_t>(std::ceil(cvar_level * static_cast<double>(v.size()) - 1e-9));
  const std::size_t kk = std::max<std::size_t>(1, std::min(k, v.size()));
  std::partial_sort(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(kk), v.end());
  double s = 0;
  for (std::size_t i = 0; i < kk; ++i) s += v[i];
  return s / static_cast<double>(kk);
}

LevelDecision decide_level(const LevelSamples& s, Projection phi, double cvar_level, double delta, double risk,
                           double alpha) {
  const std::size_t K = s.g_simpl.size();
  detail::require(K >= 2 && s.lower.size() == K && s.upper.size() == K, "decide_level", "needs >= 2 candidates");
  const std::size_t P = s.g_simpl[0].size();
  for (std::size_t k = 0; k < K; ++k)
    detail::require(s.g_simpl[k].size() == P && s.lower[k].size() == P && s.upper[k].size() == P && P > 0,
                    "decide_level", "every candidate needs the same number of histories");
  LevelDecision d;
  d.objective.resize(K);
  for (std::size_t k = 0; k < K; ++k) d.objective[k] = project(s.g_simpl[k], phi, cvar_level);
  d.chosen = static_cast<int>(std::max_element(d.objective.begin(), d.objective.end()) - d.objective.begin());
  const std::size_t c = ix(d.chosen);
  d.pbloss_tdf.assign(K, 0.0);
  d.beta.assign(K, 0.0);
  std::vector<double> lb(P);
  for (std::size_t k = 0; k < K; ++k) {
    if (k == c) continue;
    for (std::size_t i = 0; i < P; ++i)
      lb[i] = pbloss_value(s.g_simpl[c][i], s.lower[c][i], s.upper[c][i], s.g_simpl[k][i], s.lower[k][i], s.upper[k][i]);
    d.pbloss_tdf[k] = tail_fraction(lb, delta);
    d.beta[k] = beta_bound(d.pbloss_tdf[k], alpha);
    d.beta_union += d.beta[k];
  }
  d.accepted = d.beta_union <= risk;
  return d;
}

void DecisionParams::validate_params() const {
  detail::require(particles >= 2, "belief.particles", fmt::format("must be >= 2, got {}", particles));
  tree.validate();
  detail::require(!levels.empty(), "decision.levels", "needs at least one level");
  for (std::size_t k = 0; k < levels.size(); ++k) {
    detail::require(levels[k] >= 2 && levels[k] <= particles, "decision.levels",
                    fmt::format("entry {} is {}; each n must be in [2, N = {}]", k, levels[k], particles));
    detail::require(k == 0 || levels[k] > levels[k - 1], "decision.levels", "must be strictly increasing (cheapest first)");
  }
  detail::require(repetitions >= 2, "simplification.repetitions", fmt::format("must be >= 2, got {}", repetitions));
  bounds.validate();
  detail::require(cvar_level > 0 && cvar_level <= 1, "decision.cvar_level", fmt::format("must be in (0, 1], got {}", cvar_level));
  detail::require(std::isfinite(delta) && delta >= 0, "decision.delta", fmt::format("must be finite and >= 0, got {}", delta));
  detail::require(risk > 0 && risk < 1, "decision.risk", fmt::format("must be in (0, 1), got {}", risk));
}

namespace {

ForestPassParams pass_params(const DecisionParams& p) {
  ForestPassParams fp;
  fp.seed = p.seed;
  fp.particles = p.particles;
  fp.tree = p.tree;
  fp.levels = p.levels;
  fp.repetitions = p.repetitions;
  fp.op = p.op;
  fp.bounds = p.bounds;
  fp.originals = p.validate;  // the original rewards are needed offline only
  return fp;
}

int argmax(const std::vector<double>& v) {
  return static_cast<int>(std::max_element(v.begin(), v.end()) - v.begin());
}

std::vector<double> project_all(const std::vector<std::vector<double>>& g, const DecisionParams& params) {
  std::vector<double> o(g.size());
  for (std::size_t k = 0; k < g.size(); ++k) o[k] = project(g[k], params.projection, params.cvar_level);
  return o;
}

// The decision rule over the levels, cheapest first, on the trees built once: returns the
// samples of the accepted level (empty when none was).
LevelSamples try_levels(const ForestPass& pass, std::span<const BeliefTree> forest, const ParticleBelief& root,
                        const ForestProducts& products, const DecisionParams& params, const ExecutionContext& ctx,
                        Decision& out) {
  const double alpha = params.bounds.effective_alpha();
  const int NL = pass.level_count();
  for (int lv = 0; lv < NL; ++lv) {
    const auto t0 = Clock::now();
    const LevelReplicates reps = pass.replicates(forest, root, products, lv, ctx);
    HistorySamples hs = pass.samples(forest, products, reps, lv);
    LevelSamples ls{std::move(hs.g_simpl), std::move(hs.lower), std::move(hs.upper)};
    LevelDecision d = decide_level(ls, params.projection, params.cvar_level, params.delta, params.risk, alpha);
    d.n = params.levels[ix(lv)];
    d.time_s = products.time_simplified_s[ix(lv)] + products.time_bounds_s[ix(lv)] + seconds_since(t0);
    out.levels.push_back(d);
    ctx.report("levels", lv + 1, NL);
    if (d.accepted) {
      out.guaranteed = true;
      out.chosen = d.chosen;
      out.n = d.n;
      out.objectives = d.objective;
      out.beta = d.beta;
      out.beta_union = d.beta_union;
      return ls;
    }
  }
  return {};
}

// The original returns g[k][i] (N particles): from the trees when the pass computed the original
// rewards, else from a second pass that computes only them (the same trees, bit for bit).
std::vector<std::vector<double>> original_returns(const Problem& problem, const std::vector<Policy>& candidates,
                                                  const ParticleBelief& root, const DecisionParams& params,
                                                  const ExecutionContext& ctx, std::vector<BeliefTree>& forest,
                                                  bool& have_original, double& time_original) {
  if (!have_original) {
    ForestPassParams fp = pass_params(params);
    fp.originals = true;
    fp.op = SimplificationOperator::kA;  // no (b) replicates
    fp.bounds.kind = BoundKind::kClt;    // no per-step bounds
    ForestProducts p;
    forest = ForestPass(problem, std::move(fp)).build(candidates, root, ctx, p);
    time_original += p.time_original_s;
    have_original = true;
  }
  std::vector<std::vector<double>> g(forest.size(), std::vector<double>(ix(forest[0].leaf_count())));
  for (std::size_t p = 0; p < forest.size(); ++p)
    for (std::size_t i = 0; i < g[p].size(); ++i) g[p][i] = forest[p].original_return(static_cast<int>(i));
  return g;
}

// --validate (offline): the original objectives, and how often the chosen plan actually lost
// more than Delta against some alternative at the accepted level.
void validate_decision(const std::vector<std::vector<double>>& g, const LevelSamples& accepted,
                       const DecisionParams& params, Decision& out) {
  out.validated = true;
  out.original_objectives = project_all(g, params);
  out.original_best = argmax(out.original_objectives);
  if (out.guaranteed) {
    const std::size_t c = ix(out.chosen), K = g.size(), P = g[0].size();
    int exceed = 0;
    for (std::size_t i = 0; i < P; ++i) {
      double worst = 0;
      for (std::size_t k = 0; k < K; ++k) {
        if (k == c) continue;
        worst = std::max(worst, ploss_value(g[c][i], g[k][i], accepted.g_simpl[c][i], accepted.g_simpl[k][i]));
      }
      exceed += worst > params.delta;
    }
    out.actual_loss_tdf_union = static_cast<double>(exceed) / static_cast<double>(P);
  }
  out.speedup = out.time_decision_s > 0 ? out.time_full_estimate_s / out.time_decision_s : 0.0;
}

}  // namespace

Decision decide(const Problem& problem, const std::vector<Policy>& candidates, const DecisionParams& params,
                const ExecutionContext& context) {
  const auto t_start = Clock::now();
  params.validate_params();
  problem.validate();
  const int K = static_cast<int>(candidates.size());
  detail::require(K >= 2, "policy.candidates", fmt::format("needs at least 2 candidates, got {}", K));
  const ForestPass pass(problem, pass_params(params));

  Decision out;
  LoadBalance balance;  // the ranks' shares, learnt loop by loop
  ExecutionContext ctx = context;
  if (ctx.threads <= 0) ctx.threads = params.threads;
  if (!ctx.balance) ctx.balance = &balance;
  ctx.work = &out.work;
  out.delta = params.delta;
  out.risk = params.risk;
  for (const auto& c : candidates) out.names.push_back(c.name());

  rng::Stream prior_stream(params.seed, rng::Purpose::kPrior);
  const ParticleBelief root = ParticleBelief::sample(problem.prior, params.particles, prior_stream);
  ForestProducts products;
  auto forest = pass.build(candidates, root, ctx, products);
  out.time_tree_s = products.time_tree_s;
  double time_original = products.time_original_s;
  bool have_original = params.validate;

  const LevelSamples accepted = try_levels(pass, forest, root, products, params, ctx, out);
  out.tree_reuse_saved_s = out.time_tree_s * static_cast<double>(out.levels.size() > 0 ? out.levels.size() - 1 : 0);

  std::vector<std::vector<double>> g;
  if (!out.guaranteed) {
    // No level met the risk: decide with all N particles (no simplification, nothing to lose).
    g = original_returns(problem, candidates, root, params, ctx, forest, have_original, time_original);
    out.n = params.particles;
    out.objectives = project_all(g, params);
    out.chosen = argmax(out.objectives);
    out.beta.assign(ix(K), 0.0);
    out.beta_union = out.levels.empty() ? 0.0 : out.levels.back().beta_union;
  }
  out.time_decision_s = seconds_since(t_start) - (params.validate && out.guaranteed ? time_original : 0.0);
  if (params.validate || !out.guaranteed) {
    out.time_full_estimate_s = out.time_tree_s + time_original;
    out.time_full_measured = true;
  } else {
    long long total_nodes = 0;
    for (int l = 0; l <= params.tree.horizon; ++l) total_nodes += beliefs_at_depth(params.tree, l);
    out.time_full_estimate_s = out.time_tree_s + std::max(0.0, products.estimate_per_belief_s) *
                                                     static_cast<double>(K) * static_cast<double>(total_nodes - 1);
  }
  if (params.validate) {
    if (g.empty()) g = original_returns(problem, candidates, root, params, ctx, forest, have_original, time_original);
    validate_decision(g, accepted, params, out);
  }
  return out;
}

Decision decide(const Problem& problem, const std::vector<Policy>& candidates, const DecisionParams& params,
                const ProgressFn& progress, const std::atomic<bool>* cancel, const Communicator* comm) {
  ExecutionContext ctx;
  ctx.comm = comm;
  ctx.cancel = cancel;
  ctx.progress = progress;
  return decide(problem, candidates, params, ctx);
}

}  // namespace ploss
