#include "ploss/experiment/config.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <sstream>
#include <toml++/toml.h>

#include "ploss/core/error.hpp"
#include "ploss/experiment/scenarios.hpp"
#include "ploss/models/beacon_observation.hpp"
#include "ploss/models/linear_gaussian_motion.hpp"
#include "ploss/models/linear_gaussian_observation.hpp"
#include "ploss/models/priors.hpp"
#include "ploss/models/toy.hpp"

namespace ploss {

namespace {

// The schema: every key, in output order.
const std::vector<std::string> kKeys = {
    "scenario.kind", "scenario.noise", "scenario.w", "scenario.obs_var_floor", "scenario.motion_var",
    "scenario.sensor_var", "scenario.laplace_b", "scenario.beacons", "scenario.prior_lo", "scenario.prior_hi",
    "scenario.prior_mean", "scenario.prior_var", "scenario.prior_weights", "scenario.prior_means",
    "scenario.prior_sds", "scenario.reward", "scenario.reward_vector", "scenario.reward_precision", "policy.pi", "policy.pi_prime",
    "policy.candidates", "policy.names", "policy.closed_loop_goal", "policy.closed_loop_step",
    "belief.particles", "tree.horizon", "tree.root_observations", "tree.dwindle", "tree.beliefs_per_observation",
    "simplification.operator", "simplification.n", "simplification.repetitions", "bounds.kind", "bounds.alpha",
    "bounds.z", "characterization.delta_step", "decision.levels", "decision.projection", "decision.cvar_level",
    "decision.delta", "decision.risk", "filter.resampling", "filter.ess_fraction", "run.seed", "run.threads"};

bool known(const std::string& key) { return std::find(kKeys.begin(), kKeys.end(), key) != kKeys.end(); }

std::string allowed_in(const std::string& section) {
  std::string out;
  for (const auto& k : kKeys)
    if (k.rfind(section + ".", 0) == 0) out += (out.empty() ? "" : ", ") + k.substr(section.size() + 1);
  return out;
}

std::string where(const std::string& source, const toml::source_region& r) {
  if (r.begin.line == 0) return source;
  return fmt::format("{}:{}:{}", source, r.begin.line, r.begin.column);
}

std::string show(const toml::node& n) {
  std::ostringstream os;
  if (auto s = n.as_string()) os << '"' << s->get() << '"';
  else if (n.is_table()) os << "a table";
  else n.visit([&](auto&& v) { os << v; });
  std::string raw = os.str(), v;
  for (char ch : raw) {  // one line: toml++ prints long arrays over several
    const char c = (ch == '\n' || ch == '\t') ? ' ' : ch;
    if (!(c == ' ' && !v.empty() && v.back() == ' ')) v += c;
  }
  if (v.size() > 60) v = v.substr(0, 57) + "...";
  return v;
}

const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::array: return "a list";
    case toml::node_type::table: return "a table";
    default: return "a date/time";
  }
}

// Reads typed values from the merged table, with messages that name file, line, key and value.
class Reader {
 public:
  Reader(toml::table& t, std::string source, std::vector<std::string> overridden)
      : t_(t), source_(std::move(source)), overridden_(std::move(overridden)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    const toml::node* n = t_.at_path(key).node();
    const bool from_set = std::find(overridden_.begin(), overridden_.end(), key) != overridden_.end();
    const std::string pos = from_set ? "--set" : n ? where(source_, n->source()) : source_;
    const std::string val = n ? fmt::format(" = {}", show(*n)) : "";
    throw Error(fmt::format("{}: {}{}: {}", pos, key, val, what));
  }
  const toml::node* node(const std::string& key) const { return t_.at_path(key).node(); }
  bool has(const std::string& key) const { return node(key) != nullptr; }

