#pragma once
// Internal: DecisionParams' fields in one list (decision_params.cpp). The checkpoint's digest of
// the parameters is written from it, and the list's length is checked at compile time against
// the fields of DecisionParams, TreeParams and BoundParams: a field added to one of them and not
// here fails to compile, so no field can be left out of the digest by accident.
#include <span>
#include <string>
#include <string_view>

#include "ploss/experiment/decision.hpp"

namespace ploss::detail {

struct DecisionParamField {
  std::string_view name;                        // in the digest ("seed", "N", "horizon", ...)
  std::string (*value)(const DecisionParams&);  // as the digest writes it; null: not in the digest
};

// Every field, nested ones (tree.*, bounds.*) one by one, in the digest's order.
std::span<const DecisionParamField> decision_param_fields();

// What the results depend on besides the trees' seed: "name=value" of every field in the digest,
// space-separated. --validate and the thread count are not in it: they change no stage.
std::string params_digest(const DecisionParams& p);

}  // namespace ploss::detail
