// decision.guarantee = "paper": the paper's PbLoss per history with the union bound over the K - 1
// alternatives, level by level, cheapest first (docs/DECISIONS.md), cost-aware:
// - each level's cost is predicted in the code's work units (decision_cost.hpp; the same choice on
//   every machine and load), and reported in seconds from this run's unit costs;
//   a level predicted to cost more than the rest of the N evaluation is skipped (even accepted,
//   it could not save anything);
// - the ladder stops once acceptance is out of reach: at once when the floor of the union,
//   (K - 1)(2 alpha - alpha^2), exceeds the risk; and (CLT bounds) when the union predicted at the
//   highest level still to run, with every bound narrowed as sqrt(n / n_top), exceeds the risk
//   (a cost heuristic: stopping never enters a guarantee, the fall-back is exact);
// - the fall-back to N reuses the trees and every N reward computed so far.
#include <cmath>
#include <fmt/format.h>

#include "decision_cost.hpp"
#include "decision_rules.hpp"
#include "decision_run.hpp"
#include "ploss/experiment/elimination.hpp"

namespace ploss {

LevelSamples narrowed(const LevelSamples& s, double factor) {
  detail::require(factor > 0, "narrowed", "factor must be > 0");
  const double shrink = 1.0 / std::sqrt(factor);
  LevelSamples out = s;
  for (std::size_t k = 0; k < s.g_simpl.size(); ++k)
    for (std::size_t i = 0; i < s.g_simpl[k].size(); ++i) {
      const double g = s.g_simpl[k][i];
      out.lower[k][i] = g - (g - s.lower[k][i]) * shrink;
      out.upper[k][i] = g + (s.upper[k][i] - g) * shrink;
    }
  return out;
}

}  // namespace ploss

namespace ploss::detail {

void decide_paper(DecideRun& run) {
  const DecisionParams& params = run.params;
  Decision& out = run.out;
  const double alpha = params.bounds.effective_alpha();
  const int NL = run.pass.level_count(), K = run.K();
  const bool op_a = params.op == SimplificationOperator::kA;
  std::vector<int> everyone;
  for (int k = 0; k < K; ++k) everyone.push_back(k);
  auto skip = [&](int lv, const std::string& why, double predicted) {
    LevelDecision d;
    d.n = params.levels[ix(lv)];
    d.stage = fmt::format("n = {}: skipped, {}", d.n, why);
    d.skipped = true;
    d.predicted_time_s = predicted;
    d.in_play = everyone;
    out.levels.push_back(d);
  };
  const double floor = (K - 1) * (2 * alpha - alpha * alpha);
  if (floor > params.risk) {
    for (int lv = 0; lv < NL; ++lv) skip(lv, "acceptance is out of reach", -1);
    run.fall_back_to_N(fmt::format(
        "no level can meet risk = {}: each of the K - 1 = {} terms of the union is at least 2 alpha - alpha^2 = "
        "{:.4g} (alpha = {}), so the union is at least {:.4g}",
        params.risk, K - 1, 2 * alpha - alpha * alpha, alpha, floor));
    return;
  }
  LevelCostModel cost(run);
  std::string stop;  // why the ladder stopped early (empty: it ran to its end)
  for (int lv = 0; lv < NL; ++lv) {
    const int n = params.levels[ix(lv)];
    // (b) and the analytical bounds did their per-level work while the trees were built.
    const double predicted = op_a ? cost.predict(n, K) : 0.0;
    const double rest = remaining_original_work(run, {});
    if (!stop.empty()) {
      skip(lv, stop, op_a ? cost.seconds(n, K) : -1);
      continue;
    }
    if (params.cost_aware && op_a && !cost.measured.empty() && predicted > rest) {
      skip(lv, "predicted to cost more than the rest of the N evaluation", cost.seconds(n, K));
      continue;
    }
    double seconds = 0;
    LevelSamples ls = run.level_samples(lv, &seconds);
    LevelDecision d = decide_level(ls, params.projection, params.cvar_level, params.delta, params.risk, alpha);
    d.n = n;
    d.stage = fmt::format("n = {}", d.n);
    d.time_s = seconds;
    d.predicted_time_s = op_a ? cost.seconds(n, K) : -1;
    d.in_play = everyone;
    if (op_a) cost.learn(n, K, seconds);
    run.ctx.report("levels", lv + 1, NL);
    if (d.accepted) {
      out.levels.push_back(d);
      out.guaranteed = true;
      out.chosen = d.chosen;
      out.n = d.n;
      out.objectives = d.objective;
      out.beta = d.beta;
      out.beta_union = d.beta_union;
      out.statement = fmt::format(
          "with n = {}, the chosen plan '{}' loses more than Delta = {} against any alternative with probability "
          "at most {:.4g} <= risk = {}",
          d.n, out.names[ix(d.chosen)], params.delta, d.beta_union, params.risk);
      run.accepted = std::move(ls);
      return;
    }
    // Out of reach? The highest level still worth running (its predicted cost below the rest of
    // the N evaluation), and the union there with the bounds narrowed as sqrt(n / n_top).
    if (params.cost_aware && params.bounds.kind == BoundKind::kClt) {
      int top = -1;
      for (int j = lv + 1; j < NL; ++j)
        if (!op_a || cost.predict(params.levels[ix(j)], K) <= remaining_original_work(run, {})) top = j;
      if (top < 0) {
        stop = "no higher level costs less than the rest of the N evaluation";
      } else {
        const int nt = params.levels[ix(top)];
        const double predicted_union =
            decide_level(narrowed(ls, static_cast<double>(nt) / n), params.projection, params.cvar_level, params.delta,
                         params.risk, alpha)
                .beta_union;
        if (predicted_union > params.risk)
          stop = fmt::format("acceptance is out of reach (the union predicted at n = {} from n = {} is {:.3g} > risk)",
                             nt, n, predicted_union);
      }
      if (!stop.empty()) d.stage += fmt::format("; the ladder stops: {}", stop);
    }
    out.levels.push_back(d);
  }
  double last = 0;
  for (const auto& l : out.levels)
    if (!l.skipped) last = l.beta_union;
  run.fall_back_to_N(fmt::format("no simplification level met risk = {} at Delta = {}{}", params.risk, params.delta,
                                 stop.empty() ? "" : fmt::format(" ({})", stop)));
  out.beta_union = last;
}

namespace {

// --validate: the fraction of histories on which the chosen plan's loss f_L against some
// alternative (N-particle returns, the accepted level's simplified ones) exceeds Delta.
void check_paper_statement(DecideRun& run, const std::vector<std::vector<double>>& g) {
  Decision& out = run.out;
  const DecisionParams& params = run.params;
  if (run.accepted.g_simpl.empty()) {  // no accepted level's samples: judged on J^N
    out.guarantee_held = out.realized_loss <= params.delta;
    return;
  }
  const std::size_t K = g.size(), c = ix(out.chosen);
  const auto& gs = run.accepted.g_simpl;
  judge_per_history(out, params.risk, g[0].size(), [&](std::size_t i) {
    double worst = 0;
    for (std::size_t k = 0; k < K; ++k)
      if (k != c) worst = std::max(worst, ploss_value(g[c][i], g[k][i], gs[c][i], gs[k][i]));
    return worst > params.delta;
  });
}

}  // namespace

DecisionRule paper_rule() {
  return {.name = "paper",
          .run = decide_paper,
          .check_statement = check_paper_statement};
}

}  // namespace ploss::detail
