// decision.guarantee = "exact" (docs/DECISIONS.md).
#include "decision_run.hpp"

namespace ploss::detail {

void decide_exact(DecideRun& run) {
  (void)run;
  throw Error("decision.guarantee: 'exact' is not built yet");
}

}  // namespace ploss::detail
