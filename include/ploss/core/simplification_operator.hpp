#pragma once
// Which simplification nu (section sec: spec; docs/METHOD.md): (a) re-runs psi_st with n particles
// along each history, (b) subsamples n particles of each belief. A vocabulary type of its own
// (not in simplify/) because the bounds' kappa (bounds/return_bounds.hpp) depends on it and the
// bounds do not depend on the simplification machinery.
#include <string>

#include "ploss/core/names.hpp"

namespace ploss {

enum class SimplificationOperator { kA, kB };

// simplification.operator's names.
inline constexpr NameTable<SimplificationOperator, 2> kSimplificationOperatorNames{
    {{SimplificationOperator::kA, "a"}, {SimplificationOperator::kB, "b"}}};
inline std::string to_string(SimplificationOperator op) { return std::string(name_of(kSimplificationOperatorNames, op)); }

}  // namespace ploss