  std::string str(const std::string& key, const std::string& def, std::initializer_list<const char*> allowed) {
    std::string v = def;
    if (const auto* n = node(key)) {
      if (!n->is_string()) fail(key, fmt::format("expected a string, got {}", type_name(*n)));
      v = n->as_string()->get();
    }
    if (allowed.size() && std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return v == a; })) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(key, fmt::format("'{}' is not one of: {}", v, list));
    }
    set(key, v);
    return v;
  }
  long long integer(const std::string& key, long long def, long long lo, long long hi) {
    long long v = def;
    if (const auto* n = node(key)) {
      if (!n->is_integer()) fail(key, fmt::format("expected an integer, got {}", type_name(*n)));
      v = n->as_integer()->get();
    }
    if (v < lo || v > hi) fail(key, fmt::format("{} is out of range [{}, {}]", v, lo, hi));
    set(key, v);
    return v;
  }
  // A finite number; `positive`: > 0; bounds (lo, hi) exclusive when given.
  double number(const std::string& key, double def, const char* rule, bool (*ok)(double)) {
    double v = def;
    if (const auto* n = node(key)) v = as_number(key, *n);
    if (!ok(v)) fail(key, fmt::format("{} is not allowed: must be {}", v, rule));
    set(key, v);
    return v;
  }
  std::vector<double> numbers(const std::string& key, const std::vector<double>& def, std::size_t size = 0) {
    std::vector<double> v = def;
    if (const auto* n = node(key)) {
      const auto* a = n->as_array();
      if (!a) fail(key, fmt::format("expected a list of numbers, got {}", type_name(*n)));
      v.clear();
      for (const auto& e : *a) v.push_back(as_number(key, e));
    }
    if (size && v.size() != size) fail(key, fmt::format("expected {} numbers, got {}", size, v.size()));
    toml::array out;
    for (double x : v) out.push_back(x);
    set(key, std::move(out));
    return v;
  }
  std::vector<long long> integers(const std::string& key, const std::vector<long long>& def) {
    std::vector<long long> v = def;
    if (const auto* n = node(key)) {
      const auto* a = n->as_array();
      if (!a) fail(key, fmt::format("expected a list of integers, got {}", type_name(*n)));
      v.clear();
      for (const auto& e : *a) {
        if (!e.is_integer()) fail(key, fmt::format("expected a list of integers, found {}", type_name(e)));
        v.push_back(e.as_integer()->get());
      }
    }
    toml::array out;
    for (long long x : v) out.push_back(x);
    set(key, std::move(out));
    return v;
  }
  // A list of vectors, each of dimension `dim` (0: any, all equal).
  std::vector<Vector> vectors(const std::string& key, const std::vector<Vector>& def, int dim) {
    std::vector<Vector> v = def;
    if (const auto* n = node(key)) {
      const auto* a = n->as_array();
      if (!a) fail(key, fmt::format("expected a list of vectors (e.g. [[1, 0], [0, 1]]), got {}", type_name(*n)));
      v.clear();
      for (std::size_t i = 0; i < a->size(); ++i) {
        const auto* row = (*a)[i].as_array();
        if (!row) fail(key, fmt::format("entry {} must be a list of numbers (a vector), got {}", i, type_name((*a)[i])));
        Vector x(static_cast<Eigen::Index>(row->size()));
        if (row->size() == 0 || row->size() > static_cast<std::size_t>(kMaxDim))
          fail(key, fmt::format("entry {} has {} numbers; a vector has 1 to {}", i, row->size(), kMaxDim));
        for (std::size_t k = 0; k < row->size(); ++k) x[static_cast<Eigen::Index>(k)] = as_number(key, (*row)[k]);
        v.push_back(x);
      }
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
      const int want = dim > 0 ? dim : static_cast<int>(v.front().size());
      if (v[i].size() != want) fail(key, fmt::format("entry {} has dimension {}, expected {}", i, v[i].size(), want));
    }
    toml::array out;
    for (const auto& x : v) {
      toml::array row;
      for (Eigen::Index k = 0; k < x.size(); ++k) row.push_back(x[k]);
      out.push_back(std::move(row));
    }
    set(key, std::move(out));
    return v;
  }
  std::vector<std::string> strings(const std::string& key) {
    std::vector<std::string> v;
    toml::array out;
    if (const auto* n = node(key)) {
      const auto* a = n->as_array();
      if (!a) fail(key, fmt::format("expected a list of strings, got {}", type_name(*n)));
      for (const auto& e : *a) {
        if (!e.is_string()) fail(key, fmt::format("expected a list of strings, found {}", type_name(e)));
        v.push_back(e.as_string()->get());
        out.push_back(v.back());
      }
      set(key, std::move(out));
    }
    return v;
  }
  // A list of action sequences (each a list of vectors of dimension dim); absent: empty.
  std::vector<std::vector<Vector>> sequences(const std::string& key, int dim) {
    std::vector<std::vector<Vector>> v;
    const auto* n = node(key);
    if (!n) return v;
    const auto* a = n->as_array();
    if (!a) fail(key, fmt::format("expected a list of action sequences, got {}", type_name(*n)));
    toml::array out;
    for (std::size_t s = 0; s < a->size(); ++s) {
      const auto* seq = (*a)[s].as_array();
      if (!seq) fail(key, fmt::format("entry {} must be a list of actions", s));
      std::vector<Vector> actions;
      toml::array seq_out;
      for (std::size_t l = 0; l < seq->size(); ++l) {
        const auto* row = (*seq)[l].as_array();
        if (!row || row->size() != static_cast<std::size_t>(dim))
          fail(key, fmt::format("sequence {}, action {}: expected a list of {} numbers", s, l, dim));
        Vector x(dim);
        toml::array row_out;
        for (int k = 0; k < dim; ++k) {
          x[k] = as_number(key, (*row)[static_cast<std::size_t>(k)]);
          row_out.push_back(x[k]);
        }
        actions.push_back(x);
        seq_out.push_back(std::move(row_out));
      }
      v.push_back(std::move(actions));
      out.push_back(std::move(seq_out));
    }
    set(key, std::move(out));
    return v;
  }
  toml::table& resolved() { return resolved_; }

 private:
  double as_number(const std::string& key, const toml::node& n) const {
    double v;
    if (n.is_integer()) v = static_cast<double>(n.as_integer()->get());
    else if (n.is_floating_point()) v = n.as_floating_point()->get();
    else fail(key, fmt::format("expected a number, got {} ({})", type_name(n), show(n)));
    if (!std::isfinite(v)) fail(key, fmt::format("{} is not finite", v));
    return v;
  }
  template <class V>
  void set(const std::string& key, V&& value) {
    const auto dot = key.find('.');
    const std::string sec = key.substr(0, dot), name = key.substr(dot + 1);
    if (!resolved_.contains(sec)) resolved_.insert(sec, toml::table{});
    resolved_[sec].as_table()->insert_or_assign(name, std::forward<V>(value));
  }
  toml::table& t_;
  std::string source_;
  std::vector<std::string> overridden_;
  toml::table resolved_;
};

