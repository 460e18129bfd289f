// decision.guarantee = "elimination" (racing; docs/DECISIONS.md "decision.guarantee = elimination"):
// level by level, cheapest first, the best in play drops every candidate it is certified not to
// lose to by more than a margin, each with a share risk / (K - 1) of the risk; later levels and the
// last stage (N particles) evaluate only the candidates still in play. The margins along any chain
// of eliminations sum to at most Delta (acc), so the per-history triangle inequality carries every
// dropped candidate's certificate to the final choice, and the union carries the shares.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "decision_cost.hpp"
#include "decision_rules.hpp"
#include "decision_run.hpp"
#include "ploss/experiment/elimination.hpp"
#include "ploss/loss/loss.hpp"

namespace ploss {

using detail::ix;

double certified_margin(std::span<const double> dbar, double share, double alpha) {
  detail::require(!dbar.empty(), "certified_margin", "no samples");
  if (beta_bound(0.0, alpha) > share) return -1;
  std::vector<double> v(dbar.begin(), dbar.end());
  std::sort(v.begin(), v.end(), std::greater<>());
  // P(Dbar > delta) <= j / P for delta = the (j + 1)-th largest sample: the largest j allowed.
  const auto P = static_cast<long long>(v.size());
  for (long long j = P; j >= 0; --j) {
    const double delta = j >= P ? 0.0 : std::max(0.0, v[ix(j)]);
    if (beta_bound(tail_fraction(v, delta), alpha) <= share) return delta;
  }
  return std::max(0.0, v[0]);  // above every sample: P = 0 (reached only through rounding)
}

EliminationStep eliminate_level(const LevelSamples& s, const std::vector<int>& in_play, std::vector<double> acc,
                                double budget, double share, double alpha, Projection phi, double cvar_level) {
  const std::size_t K = s.g_simpl.size();
  detail::require(in_play.size() >= 2 && acc.size() == K && s.lower.size() == K && s.upper.size() == K,
                  "eliminate_level", "needs >= 2 candidates in play and acc per candidate");
  const std::size_t P = s.g_simpl[ix(in_play[0])].size();
  EliminationStep e;
  LevelDecision& d = e.level;
  d.objective.assign(K, 0.0);
  d.pbloss_tdf.assign(K, 0.0);
  d.beta.assign(K, 0.0);
  e.margin.assign(K, 0.0);
  for (int k : in_play) {
    detail::require(k >= 0 && static_cast<std::size_t>(k) < K && s.g_simpl[ix(k)].size() == P &&
                        s.lower[ix(k)].size() == P && s.upper[ix(k)].size() == P && P > 0,
                    "eliminate_level", "every candidate in play needs the same number of histories");
    d.objective[ix(k)] = project(s.g_simpl[ix(k)], phi, cvar_level);
  }
  int c = in_play[0];
  for (int k : in_play)
    if (d.objective[ix(k)] > d.objective[ix(c)] || (d.objective[ix(k)] == d.objective[ix(c)] && k < c)) c = k;
  d.chosen = c;
  std::vector<double> dbar(P);
  double into_c = acc[ix(c)];
  for (int k : in_play) {
    if (k == c) continue;
    // Dbar_ck = (u_k - l_c)+ >= (g_k - g_c)+ wherever both bounds hold.
    for (std::size_t i = 0; i < P; ++i) {
      // max(0, NaN) would be 0, a certificate: a NaN bound is refused instead.
      const double diff = s.upper[ix(k)][i] - s.lower[ix(c)][i];
      detail::require(!std::isnan(diff), "eliminate_level",
                      fmt::format("history {}: the bounds of candidates {} and {} give an undefined difference", i, k, c));
      dbar[i] = std::max(0.0, diff);
    }
    const double delta = budget - acc[ix(k)];
    if (delta < 0) {
      d.in_play.push_back(k);
      continue;
    }
    d.pbloss_tdf[ix(k)] = tail_fraction(dbar, delta);
    const double b = beta_bound(d.pbloss_tdf[ix(k)], alpha);
    if (b <= share) {
      d.beta[ix(k)] = b;
      d.beta_union += b;
      e.margin[ix(k)] = delta;
      e.eliminated.push_back(k);
      into_c = std::max(into_c, acc[ix(k)] + delta);
    } else {
      d.in_play.push_back(k);
    }
  }
  acc[ix(c)] = into_c;
  d.in_play.push_back(c);
  std::sort(d.in_play.begin(), d.in_play.end());
  d.accepted = d.in_play.size() == 1;
  e.acc = std::move(acc);
  return e;
}

double final_union(const std::vector<std::vector<double>>& g, const std::vector<int>& S, const std::vector<double>& acc,
                   double delta, Projection phi, double cvar_level, int* chosen) {
  detail::require(!S.empty() && acc.size() == g.size(), "final_union", "needs candidates and acc per candidate");
  int c = S[0];
  double best = project(g[ix(c)], phi, cvar_level);
  for (int k : S) {
    const double o = project(g[ix(k)], phi, cvar_level);
    if (o > best || (o == best && k < c)) {
      best = o;
      c = k;
    }
  }
  if (chosen) *chosen = c;
  const std::size_t P = g[ix(c)].size();
  long long exceed = 0;
  for (std::size_t i = 0; i < P; ++i) {
    bool out = false;
    for (int a : S)
      if (a != c && g[ix(a)][i] - g[ix(c)][i] > delta - acc[ix(a)]) out = true;
    exceed += out ? 1 : 0;
  }
  return static_cast<double>(exceed) / static_cast<double>(P);
}

}  // namespace ploss

