// decision.guarantee = "objective": a guarantee on each candidate's N-particle objective
//   J_k = (1/P) sum_i g^N_{k,i}   (the N evaluation's objective on the decision's P histories)
// with the simplification's bias removed by two-level Monte Carlo over the particle count (Giles):
//   J_k = mean_P(X_k) + mean_P(Y_k),  X_{k,i} = the mean of the m simplified returns at n,
//                                     Y_{k,i} = g^N_{k,i} - X_{k,i} (the bias and noise of n);
// mean_P(X_k) is computed exactly (every history at n, cheap); mean_P(Y_k) is estimated from a
// simple random sample S of the histories evaluated with N particles. The candidates are paired
// on S (the coupled trees give common random numbers), and a one-sided interval is put on each
// paired difference J_k - J_c against the best estimate c. Derivation and assumptions:
// docs/DECISIONS.md "decision.guarantee = objective".
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numeric>

#include "decision_run.hpp"
#include "ploss/bounds/return_bounds.hpp"
#include "ploss/rng/stream.hpp"

namespace ploss::detail {

namespace {

// The order in which histories get N particles: a uniform permutation from a keyed stream, so the
// first s of it are a simple random sample of size s, for every s, and rounds are nested.
std::vector<int> history_order(const DecisionParams& p) {
  const int P = static_cast<int>(beliefs_at_depth(p.tree, p.tree.horizon));
  std::vector<int> order(ix(P));
  std::iota(order.begin(), order.end(), 0);
  rng::Stream s(p.seed, rng::Purpose::kDecision, {0});
  for (int i = P - 1; i > 0; --i) std::swap(order[ix(i)], order[ix(static_cast<long long>(s.below(ix(i) + 1)))]);
  return order;
}

// Round r's sample size: s_0 doubled r times (fixed in advance, so each round's interval holds at
// its own risk whatever the data; only which rounds are looked at depends on the data).
int round_size(int first, int r, int P) {
  long long s = first;
  for (int j = 0; j < r && s < P; ++j) s *= 2;
  return static_cast<int>(std::min<long long>(s, P));
}
int first_size(const DecisionParams& p, int P) {
  return p.objective_histories > 0 ? std::min(p.objective_histories, P) : std::min(P, std::max(30, P / 10));
}
// Round r's share of the risk: risk / 2^(r+1), so the shares of all rounds sum to at most risk.
double round_risk(double risk, int r) { return std::ldexp(risk, -(r + 1)); }

// The one-sided upper quantile of Student's t with nu degrees of freedom (Cornish-Fisher in the
// normal quantile z; at nu >= 10 within 1e-3 of the exact value, and larger than z).
double t_upper_quantile(double q, double nu) {
  const double z = normal_upper_quantile(q);
  const double z3 = z * z * z, z5 = z3 * z * z;
  return z + (z3 + z) / (4 * nu) + (5 * z5 + 16 * z3 + 3 * z) / (96 * nu * nu);
}

double mean_of(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

// The paired comparison of candidate k against c on sample S: est = J_k - J_c estimated, se its
// standard error under simple random sampling without replacement (finite population correction).
struct Paired {
  double est = 0, sd = 0;
};

int base_replicates(const DecisionParams& p) {
  return p.objective_replicates > 0 ? p.objective_replicates : std::min(p.repetitions, 8);
}

// Whether the base level can pay: its work per belief, m' (kFilterWork n + reward(n)), against
// the N rewards it saves, (1 - s_0 / P) reward(N), in the code's work units (DecideRun), so the
// answer is known before the trees are built and is the same on every machine.
bool base_level_pays(const Problem& problem, const DecisionParams& p) {
  const int P = static_cast<int>(beliefs_at_depth(p.tree, p.tree.horizon));
  const auto reward = [&](double n) {
    return problem.reward.kind == RewardSpec::Kind::kEntropy ? n * n : DecideRun::kCheapRewardWork * n;
  };
  const double n = p.levels[0];
  const double cost = base_replicates(p) * (DecideRun::kFilterWork * n + reward(n));
  const double saved = (1.0 - static_cast<double>(first_size(p, P)) / P) * reward(p.particles);
  return cost < saved;
}

}  // namespace

std::vector<int> objective_first_histories(const Problem& problem, const DecisionParams& params) {
  const int P = static_cast<int>(beliefs_at_depth(params.tree, params.tree.horizon));
  auto order = history_order(params);
  // Where the base level cannot pay, every history gets N particles while the trees are built.
  if (base_level_pays(problem, params)) order.resize(ix(first_size(params, P)));
  return order;
}

void decide_objective(DecideRun& run) {
  const DecisionParams& params = run.params;
  Decision& out = run.out;
  const int K = run.K(), P = run.P(), m = run.pass.params().repetitions, lv = 0, n = params.levels[0];
  // Cost-aware: when the base level would cost more than the N rewards it saves (a cheap reward,
  // or n close to N), there is nothing to gain: every history got N particles while the trees
  // were built (objective_first_histories), and the decision is the N evaluation's.
  if (!base_level_pays(run.problem, params)) {
    LevelDecision skip;
    skip.stage = fmt::format("n = {} on all {} histories: skipped, it would cost more than the N rewards it saves", n, P);
    skip.n = n;
    skip.skipped = true;
    skip.predicted_time_s = run.predicted_level_s(n, m);
    out.levels.push_back(skip);
    run.fall_back_to_N(fmt::format("the simplification cannot pay here (n = {} costs more than the N rewards)", n));
    return;
  }
  const int s0 = first_size(params, P);
  // X: the mean of level n's m simplified returns per history (the base level, every history).
  const auto& base = run.stage(fmt::format("level {} means", lv), [&] {
    const LevelReplicates reps = run.pass.replicates(run.forest, run.root, run.products, lv, run.ctx);
    std::vector<double> v(ix(K) * ix(P));
    for (int k = 0; k < K; ++k)
      for (int i = 0; i < P; ++i) {
        const double* r = reps.returns[ix(k)].data() + ix(i) * ix(m);
        v[ix(k) * ix(P) + ix(i)] = std::accumulate(r, r + m, 0.0) / m;
      }
    return v;
  });
  auto X = [&](int k, int i) { return base.values[ix(k) * ix(P) + ix(i)]; };
  std::vector<double> mean_x(ix(K), 0.0);
  for (int k = 0; k < K; ++k) {
    for (int i = 0; i < P; ++i) mean_x[ix(k)] += X(k, i);
    mean_x[ix(k)] /= P;
  }
  {
    LevelDecision d;
    d.stage = fmt::format("n = {} on all {} histories (the base level)", n, P);
    d.n = n;
    d.objective = mean_x;
    d.chosen = static_cast<int>(std::max_element(mean_x.begin(), mean_x.end()) - mean_x.begin());
    d.time_s = base.seconds + run.products.time_simplified_s[ix(lv)] + run.products.time_bounds_s[ix(lv)];
    d.predicted_time_s = run.predicted_level_s(n, m);
    for (int k = 0; k < K; ++k) d.in_play.push_back(k);
    out.levels.push_back(d);
  }

  const auto order = history_order(params);
  int rounds = 0;
  while (round_size(s0, rounds, P) < P) ++rounds;  // round `rounds` has every history
  double first_round_original_s = run.original_time_s;  // computed while the trees were built
  for (int r = 0; r <= rounds; ++r) {
    const int S = round_size(s0, r, P);
    if (S == P) break;  // every history with N: the N evaluation itself (below)
    const auto t0 = DecideClock::now();
    const std::vector<int> sample(order.begin(), order.begin() + S);
    run.original_rewards(sample);
    const double q = round_risk(params.risk, r) / (K - 1);  // Bonferroni over the K - 1 comparisons
    const double t = t_upper_quantile(q, S - 1);
    const double fpc = std::sqrt(std::max(0.0, 1.0 / S - 1.0 / P));
    // Y on the sample, and the multilevel estimates of J.
    std::vector<std::vector<double>> Y(ix(K), std::vector<double>(ix(S)));
    LevelDecision d;
    d.objective.assign(ix(K), 0.0);
    d.lower = d.upper = d.objective;
    for (int k = 0; k < K; ++k) {
      for (int s = 0; s < S; ++s) {
        const int i = sample[ix(s)];
        Y[ix(k)][ix(s)] = run.original_return(k, i) - X(k, i);
      }
      d.objective[ix(k)] = mean_x[ix(k)] + mean_of(Y[ix(k)]);
    }
    const int c = static_cast<int>(std::max_element(d.objective.begin(), d.objective.end()) - d.objective.begin());
    d.chosen = c;
    d.n = n;
    d.pbloss_tdf.assign(ix(K), 0.0);
    d.beta.assign(ix(K), 0.0);
    bool certified = true;
    double needed = S;  // the sample size the widest comparison would need at this round's t
    d.in_play.push_back(c);
    for (int k = 0; k < K; ++k) {
      // Each candidate's own interval (for the plot): mean_x + mean_S(Y) +- t sd(Y) fpc.
      double ss = 0;
      const double my = mean_of(Y[ix(k)]);
      for (double y : Y[ix(k)]) ss += (y - my) * (y - my);
      const double sdk = std::sqrt(ss / (S - 1));
      d.lower[ix(k)] = d.objective[ix(k)] - t * sdk * fpc;
      d.upper[ix(k)] = d.objective[ix(k)] + t * sdk * fpc;
      if (k == c) continue;
      // The paired difference J_k - J_c: exact base part plus the sampled correction.
      std::vector<double> diff(ix(S));
      for (int s = 0; s < S; ++s) diff[ix(s)] = Y[ix(k)][ix(s)] - Y[ix(c)][ix(s)];
      const double md = mean_of(diff);
      double sd2 = 0;
      for (double v : diff) sd2 += (v - md) * (v - md);
      const double sd = std::sqrt(sd2 / (S - 1));
      const double est = mean_x[ix(k)] - mean_x[ix(c)] + md;
      const double ucb = est + t * sd * fpc;
      d.beta[ix(k)] = q;
      d.beta_union += q;
      if (ucb > params.delta) certified = false;
      if (ucb > 0) d.in_play.push_back(k);  // could still be the better one
      // The size at which this comparison's interval would meet Delta (est and sd as measured).
      const double a = sd > 0 ? (params.delta - est) / (t * sd) : 1e300;
      needed = std::max(needed, a > 0 ? 1.0 / (a * a + 1.0 / P) : static_cast<double>(P));
    }
    std::sort(d.in_play.begin(), d.in_play.end());
    d.accepted = certified;
    d.stage = fmt::format("N = {} on {} of {} histories (round {})", params.particles, S, P, r);
    d.time_s = seconds_since(t0) + (r == 0 ? first_round_original_s : 0.0);
    out.levels.push_back(d);
    run.ctx.report("objective rounds", r + 1, rounds + 1);
    if (certified) {
      out.guaranteed = true;
      out.chosen = c;
      out.n = n;
      out.objectives = d.objective;
      out.beta = d.beta;
      out.beta_union = d.beta_union;
      out.statement = fmt::format(
          "the chosen plan '{}' has an N-particle objective J^N within Delta = {} of the best candidate's on these {} "
          "histories, with probability at least 1 - {:.4g} >= 1 - risk = {} (n = {} on every history, N = {} on {} of "
          "them, CLT on the paired corrections)",
          out.names[ix(c)], params.delta, P, d.beta_union, 1 - params.risk, n, params.particles, S);
      return;
    }
    // Jump to the first round whose size would do, as measured; if that is every history, stop.
    int next = r + 1;
    while (next < rounds && round_size(s0, next, P) < needed) ++next;
    for (int j = r + 1; j < next; ++j) {
      LevelDecision skip;
      skip.stage = fmt::format("N on {} of {} histories (round {}): skipped, too few for the measured variance",
                               round_size(s0, j, P), P, j);
      skip.n = n;
      skip.skipped = true;
      out.levels.push_back(skip);
    }
    r = next - 1;
  }
  run.fall_back_to_N(fmt::format("the multilevel estimate did not certify Delta = {} at risk = {} before every history "
                                 "needed N particles",
                                 params.delta, params.risk));
}

}  // namespace ploss::detail