bool positive(double v) { return v > 0; }
bool open_unit(double v) { return v > 0 && v < 1; }
bool unit_interval(double v) { return v > 0 && v <= 1; }


// Walks the file's tables: every leaf must be a known key.
void check_known(const toml::table& t, const std::string& prefix, const std::string& source) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (v.is_table() && prefix.empty()) {
      const std::string sec(k.str());
      if (allowed_in(sec).empty()) throw Error(fmt::format("{}: unknown section [{}]", where(source, v.source()), sec));
      check_known(*v.as_table(), key, source);
      continue;
    }
    if (prefix.empty() && !allowed_in(key).empty())
      throw Error(fmt::format("{}: '{}' must be a section ([{}] with its keys), not a value", where(source, v.source()), key, key));
    if (!known(key)) {
      const std::string sec = key.substr(0, key.find('.'));
      const std::string allowed = allowed_in(sec);
      throw Error(fmt::format("{}: unknown key '{}'{}", where(source, v.source()), key,
                              allowed.empty() ? " (keys belong to a section such as [tree])"
                                              : fmt::format(" (known keys in [{}]: {})", sec, allowed)));
    }
  }
}

// Applies one --set key=value to the table; returns the key.
std::string apply_override(toml::table& t, const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos) throw Error(fmt::format("--set {}: expected key=value (e.g. --set belief.particles=300)", spec));
  std::string key = spec.substr(0, eq), value = spec.substr(eq + 1);
  key.erase(0, key.find_first_not_of(" \t"));
  key.erase(key.find_last_not_of(" \t") + 1);
  if (!known(key)) {
    const std::string sec = key.substr(0, key.find('.'));
    const std::string allowed = allowed_in(sec);
    throw Error(fmt::format("--set {}: unknown key '{}'{}", spec, key,
                            allowed.empty() ? "" : fmt::format(" (known keys in [{}]: {})", sec, allowed)));
  }
  toml::table holder;
  try {
    holder = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    holder = toml::table{};
    holder.insert("v", value);  // a bare word is a string
  }
  const auto dot = key.find('.');
  const std::string sec = key.substr(0, dot), name = key.substr(dot + 1);
  if (!t.contains(sec)) t.insert(sec, toml::table{});
  auto* section = t[sec].as_table();
  if (!section) throw Error(fmt::format("--set {}: '{}' is not a table in the config", spec, sec));
  section->insert_or_assign(name, std::move(*holder.get("v")));
  return key;
}