namespace ploss::detail {

void decide_elimination(DecideRun& run) {
  const DecisionParams& params = run.params;
  Decision& out = run.out;
  const double alpha = params.bounds.effective_alpha();
  const int NL = run.pass.level_count(), K = run.K(), P = run.P();
  const bool op_a = params.op == SimplificationOperator::kA;
  const double share = params.risk / (K - 1);
  std::vector<int> S;
  for (int k = 0; k < K; ++k) S.push_back(k);
  std::vector<double> acc(ix(K), 0.0);
  std::vector<int> by(ix(K), -1);      // who dropped k
  std::vector<double> beta_of(ix(K), 0.0);
  double spent_risk = 0;               // sum of the dropped ones' beta
  std::string stop;
  LevelCostModel cost(run);
  const bool floor_out = beta_bound(0.0, alpha) > share;  // no level can drop anyone
  if (floor_out)
    stop = fmt::format("no level can drop a candidate: 2 alpha - alpha^2 = {:.4g} exceeds each share risk / (K - 1) = "
                       "{:.4g}",
                       2 * alpha - alpha * alpha, share);
  for (int lv = 0; lv < NL && S.size() > 1; ++lv) {
    const int n = params.levels[ix(lv)];
    const int kin = static_cast<int>(S.size());
    const double predicted = op_a ? cost.predict(n, kin) : 0.0;
    const double rest = remaining_original_work(run, S);
    // The chains' budget at this level: Delta (lv + 1) / NL, so later levels keep a share of Delta.
    const double budget = params.delta * (lv + 1) / NL;
    std::string why = stop;
    if (why.empty() && params.cost_aware && op_a && !cost.measured.empty() && predicted > rest)
      why = fmt::format("predicted to cost more for its {} candidates than their N evaluation", kin);
    if (!why.empty()) {
      LevelDecision d;
      d.n = n;
      d.stage = fmt::format("n = {}: skipped, {}", n, why);
      d.skipped = true;
      d.predicted_time_s = op_a ? cost.seconds(n, kin) : -1;
      d.in_play = S;
      out.levels.push_back(d);
      continue;
    }
    double seconds = 0;
    const LevelSamples ls = run.level_samples(lv, &seconds, S);
    if (op_a) cost.learn(n, kin, seconds);
    EliminationStep e = eliminate_level(ls, S, acc, budget, share, alpha, params.projection, params.cvar_level);
    LevelDecision& d = e.level;
    d.n = n;
    d.time_s = seconds;
    d.predicted_time_s = op_a ? cost.seconds(n, kin) : -1;
    std::string dropped;
    for (int k : e.eliminated) {
      by[ix(k)] = d.chosen;
      beta_of[ix(k)] = d.beta[ix(k)];
      spent_risk += d.beta[ix(k)];
      dropped += fmt::format("{}'{}' (margin {:.3g}, beta {:.3g})", dropped.empty() ? "" : ", ", out.names[ix(k)],
                             e.margin[ix(k)], d.beta[ix(k)]);
    }
    d.stage = fmt::format("n = {} on {} candidates: best '{}'; {}", n, kin, out.names[ix(d.chosen)],
                          dropped.empty() ? "none dropped" : "dropped " + dropped);
    d.beta_union = spent_risk;  // the union so far (every dropped candidate's share)
    S = d.in_play;
    acc = e.acc;
    run.ctx.report("levels", lv + 1, NL);
    // Out of reach? (CLT bounds) The highest level still worth running, predicted with every
    // bound narrowed as sqrt(n / n_top): if it would drop no one either, stop (a cost heuristic;
    // the last stage is exact whatever the ladder did).
    if (S.size() > 1 && params.cost_aware && params.bounds.kind == BoundKind::kClt) {
      const int kn = static_cast<int>(S.size());
      int top = -1;
      for (int j = lv + 1; j < NL; ++j)
        if (!op_a || cost.predict(params.levels[ix(j)], kn) <= remaining_original_work(run, S)) top = j;
      if (top < 0) {
        stop = "no higher level costs less than the N evaluation of the contested";
      } else {
        const int nt = params.levels[ix(top)];
        const auto pe = eliminate_level(narrowed(ls, static_cast<double>(nt) / n), S, acc,
                                        params.delta * (top + 1) / NL, share, alpha, params.projection,
                                        params.cvar_level);
        if (pe.eliminated.empty())
          stop = fmt::format("no candidate can be dropped (none would be at n = {}, predicted from n = {})", nt, n);
      }
      if (!stop.empty()) d.stage += fmt::format("; the ladder stops: {}", stop);
    }
    out.levels.push_back(d);
  }
  out.beta = beta_of;
  if (S.size() == 1) {
    const int c = S[0];
    out.guaranteed = true;
    out.chosen = c;
    const LevelDecision& last = out.levels.back();
    out.n = last.n;
    out.objectives = last.objective;
    out.beta_union = spent_risk;
    out.statement = fmt::format(
        "the chosen plan '{}' loses more than Delta = {} (N-particle returns) against some alternative on a fraction "
        "at most {:.4g} <= risk = {} of the histories; the other {} were dropped level by level (n <= {}), each with "
        "its share of the risk and margins summing to at most Delta along every chain",
        out.names[ix(c)], params.delta, spent_risk, params.risk, K - 1, last.n);
    return;
  }
  // The last stage: N particles on the contested candidates only (the trees and every N reward
  // computed so far reused), and the exact union of the last links.
  const auto t0 = DecideClock::now();
  run.original_rewards({}, S);
  std::vector<std::vector<double>> g(ix(K));
  for (int k : S) {
    g[ix(k)].resize(ix(P));
    for (int i = 0; i < P; ++i) g[ix(k)][ix(i)] = run.original_return(k, i);
  }
  int c = -1;
  const double last_union = final_union(g, S, acc, params.delta, params.projection, params.cvar_level, &c);
  const double total = spent_risk + last_union;
  LevelDecision d;
  d.n = params.particles;
  d.chosen = c;
  d.objective.assign(ix(K), 0.0);
  for (int k : S) d.objective[ix(k)] = project(g[ix(k)], params.projection, params.cvar_level);
  d.beta.assign(ix(K), 0.0);
  d.pbloss_tdf.assign(ix(K), 0.0);
  d.beta_union = total;
  d.accepted = total <= params.risk;
  d.in_play = {c};
  d.stage = fmt::format("N = {} on the {} contested candidates (the exact last links: {:.4g})", params.particles,
                        S.size(), last_union);
  d.time_s = seconds_since(t0);
  out.levels.push_back(d);
  out.chosen = c;
  out.n = params.particles;
  out.objectives = d.objective;
  out.beta_union = total;
  out.guaranteed = d.accepted;
  std::string contested;
  for (int k : S) contested += fmt::format("{}'{}'", contested.empty() ? "" : ", ", out.names[ix(k)]);
  if (d.accepted)
    out.statement = fmt::format(
        "the chosen plan '{}' loses more than Delta = {} (N-particle returns) against some alternative on a fraction "
        "at most {:.4g} <= risk = {} of the histories ({:.4g} from the {} dropped by simplified levels, {:.4g} measured "
        "with N particles among {})",
        out.names[ix(c)], params.delta, total, params.risk, spent_risk, K - static_cast<int>(S.size()), last_union,
        contested);
  else
    out.statement = fmt::format(
        "no certificate: {} were still contested after the ladder{}; decided among them with all N = {} particles "
        "(the union {:.4g} > risk = {})",
        contested, stop.empty() ? "" : fmt::format(" ({})", stop), params.particles, total, params.risk);
}

namespace {

// --validate: the fraction of histories on which the chosen plan's N-particle return is below
// some alternative's by more than Delta.
void check_elimination_statement(DecideRun& run, const std::vector<std::vector<double>>& g) {
  Decision& out = run.out;
  const DecisionParams& params = run.params;
  const std::size_t K = g.size(), c = ix(out.chosen);
  judge_per_history(out, params.risk, g[0].size(), [&](std::size_t i) {
    for (std::size_t k = 0; k < K; ++k)
      if (k != c && g[k][i] - g[c][i] > params.delta) return true;
    return false;
  });
}

}  // namespace

DecisionRule elimination_rule() {
  return {.name = "elimination",
          .run = decide_elimination,
          .check_statement = check_elimination_statement};
}

}  // namespace ploss::detail
