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

#include "decision_rules.hpp"
#include "decision_run.hpp"
#include "ploss/bounds/return_bounds.hpp"
#include "ploss/core/error.hpp"
#include "ploss/rng/stream.hpp"

namespace ploss {

namespace detail {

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
// The sample size from which the rule takes the CLT for the paired corrections as given.
constexpr int kObjectiveCltHistories = 30;
int first_size(const DecisionParams& p, int P) {
  return p.objective_histories > 0 ? std::min(p.objective_histories, P)
                                   : std::min(P, std::max(kObjectiveCltHistories, P / 10));
}
// Round r's share of the risk: risk / 2^(r+1), so the shares of all rounds sum to at most risk.
double round_risk(double risk, int r) { return std::ldexp(risk, -(r + 1)); }
// The rounds whose sample is not every history (s_0 2^r < P): those that can certify.
int objective_rounds(int first, int P) {
  int rounds = 0;
  while (round_size(first, rounds, P) < P) ++rounds;
  return rounds;
}
// The risk the whole procedure spends, whichever rounds it looks at: sum_{r < R} risk / 2^(r+1)
// = risk (1 - 2^-R) <= risk (the level its statement promises).
double objective_level(double risk, int first, int P) {
  double spent = 0;
  for (int r = 0, R = objective_rounds(first, P); r < R; ++r) spent += round_risk(risk, r);
  return spent;
}

double mean_of(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

// The sample standard deviation sqrt(sum (v - mean)^2 / (S - 1)), S >= 2.
double sd_of(const std::vector<double>& v) {
  const double m = mean_of(v);
  double ss = 0;
  for (double x : v) ss += (x - m) * (x - m);
  return std::sqrt(ss / static_cast<double>(v.size() - 1));
}

// The sample skewness of v, adjusted for its size (Fisher's G1 = g1 sqrt(S (S - 1)) / (S - 2));
// 0 for S < 3 or no spread.
double skewness_of(const std::vector<double>& v) {
  const double S = static_cast<double>(v.size());
  if (S < 3) return 0.0;
  const double m = mean_of(v);
  double m2 = 0, m3 = 0;
  for (double x : v) {
    m2 += (x - m) * (x - m) / S;
    m3 += (x - m) * (x - m) * (x - m) / S;
  }
  if (!(m2 > 0)) return 0.0;
  return m3 / std::pow(m2, 1.5) * std::sqrt(S * (S - 1)) / (S - 2);
}

// Every value the same up to rounding (a spread within 1e-9 of their size): a sample that says
// nothing about its population's spread.
bool all_equal(const std::vector<double>& v) {
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *hi - *lo <= 1e-9 * (1.0 + std::max(std::fabs(*lo), std::fabs(*hi)));
}

int base_replicates(const DecisionParams& p) {
  return p.objective_replicates > 0 ? p.objective_replicates : std::min(p.repetitions, 8);
}

// Whether the base level can pay: its work per belief, m' (kFilterWork n + reward(n)), against
// the N rewards it saves, (1 - s_0 / P) reward(N), in the code's work units (DecideRun), so the
// answer is known before the trees are built and is the same on every machine.
bool base_level_pays(const Problem& problem, const DecisionParams& p) {
  const int P = static_cast<int>(beliefs_at_depth(p.tree, p.tree.horizon));
  const auto reward = [&](double n) {
    return problem.reward.has_entropy() ? n * n : DecideRun::kCheapRewardWork * n;
  };
  const double n = p.levels[0];
  const double cost = base_replicates(p) * (DecideRun::kFilterWork * n + reward(n));
  const double saved = (1.0 - static_cast<double>(first_size(p, P)) / P) * reward(p.particles);
  return cost < saved;
}

// The histories of the first round, evaluated with N particles while the trees are built.
std::vector<int> objective_first_histories(const Problem& problem, const DecisionParams& params) {
  const int P = static_cast<int>(beliefs_at_depth(params.tree, params.tree.horizon));
  auto order = history_order(params);
  // Where the base level cannot pay, every history gets N particles while the trees are built.
  if (base_level_pays(problem, params)) order.resize(ix(first_size(params, P)));
  return order;
}

void check_objective_fits(const Problem&, const DecisionParams& params, const std::string& allowed) {
  require(params.projection == Projection::kExpectation, "decision.guarantee",
          fmt::format("'objective' needs decision.projection = \"expectation\" (a CVaR is not a mean, so "
                      "multilevel Monte Carlo does not carry over); allowed values: {}", allowed));
}

// The trees' pass: one base level, the mean of its replicates and no bounds, and the first
// round's N rewards.
void plan_objective_pass(const Problem& problem, const DecisionParams& p, int K, ForestPassParams& fp) {
  fp.levels = {p.levels[0]};
  fp.repetitions = base_replicates(p);
  fp.bounds.kind = BoundKind::kClt;
  const std::vector<int> first = objective_first_histories(problem, p);
  fp.plan = first.empty() ? BeliefPlan::only_estimate_cost() : BeliefPlan::at_N_on_histories(p.tree, K, first);
}

// Every round failed but some candidates left as worse: the N evaluation of the ones in play
// alone. On the event G of docs/DECISIONS.md ("Candidates that leave") the best never leaves, so
// the argmax of the exact J^N over those in play is the best: Delta = 0 within the risk the rounds
// spent (level), at the cost of the in-play candidates' N rewards only.
void decide_in_play_at_N(DecideRun& run, const std::vector<int>& active, const LevelDecision& last, double level,
                         int rounds, const std::string& why) {
  const DecisionParams& params = run.params;
  Decision& out = run.out;
  const int K = run.K(), P = run.P(), A = static_cast<int>(active.size());
  const auto t0 = DecideClock::now();
  run.original_rewards({}, active);
  out.objectives = last.objective;  // the ones that left keep their latest estimate
  for (int k : active) {
    double j = 0;
    for (int i = 0; i < P; ++i) j += run.original_return(k, i);
    out.objectives[ix(k)] = j / P;  // J^N_k (decision.projection = "expectation")
  }
  out.chosen = active.front();
  for (int k : active)
    if (out.objectives[ix(k)] > out.objectives[ix(out.chosen)]) out.chosen = k;
  out.n = params.particles;
  out.guaranteed = true;
  out.beta.assign(ix(K), 0.0);
  out.beta_union = level;
  out.statement = fmt::format(
      "the chosen plan '{}' has the largest N-particle objective J^N on these {} histories among the {} candidates "
      "still in play (N = {} on every history), and the other {} left as worse in the rounds, so it is the best "
      "candidate (Delta = 0) with probability at least 1 - risk = {} (the {} possible rounds spend {:.4g} of the risk "
      "together; Student t with a skew correction on the paired corrections, CLT); {}",
      out.names[ix(out.chosen)], P, A, params.particles, K - A, 1 - params.risk, rounds, level, why);
  LevelDecision d;
  d.stage = fmt::format("N = {} on every history for the {} of {} candidates in play", params.particles, A, K);
  d.n = params.particles;
  d.chosen = out.chosen;
  d.objective = out.objectives;
  d.beta.assign(ix(K), 0.0);
  d.pbloss_tdf.assign(ix(K), 0.0);
  d.in_play = active;
  d.time_s = seconds_since(t0);
  d.accepted = true;
  out.levels.push_back(d);
}

}  // namespace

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
  const auto& base = run.stage(StageKey::of_level_means(lv), [&] {
    const LevelReplicates reps = run.pass.replicates(run.forest, run.root, run.products, lv, run.ctx);
    std::vector<double> v(ix(K) * ix(P));
    for (int k = 0; k < K; ++k)
      for (int i = 0; i < P; ++i) {
        const double* r = reps.returns[ix(k)].data() + ix(i) * ix(m);
        v[ix(k) * ix(P) + ix(i)] = std::accumulate(r, r + m, 0.0) / m;
      }
    return v;
  });
  const LevelMeansPayload means{base.values, P};
  auto X = [&](int k, int i) { return means.at(k, i); };
  // A non-finite simplified mean is an error that names where it arose, never a choice.
  for (int k = 0; k < K; ++k)
    for (int i = 0; i < P; ++i)
      require(std::isfinite(X(k, i)), "decision",
              fmt::format("candidate '{}', history {}: the mean of its simplified returns at n = {} is {} (a model "
                          "or reward produced a non-finite value)",
                          out.names[ix(k)], i, n, X(k, i)));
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