Vector vec_of(const std::vector<double>& v) {
  Vector x(static_cast<Eigen::Index>(v.size()));
  for (std::size_t k = 0; k < v.size(); ++k) x[static_cast<Eigen::Index>(k)] = v[k];
  return x;
}

// Peak memory of a run, an upper estimate: two levels of beliefs of both trees (each FilterStep
// holds the propagated set, the posterior and the log-likelihoods; the next level keeps the
// posteriors), the tree nodes, (b)'s replicates and the per-belief bounds, the samples.
double memory_estimate(const CharacterizationParams& p, int dim) {
  const double N = p.particles, d = dim, m = p.simplification.repetitions;
  const double K = static_cast<double>(p.simplification.n.size());
  double total_nodes = 0, widest = 0;
  for (int l = 0; l <= p.tree.horizon; ++l) {
    const double b = static_cast<double>(beliefs_at_depth(p.tree, l));
    total_nodes += b;
    widest = std::max(widest, b);
  }
  const double belief = 8.0 * (N * d + N);
  const double step = 2 * belief + 8.0 * N;
  double bytes = belief;                                   // the root
  bytes += 2 * widest * (step + belief);                   // one level's steps and the next beliefs
  bytes += 2 * total_nodes * (160 + 24 * d);               // tree nodes
  if (p.simplification.op == SimplificationOperator::kB) bytes += 2 * K * total_nodes * m * 8;
  if (p.bounds.kind != BoundKind::kClt) bytes += 2 * 2 * K * total_nodes * 8;
  const double pairs = static_cast<double>(beliefs_at_depth(p.tree, p.tree.horizon));
  bytes += K * pairs * (12 * 8 + 2 * m * 8);               // samples and replicates
  return bytes + 64.0 * 1024 * 1024;                       // the program itself
}

// Every branch below replaces it; RunConfig holds a Problem, which has no empty state.
Problem placeholder_problem() {
  return Problem{LinearGaussianMotion(1, 1.0), LinearGaussianObservation::identity(1, 1.0),
                 GaussianPrior(Vector::Zero(1), Matrix::Identity(1, 1)), RewardSpec::entropy(), ParticleFilterParams{},
                 "placeholder"};
}

