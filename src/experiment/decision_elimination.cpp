// decision.guarantee = "elimination" (docs/DECISIONS.md).
#include "decision_run.hpp"

namespace ploss::detail {

void decide_elimination(DecideRun& run) {
  (void)run;
  throw Error("decision.guarantee: 'elimination' is not built yet");
}

}  // namespace ploss::detail