  // The t interval is exact for normal corrections; for others it rests on the CLT, which
  // docs/DECISIONS.md assumes from 30 histories on. A smaller first sample is the user's choice:
  // allowed, and said.
  if (s0 < kObjectiveCltHistories && s0 < P)
    out.warnings.push_back(fmt::format(
        "decision.objective_histories = {} is below {}: the first round's interval rests on the CLT for {} paired "
        "corrections, which may not hold (skewed or heavy-tailed corrections make its certificate too optimistic)",
        s0, kObjectiveCltHistories, s0));
  const auto order = history_order(params);
  const int rounds = objective_rounds(s0, P);  // rounds 0 .. rounds - 1 have S < P
  const double level = objective_level(params.risk, s0, P);
  double first_round_original_s = run.original_time_s;  // computed while the trees were built
  // The candidates still in play: a candidate whose round bound says it is worse than that round's
  // best (objective_round's `dominated`) leaves, and later rounds give N particles to the others
  // only. The Bonferroni count stays K - 1 in every round, so the union over candidates and rounds
  // is what it was (docs/DECISIONS.md, "Candidates that leave").
  std::vector<int> active(ix(K));
  std::iota(active.begin(), active.end(), 0);
  LevelDecision last;  // the latest estimate of every candidate (the ones that left keep theirs)
  last.objective = mean_x;
  last.lower = last.upper = mean_x;
  for (int r = 0; r < rounds; ++r) {
    const int S = round_size(s0, r, P), A = static_cast<int>(active.size());
    const auto t0 = DecideClock::now();
    const std::vector<int> sample(order.begin(), order.begin() + S);
    run.original_rewards(sample, active);
    // Y = g^N - X on the sample, for the candidates in play (original_return refuses a non-finite
    // return, naming it).
    std::vector<std::vector<double>> Y(ix(A), std::vector<double>(ix(S)));
    std::vector<double> base_in_play(ix(A));
    for (int j = 0; j < A; ++j) {
      const int k = active[ix(j)];
      base_in_play[ix(j)] = mean_x[ix(k)];
      for (int s = 0; s < S; ++s) {
        const int i = sample[ix(s)];
        Y[ix(j)][ix(s)] = run.original_return(k, i) - X(k, i);
      }
    }
    ObjectiveRound round = objective_round(base_in_play, Y, P, params.delta, round_risk(params.risk, r), K - 1);
    // The round over all K: the candidates that left keep their latest estimate, with no share.
    const LevelDecision& sub = round.level;
    LevelDecision d;
    d.objective = last.objective;
    d.lower = last.lower;
    d.upper = last.upper;
    d.beta.assign(ix(K), 0.0);
    d.pbloss_tdf.assign(ix(K), 0.0);
    for (int j = 0; j < A; ++j) {
      const int k = active[ix(j)];
      d.objective[ix(k)] = sub.objective[ix(j)];
      d.lower[ix(k)] = sub.lower[ix(j)];
      d.upper[ix(k)] = sub.upper[ix(j)];
      d.beta[ix(k)] = sub.beta[ix(j)];
    }
    for (int j : sub.in_play) d.in_play.push_back(active[ix(j)]);
    d.chosen = active[ix(sub.chosen)];
    d.beta_union = sub.beta_union;
    d.accepted = sub.accepted;
    last = d;
    d.n = n;
    d.stage = A == K ? fmt::format("N = {} on {} of {} histories (round {})", params.particles, S, P, r)
                     : fmt::format("N = {} on {} of {} histories for the {} of {} candidates in play (round {})",
                                   params.particles, S, P, A, K, r);
    d.time_s = seconds_since(t0) + (r == 0 ? first_round_original_s : 0.0);
    const bool certified = d.accepted;
    const int c = d.chosen;
    out.levels.push_back(d);
    run.ctx.report("objective rounds", r + 1, rounds + 1);
    if (certified) {
      out.guaranteed = true;
      out.chosen = c;
      out.n = n;
      out.objectives = out.levels.back().objective;
      out.beta = out.levels.back().beta;
      out.beta_union = level;
      out.statement = fmt::format(
          "the chosen plan '{}' has an N-particle objective J^N within Delta = {} of the best candidate's on these {} "
          "histories, with probability at least 1 - risk = {} (its {} possible rounds spend {:.4g} of the risk together; "
          "n = {} on every history, N = {} on {} of them{}; Student t with a skew correction on the paired "
          "corrections, CLT)",
          out.names[ix(c)], params.delta, P, 1 - params.risk, rounds, level, n, params.particles, S,
          A == K ? std::string()
                 : fmt::format(" for the {} candidates still in play, the other {} having left as worse", A, K - A));
      return;
    }
    // The candidates the round shows worse than its best leave the later rounds.
    if (!round.dominated.empty()) {
      std::vector<int> keep;
      for (int j = 0; j < A; ++j)
        if (std::find(round.dominated.begin(), round.dominated.end(), j) == round.dominated.end())
          keep.push_back(active[ix(j)]);
      active = std::move(keep);
    }
    // Jump to the first round whose size would do, as measured; if that is every history, stop.
    int next = r + 1;
    while (next < rounds && round_size(s0, next, P) < round.needed) ++next;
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
  const std::string why = fmt::format(
      "the multilevel estimate did not certify Delta = {} at risk = {} before every history needed N particles",
      params.delta, params.risk);
  if (static_cast<int>(active.size()) == K) {
    run.fall_back_to_N(why);
    return;
  }
  decide_in_play_at_N(run, active, last, level, rounds, why);
}

DecisionRule objective_rule() {
  return {.name = "objective",
          .check_fits = check_objective_fits,
          .plan_first_pass = plan_objective_pass,
          .run = decide_objective};
}

}  // namespace detail

ObjectiveRound objective_round(std::span<const double> base_mean, const std::vector<std::vector<double>>& corrections,
                               int population, double delta, double share, int comparisons) {
  using detail::all_equal, detail::ix, detail::mean_of, detail::sd_of, detail::skewness_of;
  const int K = static_cast<int>(base_mean.size());
  detail::require(K >= 2 && static_cast<int>(corrections.size()) == K, "objective_round",
                  fmt::format("needs >= 2 candidates and one row of corrections each, got {} and {}", K,
                              corrections.size()));
  const int S = static_cast<int>(corrections[0].size()), P = population;
  detail::require(S >= 2 && S <= P, "objective_round",
                  fmt::format("needs a sample of 2 <= S <= P histories, got S = {}, P = {}", S, P));
  detail::require(share > 0 && share < 1, "objective_round", fmt::format("share must be in (0, 1), got {}", share));
  detail::require(!std::isnan(delta) && delta >= 0, "objective_round", fmt::format("delta must be >= 0, got {}", delta));
  for (int k = 0; k < K; ++k) {
    detail::require(static_cast<int>(corrections[ix(k)].size()) == S, "objective_round",
                    "every candidate needs a correction on each sampled history");
    detail::require(std::isfinite(base_mean[ix(k)]), "objective_round",
                    fmt::format("candidate {}: base mean {} is not finite", k, base_mean[ix(k)]));
    for (int s = 0; s < S; ++s)
      detail::require(std::isfinite(corrections[ix(k)][ix(s)]), "objective_round",
                      fmt::format("candidate {}, sampled history {}: correction {} is not finite", k, s,
                                  corrections[ix(k)][ix(s)]));
  }
  if (comparisons == 0) comparisons = K - 1;
  detail::require(comparisons >= K - 1, "objective_round",
                  fmt::format("comparisons must be 0 or >= K - 1 = {}, got {}", K - 1, comparisons));
  const double q = share / comparisons;  // Bonferroni over the (whole set's) K - 1 comparisons
  const double t = student_t_upper_quantile(q, S - 1);
  const double fpc = std::sqrt(std::max(0.0, 1.0 / S - 1.0 / P));  // without replacement from P
  ObjectiveRound out;
  LevelDecision& d = out.level;
  d.objective.assign(ix(K), 0.0);
  d.lower = d.upper = d.objective;
  for (int k = 0; k < K; ++k) d.objective[ix(k)] = base_mean[ix(k)] + mean_of(corrections[ix(k)]);
  const int c = static_cast<int>(std::max_element(d.objective.begin(), d.objective.end()) - d.objective.begin());
  d.chosen = c;
  d.pbloss_tdf.assign(ix(K), 0.0);
  d.beta.assign(ix(K), 0.0);
  bool certified = true;
  out.needed = S;  // the sample size the widest comparison would need at this round's t
  d.in_play.push_back(c);
  for (int k = 0; k < K; ++k) {
    // Each candidate's own two-sided interval at level 1 - 2q (unpaired; for display only).
    const double sdk = sd_of(corrections[ix(k)]);
    d.lower[ix(k)] = d.objective[ix(k)] - t * sdk * fpc;
    d.upper[ix(k)] = d.objective[ix(k)] + t * sdk * fpc;
    if (k == c) continue;
    // The paired difference J_k - J_c: the exact base part plus the sampled correction.
    std::vector<double> diff(ix(S));
    for (int s = 0; s < S; ++s) diff[ix(s)] = corrections[ix(k)][ix(s)] - corrections[ix(c)][ix(s)];
    const double sd = sd_of(diff);
    const double est = base_mean[ix(k)] - base_mean[ix(c)] + mean_of(diff);
    // A false certificate is the lower tail of the studentized mean of diff, which right skew
    // (gamma > 0) makes heavier than t's (docs/DECISIONS.md): the quantile gets the one-term
    // Edgeworth (Cornish-Fisher) correction t + gamma (2 t^2 + 1) / (6 sqrt S), and the sample must
    // have S >= 25 gamma^2 (Cochran's rule for the CLT of a sample mean); neither applies to left
    // skew, which makes the bound conservative.
    const double gamma = std::max(0.0, skewness_of(diff));
    const double mult = t + gamma * (2 * t * t + 1) / (6 * std::sqrt(S));
    const double cochran = 25 * gamma * gamma;
    const bool too_skewed = S < P && S < cochran;
    const double ucb = est + mult * sd * fpc;
    d.beta[ix(k)] = q;
    d.beta_union += q;
    // Written so that NaN fails; a sample whose paired corrections all agree is no evidence about
    // their spread (a t interval of width 0), so it certifies nothing (docs/DECISIONS.md).
    const bool zero_spread = S < P && all_equal(diff);
    if (!(ucb <= delta) || zero_spread || too_skewed) certified = false;
    if (!(ucb <= 0) || zero_spread) d.in_play.push_back(k);  // could still be the better one
    if (ucb < 0 && !zero_spread && !too_skewed) out.dominated.push_back(k);
    // The size at which this comparison's bound would meet Delta (est and sd as measured).
    const double a = sd > 0 && !zero_spread ? (delta - est) / (mult * sd) : 1e300;
    out.needed = std::max({out.needed, a > 0 ? 1.0 / (a * a + 1.0 / P) : static_cast<double>(P), cochran});
  }
  std::sort(d.in_play.begin(), d.in_play.end());
  d.accepted = certified;
  return out;
}

}  // namespace ploss
