// The table of decision rules (decision_rules.hpp). A new built-in rule: its file with its row
// function, and one line here.
#include "decision_rules.hpp"

#include <fmt/format.h>

#include "ploss/core/error.hpp"

namespace ploss::detail {

// The built-in rows, one per file (decision_<rule>.cpp).
DecisionRule paper_rule();
DecisionRule elimination_rule();
DecisionRule objective_rule();
DecisionRule exact_rule();

namespace {

// A row's id is its position; the first four are DecisionGuarantee's enumerators.
std::deque<DecisionRule>& rows() {
  static std::deque<DecisionRule> table = [] {
    std::deque<DecisionRule> t{paper_rule(), elimination_rule(), objective_rule(), exact_rule()};
    for (std::size_t i = 0; i < t.size(); ++i) t[i].guarantee = static_cast<DecisionGuarantee>(i);
    return t;
  }();
  return table;
}

}  // namespace

const std::deque<DecisionRule>& decision_rules() { return rows(); }

const DecisionRule* find_decision_rule(DecisionGuarantee g) {
  for (const auto& r : rows())
    if (r.guarantee == g) return &r;
  return nullptr;
}

DecisionGuarantee add_decision_rule(DecisionRule rule) {
  require(!rule.name.empty() && rule.run != nullptr, "add_decision_rule", "a rule needs a name and a run");
  for (const auto& r : rows())
    require(r.name != rule.name, "add_decision_rule", fmt::format("a rule named '{}' exists already", rule.name));
  rule.guarantee = static_cast<DecisionGuarantee>(rows().size());
  rows().push_back(rule);
  return rule.guarantee;
}

std::string decision_rule_names() {
  std::string out;
  for (const auto& r : rows()) out += (out.empty() ? "" : ", ") + std::string(r.name);
  return out;
}

}  // namespace ploss::detail

namespace ploss {

std::string to_string(DecisionGuarantee g) {
  const detail::DecisionRule* r = detail::find_decision_rule(g);
  return r ? std::string(r->name) : std::string();
}

DecisionGuarantee decision_guarantee(std::string_view name) {
  for (const auto& r : detail::decision_rules())
    if (r.name == name) return r.guarantee;
  throw Error(fmt::format("decision.guarantee: '{}' is not one of: {}", name, detail::decision_rule_names()));
}

std::vector<std::string> decision_guarantee_names() {
  std::vector<std::string> out;
  for (const auto& r : detail::decision_rules()) out.emplace_back(r.name);
  return out;
}

void check_guarantee_fits(const Problem& problem, const DecisionParams& params) {
  const detail::DecisionRule* r = detail::find_decision_rule(params.guarantee);
  detail::require(r != nullptr, "decision.guarantee", fmt::format("is not one of: {}", detail::decision_rule_names()));
  if (r->check_fits) r->check_fits(problem, params, detail::decision_rule_names());
}

}  // namespace ploss
