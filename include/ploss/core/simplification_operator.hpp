#pragma once
// Which simplification nu (DESIGN 2.5, section sec: spec): (a) re-runs psi_st with n particles
// along each history, (b) subsamples n particles of each belief. A vocabulary type of its own
// (not in simplify/) because the bounds' kappa (bounds/return_bounds.hpp) depends on it and the
// bounds do not depend on the simplification machinery.

namespace ploss {

enum class SimplificationOperator { kA, kB };

}  // namespace ploss