RunConfig build(toml::table& t, const std::string& source, std::vector<std::string> overridden) {
  Reader r(t, source, std::move(overridden));
  RunConfig c(placeholder_problem());
  c.source = source;
  c.kind = r.str("scenario.kind", "beacons", {"beacons", "toy", "linear_gaussian"});
  const Scenario base = c.kind == "toy" ? toy_scenario() : beacon_scenario1();
  const CharacterizationParams& d = base.params;
  int dim = 2;

  // Models.
  if (c.kind == "beacons") {
    const std::string noise = r.str("scenario.noise", "capped", {"capped", "quadratic"});
    BeaconObservationParams bp;
    bp.w = r.number("scenario.w", 0.1, "finite and > 0", positive);
    bp.var_floor = r.number("scenario.obs_var_floor", 1e-4, "finite and > 0", positive);
    bp.law = noise == "capped" ? BeaconNoise::kCapped : BeaconNoise::kQuadratic;
    const double motion_var = r.number("scenario.motion_var", 0.1, "finite and > 0", positive);
    bp.beacons = r.vectors("scenario.beacons", beacon_layout(false), 2);
    if (bp.beacons.empty()) r.fail("scenario.beacons", "at least one beacon is required");
    const auto lo = r.numbers("scenario.prior_lo", {0, 0}, 2), hi = r.numbers("scenario.prior_hi", {1, 1}, 2);
    for (int k = 0; k < 2; ++k)
      if (!(lo[static_cast<std::size_t>(k)] < hi[static_cast<std::size_t>(k)]))
        r.fail("scenario.prior_hi", "must exceed scenario.prior_lo in every coordinate");
    c.beacons = bp.beacons;
    c.problem = Problem{LinearGaussianMotion(2, motion_var), BeaconObservation(bp), UniformBoxPrior(vec_of(lo), vec_of(hi)),
                        RewardSpec::entropy(), ParticleFilterParams{}, "beacons"};
  } else if (c.kind == "toy") {
    dim = 1;
    const double b = r.number("scenario.laplace_b", 0.3, "finite and > 0", positive);
    const double sv = r.number("scenario.sensor_var", 0.5, "finite and > 0", positive);
    const auto w = r.numbers("scenario.prior_weights", {0.6, 0.4});
    const auto mu = r.numbers("scenario.prior_means", {-2.0, -5.0}, w.size());
    const auto sd = r.numbers("scenario.prior_sds", {0.5, 1.0}, w.size());
    if (w.empty()) r.fail("scenario.prior_weights", "at least one mixture component is required");
    std::vector<GaussianMixturePrior::Component> comps;
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (!(w[i] > 0)) r.fail("scenario.prior_weights", fmt::format("entry {} must be > 0", i));
      if (!(sd[i] > 0)) r.fail("scenario.prior_sds", fmt::format("entry {} must be > 0", i));
      comps.push_back({w[i], vec_of({mu[i]}), sd[i]});
    }
    c.problem = Problem{LaplaceMotion(1, b), LinearGaussianObservation::identity(1, sv), GaussianMixturePrior(comps),
                        RewardSpec::mean_state(vec_of({-1.0})), ParticleFilterParams{}, "toy"};
  } else {  // linear_gaussian
    const double mv = r.number("scenario.motion_var", 0.1, "finite and > 0", positive);
    const double sv = r.number("scenario.sensor_var", 0.2, "finite and > 0", positive);
    const auto mean = r.numbers("scenario.prior_mean", {0.0, 0.0});
    if (mean.empty() || mean.size() > static_cast<std::size_t>(kMaxDim))
      r.fail("scenario.prior_mean", fmt::format("needs 1 to {} numbers", kMaxDim));
    dim = static_cast<int>(mean.size());
    const double pv = r.number("scenario.prior_var", 0.5, "finite and > 0", positive);
    c.problem = Problem{LinearGaussianMotion(dim, mv), LinearGaussianObservation::identity(dim, sv),
                        GaussianPrior(vec_of(mean), Matrix::Identity(dim, dim) * pv), RewardSpec::entropy(),
                        ParticleFilterParams{}, "linear_gaussian"};
  }
  const std::string reward =
      r.str("scenario.reward", c.kind == "toy" ? "mean_state" : "entropy", {"entropy", "mean_state", "goal_distance"});
  if (reward == "entropy") {
    c.problem.reward = RewardSpec::entropy();
    const std::string prec = r.str("scenario.reward_precision", "double", {"double", "float"});
    c.problem.reward.precision = prec == "double" ? KernelPrecision::kDouble : KernelPrecision::kFloat;
  } else {
    const std::vector<double> def = c.kind == "toy" ? std::vector<double>{-1.0} : std::vector<double>(static_cast<std::size_t>(dim), reward == "mean_state" ? 1.0 : 0.0);
    const auto v = r.numbers("scenario.reward_vector", def, static_cast<std::size_t>(dim));
    c.problem.reward = reward == "mean_state" ? RewardSpec::mean_state(vec_of(v)) : RewardSpec::goal_distance(vec_of(v));
  }

  // Tree and policies.
  CharacterizationParams& p = c.params;
  p.particles = static_cast<int>(r.integer("belief.particles", d.particles, 2, 2147483647));
  p.tree.horizon = static_cast<int>(r.integer("tree.horizon", d.tree.horizon, 1, 100000));
  p.tree.root_observations = static_cast<int>(r.integer("tree.root_observations", d.tree.root_observations, 1, 2147483647));
  p.tree.dwindle = r.number("tree.dwindle", d.tree.dwindle, "finite and > 0", positive);
  p.tree.beliefs_per_observation = static_cast<int>(r.integer("tree.beliefs_per_observation", 1, 1, 1000000));
  const std::vector<Vector> def_pi = c.kind == "linear_gaussian"
                                         ? std::vector<Vector>(static_cast<std::size_t>(p.tree.horizon), Vector::Unit(dim, 0))
                                         : base.pi.actions();
  const std::vector<Vector> def_pi2 = c.kind == "linear_gaussian"
                                          ? std::vector<Vector>(static_cast<std::size_t>(p.tree.horizon), Vector::Unit(dim, dim > 1 ? 1 : 0) * 0.5)
                                          : base.pi_prime.actions();
  const auto pi = r.vectors("policy.pi", def_pi, dim);
  const auto pi2 = r.vectors("policy.pi_prime", def_pi2, dim);
  for (const auto& [key, seq] : {std::pair{"policy.pi", &pi}, std::pair{"policy.pi_prime", &pi2}}) {
    if (static_cast<int>(seq->size()) != p.tree.horizon)
      r.fail(key, fmt::format("has {} actions but tree.horizon = {}: one action per depth", seq->size(), p.tree.horizon));
  }
  c.pi = Policy::open_loop(pi, "pi");
  c.pi_prime = Policy::open_loop(pi2, "pi_prime");

  // Simplification, bounds, characterization.
  const std::string op = r.str("simplification.operator", "a", {"a", "b"});
  p.simplification.op = op == "a" ? SimplificationOperator::kA : SimplificationOperator::kB;
  std::vector<long long> def_n(d.simplification.n.begin(), d.simplification.n.end());
  const auto ns = r.integers("simplification.n", def_n);
  if (ns.empty()) r.fail("simplification.n", "needs at least one level");
  p.simplification.n.clear();
  for (std::size_t i = 0; i < ns.size(); ++i) {
    if (ns[i] < 2 || ns[i] > p.particles)
      r.fail("simplification.n", fmt::format("entry {} is {}; each n must be in [2, belief.particles = {}]", i, ns[i], p.particles));
    // The same level twice would only compute it twice (its draws depend on n, not on its place).
    for (std::size_t j = 0; j < i; ++j)
      if (ns[j] == ns[i])
        r.fail("simplification.n", fmt::format("entry {} is {}, the same level as entry {}; each n may appear only once", i, ns[i], j));
    p.simplification.n.push_back(static_cast<int>(ns[i]));
  }
  p.simplification.repetitions = static_cast<int>(r.integer("simplification.repetitions", d.simplification.repetitions, 2, 1000000));
  const std::string bk = r.str("bounds.kind", "clt", {"clt", "minmax", "entropy_analytic"});
  p.bounds.kind = bk == "clt" ? BoundKind::kClt : bk == "minmax" ? BoundKind::kMinMax : BoundKind::kEntropyAnalytic;
  p.bounds.alpha = r.number("bounds.alpha", d.bounds.alpha, "in (0, 1)", open_unit);
  if (r.has("bounds.z") || (d.bounds.z && c.kind == "beacons")) {
    p.bounds.z = r.number("bounds.z", d.bounds.z.value_or(2.56), "finite and > 0", positive);
  } else {
    p.bounds.z.reset();
  }
  p.delta_step = r.number("characterization.delta_step", d.delta_step, "finite and > 0", positive);
  const std::string rs = r.str("filter.resampling", "always", {"always", "ess"});
  c.problem.filter.resampling = rs == "always" ? ParticleFilterParams::Resampling::kAlways
                                               : ParticleFilterParams::Resampling::kWhenEssBelow;
  c.problem.filter.ess_fraction = r.number("filter.ess_fraction", 0.5, "in (0, 1]", unit_interval);
  p.seed = static_cast<std::uint64_t>(r.integer("run.seed", 1, 0, std::numeric_limits<long long>::max()));
  p.threads = static_cast<int>(r.integer("run.threads", 0, 0, 4096));


  // Cross-checks that need several keys.
  if (p.tree.root_observations > p.particles)
    r.fail("tree.root_observations", fmt::format("exceeds belief.particles = {}: observations are drawn without replacement", p.particles));
  if (p.bounds.kind == BoundKind::kMinMax && c.problem.reward.kind != RewardSpec::Kind::kMeanState)
    r.fail("bounds.kind", "minmax bounds hold for scenario.reward = \"mean_state\" only");
  if (p.bounds.kind == BoundKind::kEntropyAnalytic && c.problem.reward.kind != RewardSpec::Kind::kEntropy)
    r.fail("bounds.kind", "entropy_analytic bounds hold for scenario.reward = \"entropy\" only");

  // Decision: the candidates and [decision].
  const auto seqs = r.sequences("policy.candidates", dim);
  const auto names = r.strings("policy.names");
  for (std::size_t k = 0; k < seqs.size(); ++k) {
    if (static_cast<int>(seqs[k].size()) != p.tree.horizon)
      r.fail("policy.candidates", fmt::format("candidate {} has {} actions but tree.horizon = {}", k, seqs[k].size(), p.tree.horizon));
    c.candidates.push_back(Policy::open_loop(seqs[k], k < names.size() ? names[k] : fmt::format("candidate{}", k)));
  }
  if (r.has("policy.closed_loop_goal")) {
    const auto goal = vec_of(r.numbers("policy.closed_loop_goal", {}, static_cast<std::size_t>(dim)));
    const double step = r.number("policy.closed_loop_step", 1.0, "finite and > 0", positive);
    // Closed loop: head for the goal from the belief's mean, at most `step` per action.
    c.candidates.push_back(Policy::closed_loop(
        [goal, step](const ParticleBelief& b, int) -> Vector {
          const Vector d = goal - b.mean();
          const double len = d.norm();
          return len > step ? Vector(d * (step / len)) : d;
        },
        dim, seqs.size() + 1 <= names.size() ? names[seqs.size()] : "goal-seeking (closed loop)", p.tree.horizon));
  }
  if (c.candidates.empty()) c.candidates = {c.pi, c.pi_prime};
  if (c.candidates.size() < 2) r.fail("policy.candidates", "decide needs at least 2 candidates (with the closed-loop one)");
  DecisionParams& dp = c.decision;
  dp.seed = p.seed;
  dp.particles = p.particles;
  dp.tree = p.tree;
  dp.op = p.simplification.op;
  dp.repetitions = p.simplification.repetitions;
  dp.bounds = p.bounds;
  dp.threads = p.threads;
  std::vector<long long> def_levels(p.simplification.n.begin(), p.simplification.n.end());
  std::sort(def_levels.begin(), def_levels.end());
  def_levels.erase(std::unique(def_levels.begin(), def_levels.end()), def_levels.end());
  const auto levels = r.integers("decision.levels", def_levels);
  if (levels.empty()) r.fail("decision.levels", "needs at least one level");
  dp.levels.clear();
  for (std::size_t i = 0; i < levels.size(); ++i) {
    if (levels[i] < 2 || levels[i] > p.particles)
      r.fail("decision.levels", fmt::format("entry {} is {}; each n must be in [2, belief.particles = {}]", i, levels[i], p.particles));
    if (i > 0 && levels[i] <= levels[i - 1]) r.fail("decision.levels", "must be strictly increasing (cheapest first)");
    dp.levels.push_back(static_cast<int>(levels[i]));
  }
  const std::string proj = r.str("decision.projection", "expectation", {"expectation", "cvar"});
  dp.projection = proj == "expectation" ? Projection::kExpectation : Projection::kCvar;
  dp.cvar_level = r.number("decision.cvar_level", 0.1, "in (0, 1]", unit_interval);
  dp.delta = r.number("decision.delta", 1.0, "finite and >= 0", [](double v) { return v >= 0; });
  dp.risk = r.number("decision.risk", 0.1, "in (0, 1)", open_unit);

  c.memory_estimate_bytes = memory_estimate(p, c.problem.prior.dim());

  // The resolved configuration, in schema order.
  toml::table& res = r.resolved();
  std::ostringstream tml, js;
  tml << res;
  js << toml::json_formatter{res};
  c.resolved_toml = tml.str();
  c.resolved_json = js.str();
  toml::table fp = res;
  if (auto* run = fp["run"].as_table()) run->erase("threads");
  std::ostringstream f;
  f << fp;
  c.fingerprint = f.str();
  return c;
}

RunConfig parse_impl(toml::table t, const std::string& source, const std::vector<std::string>& overrides) {
  check_known(t, "", source);
  std::vector<std::string> keys;
  for (const auto& o : overrides) keys.push_back(apply_override(t, o));
  return build(t, source, std::move(keys));
}

}  // namespace

const std::vector<std::string>& config_keys() { return kKeys; }

RunConfig parse_config(std::string_view text, const std::string& source, const std::vector<std::string>& overrides) {
  toml::table t;
  try {
    t = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw Error(fmt::format("{}:{}:{}: not valid TOML: {}", source, e.source().begin.line, e.source().begin.column,
                            e.description()));
  }
  return parse_impl(std::move(t), source, overrides);
}

RunConfig load_config(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open the config file (missing or unreadable)", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw Error(fmt::format("{}: the config file is empty", path));
  return parse_config(text, path, overrides);
}

}  // namespace ploss
