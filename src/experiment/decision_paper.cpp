// decision.guarantee = "paper": the paper's PbLoss per history with the union bound over the K - 1
// alternatives, level by level, cheapest first (DESIGN 5.1; docs/DECISIONS.md).
#include <fmt/format.h>

#include "decision_run.hpp"

namespace ploss::detail {

void decide_paper(DecideRun& run) {
  const DecisionParams& params = run.params;
  Decision& out = run.out;
  const double alpha = params.bounds.effective_alpha();
  const int NL = run.pass.level_count();
  for (int lv = 0; lv < NL; ++lv) {
    double seconds = 0;
    LevelSamples ls = run.level_samples(lv, &seconds);
    LevelDecision d = decide_level(ls, params.projection, params.cvar_level, params.delta, params.risk, alpha);
    d.n = params.levels[ix(lv)];
    d.stage = fmt::format("n = {}", d.n);
    d.time_s = seconds;
    for (int k = 0; k < run.K(); ++k) d.in_play.push_back(k);
    out.levels.push_back(d);
    run.ctx.report("levels", lv + 1, NL);
    if (d.accepted) {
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
  }
  const double last = out.levels.empty() ? 0.0 : out.levels.back().beta_union;
  run.fall_back_to_N(fmt::format("no simplification level met risk = {} at Delta = {}", params.risk, params.delta));
  out.beta_union = last;
}

}  // namespace ploss::detail
