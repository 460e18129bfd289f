// DecisionParams' fields in one list (decision_params.hpp), and the digest written from it.
#include "decision_params.hpp"

#include <array>
#include <cstddef>
#include <fmt/format.h>
#include <fmt/ranges.h>

namespace ploss::detail {

namespace {

// The number of fields of an aggregate: the most initializers T{...} takes (each converts to any
// field's type, so no brace elision into a nested aggregate).
struct AnyField {
  template <class T>
  operator T() const;  // unevaluated only
};
template <class T, class... A>
consteval std::size_t field_count() {
  if constexpr (requires { T{A{}..., AnyField{}}; })
    return field_count<T, A..., AnyField>();
  else
    return sizeof...(A);
}

template <class V>
std::string text(const V& v) {
  return fmt::format("{}", v);
}

constexpr std::array<DecisionParamField, 22> kFields{{
    {"seed", [](const DecisionParams& p) { return text(p.seed); }},
    {"N", [](const DecisionParams& p) { return text(p.particles); }},
    {"horizon", [](const DecisionParams& p) { return text(p.tree.horizon); }},
    {"nz", [](const DecisionParams& p) { return text(p.tree.root_observations); }},
    {"dwindle", [](const DecisionParams& p) { return text(p.tree.dwindle); }},
    {"nb", [](const DecisionParams& p) { return text(p.tree.beliefs_per_observation); }},
    {"op", [](const DecisionParams& p) { return to_string(p.op); }},
    {"levels", [](const DecisionParams& p) { return fmt::format("{}", fmt::join(p.levels, ",")); }},
    {"m", [](const DecisionParams& p) { return text(p.repetitions); }},
    {"bounds", [](const DecisionParams& p) { return to_string(p.bounds.kind); }},
    {"alpha", [](const DecisionParams& p) { return text(p.bounds.alpha); }},
    {"z", [](const DecisionParams& p) { return text(p.bounds.z ? *p.bounds.z : -1.0); }},
    {"projection", [](const DecisionParams& p) { return to_string(p.projection); }},
    {"cvar", [](const DecisionParams& p) { return text(p.cvar_level); }},
    {"delta", [](const DecisionParams& p) { return text(p.delta); }},
    {"risk", [](const DecisionParams& p) { return text(p.risk); }},
    {"guarantee", [](const DecisionParams& p) { return to_string(p.guarantee); }},
    {"objective_histories", [](const DecisionParams& p) { return text(p.objective_histories); }},
    {"objective_replicates", [](const DecisionParams& p) { return text(p.objective_replicates); }},
    {"cost_aware", [](const DecisionParams& p) { return text(p.cost_aware); }},
    {"validate", nullptr},  // offline, after the decision: changes no stage
    {"threads", nullptr},   // the same bits on every thread count
}};

// DecisionParams' own fields, less the two nested ones, plus theirs: a new field anywhere fails
// here until it is in kFields.
static_assert(field_count<TreeParams>() == 4 && field_count<BoundParams>() == 3);
static_assert(kFields.size() == field_count<DecisionParams>() - 2 + field_count<TreeParams>() +
                                    field_count<BoundParams>(),
              "a field of DecisionParams, TreeParams or BoundParams is missing from kFields");

}  // namespace

std::span<const DecisionParamField> decision_param_fields() { return kFields; }

std::string params_digest(const DecisionParams& p) {
  std::string out;
  for (const auto& f : kFields)
    if (f.value) out += fmt::format("{}{}={}", out.empty() ? "" : " ", f.name, f.value(p));
  return out;
}

}  // namespace ploss::detail
