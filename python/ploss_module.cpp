// The Python bindings of ploss: the compiled part of the `ploss` package (`ploss._ploss`).
//
// Conventions (docs/PYTHON.md):
// - arrays in and out are numpy float64: a belief's particles are (N, d), its weights (N,),
//   states / actions / observations (d,), matrices (d, d); what comes out is always a fresh copy;
// - choices that the configs spell as strings ("a", "clt", "capped", ...) are strings here too;
// - ploss::Error (bad input) becomes ValueError with the library's message;
// - long computations release the GIL; Python callbacks (closed-loop policies, custom rewards,
//   progress) take it back for the call, from whichever OpenMP thread calls them, and an
//   exception a callback raises comes out of the computation unchanged; Ctrl-C stops a run or a
//   decision between work items (KeyboardInterrupt).
#include <fmt/format.h>
#include <omp.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/parallel.hpp"
#include "ploss/ploss.hpp"

namespace py = pybind11;
using namespace ploss;

namespace {

// ---------------------------------------------------------------------------------------------
// numpy <-> Eigen

using DArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) s += (k ? ", " : "") + std::to_string(a.shape(k));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string type_name(const py::handle& h) { return py::str(py::type::handle_of(h).attr("__name__")); }

DArray as_array(const py::handle& h, const std::string& what) {
  if (h.is_none()) throw Error(what + ": expected an array of numbers, got None");
  DArray a = DArray::ensure(h);
  if (!a) throw Error(fmt::format("{}: expected an array of numbers, got {}", what, type_name(h)));
  return a;
}

// A state, action or observation: a scalar or an array of shape (d,), 1 <= d <= kMaxDim.
Vector to_vector(const py::handle& h, const std::string& what) {
  const DArray a = as_array(h, what);
  if (a.ndim() > 1) throw Error(fmt::format("{}: expected a vector of shape (d,), got shape {}", what, shape_of(a)));
  const auto n = static_cast<int>(a.size());
  if (n < 1 || n > kMaxDim) throw Error(fmt::format("{}: the dimension must be in [1, {}], got {}", what, kMaxDim, n));
  Vector v(n);
  for (int k = 0; k < n; ++k) v[k] = a.data()[k];
  return v;
}

// An (N, d) array: particles, beacons, action sequences, mixture means.
Eigen::MatrixXd to_rows(const py::handle& h, const std::string& what, const char* shape = "(N, d)") {
  const DArray a = as_array(h, what);
  if (a.ndim() != 2)
    throw Error(fmt::format("{}: expected an array of shape {}, got shape {}{}", what, shape, shape_of(a),
                            a.ndim() == 1 ? " (for 1-D states use x[:, None])" : ""));
  const auto rows = a.shape(0), cols = a.shape(1);
  if (rows < 1) throw Error(fmt::format("{}: expected at least one row, got shape {}", what, shape_of(a)));
  if (cols < 1 || cols > kMaxDim)
    throw Error(fmt::format("{}: the dimension d must be in [1, {}], got shape {}", what, kMaxDim, shape_of(a)));
  Eigen::MatrixXd m(rows, cols);
  const auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < rows; ++i)
    for (py::ssize_t k = 0; k < cols; ++k) m(i, k) = r(i, k);
  return m;
}

// A small square matrix (covariances, sensor matrices): at most kMaxDim x kMaxDim.
Matrix to_matrix(const py::handle& h, const std::string& what) {
  const DArray a = as_array(h, what);
  if (a.ndim() != 2) throw Error(fmt::format("{}: expected a 2-D array, got shape {}", what, shape_of(a)));
  const auto rows = a.shape(0), cols = a.shape(1);
  if (rows < 1 || rows > kMaxDim || cols < 1 || cols > kMaxDim)
    throw Error(fmt::format("{}: each side must be in [1, {}], got shape {}", what, kMaxDim, shape_of(a)));
  Matrix m(rows, cols);
  const auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < rows; ++i)
    for (py::ssize_t k = 0; k < cols; ++k) m(i, k) = r(i, k);
  return m;
}

// An (N,) array of doubles; `expected` < 0: any length >= 1.
Eigen::VectorXd to_values(const py::handle& h, const std::string& what, Eigen::Index expected = -1) {
  const DArray a = as_array(h, what);
  if (a.ndim() != 1) throw Error(fmt::format("{}: expected an array of shape (N,), got shape {}", what, shape_of(a)));
  if (expected >= 0 && a.shape(0) != expected)
    throw Error(fmt::format("{}: expected shape ({},), got shape {}", what, expected, shape_of(a)));
  if (a.shape(0) < 1) throw Error(what + ": expected at least one value");
  Eigen::VectorXd v(a.shape(0));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) v[i] = a.data()[i];
  return v;
}

std::vector<double> to_doubles(const py::handle& h, const std::string& what) {
  const Eigen::VectorXd v = to_values(h, what);
  return {v.data(), v.data() + v.size()};
}

// Integer indices (a 1-D array of an integer dtype or a list of ints).
std::vector<int> to_indices(const py::handle& h, const std::string& what) {
  py::array a = py::array::ensure(h);
  if (!a) throw Error(fmt::format("{}: expected an array of integers, got {}", what, type_name(h)));
  if (a.ndim() != 1) throw Error(fmt::format("{}: expected a 1-D array of integers, got shape {}", what, shape_of(a)));
  const char kind = a.dtype().kind();
  if (kind != 'i' && kind != 'u' && !(a.size() == 0))
    throw Error(fmt::format("{}: expected integers, got dtype {}", what, std::string(py::str(a.dtype()))));
  const auto ints = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(a);
  std::vector<int> out(static_cast<std::size_t>(ints.size()));
  for (py::ssize_t i = 0; i < ints.size(); ++i) {
    const long long v = ints.data()[i];
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      throw Error(fmt::format("{}: index {} = {} is out of range", what, i, v));
    out[static_cast<std::size_t>(i)] = static_cast<int>(v);
  }
  return out;
}

template <class Derived>
py::array_t<double> to_numpy(const Eigen::MatrixBase<Derived>& m) {
  if constexpr (Derived::ColsAtCompileTime == 1) {
    py::array_t<double> a(static_cast<py::ssize_t>(m.rows()));
    auto r = a.template mutable_unchecked<1>();
    for (Eigen::Index i = 0; i < m.rows(); ++i) r(i) = m(i, 0);
    return a;
  } else {
    py::array_t<double> a(
        std::vector<py::ssize_t>{static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
    auto r = a.template mutable_unchecked<2>();
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      for (Eigen::Index k = 0; k < m.cols(); ++k) r(i, k) = m(i, k);
    return a;
  }
}
py::array_t<double> vec_numpy(const Vector& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) a.mutable_data()[i] = v[i];
  return a;
}
py::array_t<double> values_numpy(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}
py::array_t<double> rows_numpy(const std::vector<Vector>& rows) {
  const auto d = rows.empty() ? 0 : rows.front().size();
  py::array_t<double> a(std::vector<py::ssize_t>{static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(d)});
  auto r = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (Eigen::Index k = 0; k < d; ++k) r(static_cast<py::ssize_t>(i), k) = rows[i][k];
  return a;
}
std::vector<Vector> rows_of(const Eigen::MatrixXd& m) {
  std::vector<Vector> out;
  for (Eigen::Index i = 0; i < m.rows(); ++i) out.push_back(m.row(i).transpose());
  return out;
}

// ---------------------------------------------------------------------------------------------
// Strings for the library's enums (the configs' spellings)

SimplificationOperator parse_operator(const std::string& s) {
  if (s == "a") return SimplificationOperator::kA;
  if (s == "b") return SimplificationOperator::kB;
  throw Error(fmt::format("simplification operator: expected 'a' or 'b', got '{}'", s));
}
std::string operator_name(SimplificationOperator op) { return op == SimplificationOperator::kA ? "a" : "b"; }

BoundKind parse_bound_kind(const std::string& s) {
  if (s == "clt") return BoundKind::kClt;
  if (s == "minmax") return BoundKind::kMinMax;
  if (s == "entropy_analytic") return BoundKind::kEntropyAnalytic;
  throw Error(fmt::format("bounds kind: expected 'clt', 'minmax' or 'entropy_analytic', got '{}'", s));
}

Projection parse_projection(const std::string& s) {
  if (s == "expectation") return Projection::kExpectation;
  if (s == "cvar") return Projection::kCvar;
  throw Error(fmt::format("projection: expected 'expectation' or 'cvar', got '{}'", s));
}
std::string projection_name(Projection p) { return p == Projection::kExpectation ? "expectation" : "cvar"; }

BeaconNoise parse_noise(const std::string& s) {
  if (s == "capped") return BeaconNoise::kCapped;
  if (s == "quadratic") return BeaconNoise::kQuadratic;
  throw Error(fmt::format("beacon noise law: expected 'capped' or 'quadratic', got '{}'", s));
}

using Resampling = ParticleFilterParams::Resampling;
Resampling parse_resampling(const std::string& s) {
  if (s == "always") return Resampling::kAlways;
  if (s == "when_ess_below") return Resampling::kWhenEssBelow;
  throw Error(fmt::format("resampling: expected 'always' or 'when_ess_below', got '{}'", s));
}

KernelPrecision parse_precision(const std::string& s) {
  if (s == "double") return KernelPrecision::kDouble;
  if (s == "float") return KernelPrecision::kFloat;
  throw Error(fmt::format("precision: expected 'double' or 'float', got '{}'", s));
}

// ---------------------------------------------------------------------------------------------
// Python callables called from C++ threads

// A Python object shared by C++ copies (std::function, Policy, RewardSpec) without touching its
// reference count: copies and destructions may happen on threads without the GIL; the last one
// takes the GIL to release it.
std::shared_ptr<py::object> share(py::object o) {
  return {new py::object(std::move(o)), [](py::object* p) {
            if (Py_IsInitialized()) {
              py::gil_scoped_acquire gil;
              delete p;
            } else {
              (void)p->release();  // the interpreter is gone: nothing to release
              delete p;
            }
          }};
}

// The GIL for a callback from one of the library's threads. pybind11 creates a Python thread state
// for a thread that Python does not know and deletes it when the call returns; here the first
// call on a thread keeps it for the thread's later calls (OpenMP's threads are pooled), which
// saves its creation on every call.
class CallbackGil {
 public:
  CallbackGil() {
    thread_local bool kept = false;
    if (!kept) {
      gil_.inc_ref();
      kept = true;
    }
  }

 private:
  py::gil_scoped_acquire gil_;
};

Policy py_closed_loop(py::object fn, int action_dim, std::string name, int horizon) {
  if (!PyCallable_Check(fn.ptr())) throw py::type_error("Policy.closed_loop: fn must be callable");
  auto f = share(std::move(fn));
  return Policy::closed_loop(
      [f](const ParticleBelief& b, int depth) -> Vector {
        CallbackGil gil;
        const py::object a = (*f)(b, depth);  // b is copied into the Python object
        return to_vector(a, "policy action");
      },
      action_dim, std::move(name), horizon);
}

RewardSpec py_custom_reward(py::object fn) {
  auto f = share(std::move(fn));
  return RewardSpec::custom_reward([f](const FilterStep& step) -> double {
    CallbackGil gil;
    return (*f)(step).cast<double>();
  });
}

// Progress callback + Ctrl-C for a long computation that runs without the GIL.
class Interruptible {
 public:
  explicit Interruptible(py::object progress) : progress_(std::move(progress)) {}
  ProgressFn fn() {
    return [this](const std::string& phase, long long done, long long total) {
      if (cancel_.load()) return;
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) {
        pending_ = std::make_unique<py::error_already_set>();
        cancel_.store(true);
        return;
      }
      if (!progress_.is_none()) {
        try {
          progress_(phase, done, total);
        } catch (py::error_already_set& e) {
          pending_ = std::make_unique<py::error_already_set>(std::move(e));
          cancel_.store(true);
        }
      }
    };
  }
  const std::atomic<bool>* flag() const { return &cancel_; }
  // After Cancelled, with the GIL held: the exception that stopped the run.
  [[noreturn]] void rethrow() {
    if (pending_) {
      py::error_already_set e = std::move(*pending_);
      pending_.reset();
      throw e;
    }
    PyErr_SetString(PyExc_KeyboardInterrupt, "interrupted");
    throw py::error_already_set();
  }

 private:
  py::object progress_;
  std::atomic<bool> cancel_{false};
  std::unique_ptr<py::error_already_set> pending_;
};

// Sets OpenMP's default thread count for a call when threads > 0 (as the CLI does for a run).
class ThreadScope {
 public:
  explicit ThreadScope(int threads) : saved_(omp_get_max_threads()), set_(threads > 0) {
    if (set_) omp_set_num_threads(threads);
  }
  ~ThreadScope() {
    if (set_) omp_set_num_threads(saved_);
  }
  ThreadScope(const ThreadScope&) = delete;
  ThreadScope& operator=(const ThreadScope&) = delete;

 private:
  int saved_;
  bool set_;
};

// ---------------------------------------------------------------------------------------------
// Models from Python objects

AnyTransition to_transition(const py::handle& h) {
  if (py::isinstance<LinearGaussianMotion>(h)) return h.cast<LinearGaussianMotion>();
  if (py::isinstance<LaplaceMotion>(h)) return h.cast<LaplaceMotion>();
  if (py::isinstance<AnyTransition>(h)) return h.cast<AnyTransition>();
  if (py::isinstance<Problem>(h)) return h.cast<const Problem&>().transition;
  throw py::type_error(fmt::format(
      "motion: expected LinearGaussianMotion, LaplaceMotion, TransitionModel or Problem, got {}", type_name(h)));
}

AnyObservation to_observation(const py::handle& h) {
  if (py::isinstance<BeaconObservation>(h)) return h.cast<BeaconObservation>();
  if (py::isinstance<LinearGaussianObservation>(h)) return h.cast<LinearGaussianObservation>();
  if (py::isinstance<AnyObservation>(h)) return h.cast<AnyObservation>();
  if (py::isinstance<Problem>(h)) return h.cast<const Problem&>().observation;
  throw py::type_error(
      fmt::format("sensor: expected BeaconObservation, LinearGaussianObservation, ObservationModel or Problem, got {}",
                  type_name(h)));
}

AnyPrior to_prior(const py::handle& h) {
  if (py::isinstance<UniformBoxPrior>(h)) return h.cast<UniformBoxPrior>();
  if (py::isinstance<GaussianPrior>(h)) return h.cast<GaussianPrior>();
  if (py::isinstance<GaussianMixturePrior>(h)) return h.cast<GaussianMixturePrior>();
  if (py::isinstance<AnyPrior>(h)) return h.cast<AnyPrior>();
  throw py::type_error(fmt::format(
      "prior: expected UniformBoxPrior, GaussianPrior, GaussianMixturePrior or Prior, got {}", type_name(h)));
}

rng::Stream make_stream(std::uint64_t seed, rng::Purpose purpose, const std::vector<std::uint64_t>& ids) {
  if (ids.size() > 4) throw Error(fmt::format("Stream: at most 4 ids, got {}", ids.size()));
  rng::StreamKey k;
  k.seed = seed;
  k.purpose = purpose;
  for (std::size_t i = 0; i < ids.size(); ++i) k.ids[i] = ids[i];
  return rng::Stream(k);
}

rng::Purpose to_purpose(const py::handle& h) {
  if (py::isinstance<rng::Purpose>(h)) return h.cast<rng::Purpose>();
  if (py::isinstance<py::int_>(h)) {
    const long long v = h.cast<long long>();
    if (v < 0 || v > std::numeric_limits<std::uint32_t>::max())
      throw Error(fmt::format("Stream: purpose {} out of range [0, 2^32)", v));
    return static_cast<rng::Purpose>(static_cast<std::uint32_t>(v));
  }
  throw py::type_error(fmt::format("Stream: purpose must be a Purpose or an int, got {}", type_name(h)));
}

// ---------------------------------------------------------------------------------------------
// Results as dicts of numpy columns

const char* kSampleColumns[] = {"n",        "pair", "g", "g_prime", "g_simpl", "g_simpl_prime", "se",
                                "se_prime", "l",    "u", "l_prime", "u_prime", "loss",          "loss_bound"};

py::dict samples_of(const std::vector<const LevelResult*>& levels) {
  std::size_t rows = 0;
  for (const auto* lv : levels) rows += lv->pairs.size();
  const auto R = static_cast<py::ssize_t>(rows);
  py::array_t<std::int64_t> n(R), pair(R);
  std::vector<py::array_t<double>> cols;
  for (int k = 0; k < 12; ++k) cols.emplace_back(R);
  std::size_t row = 0;
  for (const auto* lv : levels) {
    for (std::size_t i = 0; i < lv->pairs.size(); ++i, ++row) {
      const PairSample& p = lv->pairs[i];
      n.mutable_data()[row] = lv->n;
      pair.mutable_data()[row] = static_cast<std::int64_t>(i);
      const double v[12] = {p.g, p.g_prime, p.g_simpl, p.g_simpl_prime, p.se,   p.se_prime,
                            p.l, p.u,       p.l_prime, p.u_prime,       p.loss, p.loss_bound};
      for (int k = 0; k < 12; ++k) cols[static_cast<std::size_t>(k)].mutable_data()[row] = v[k];
    }
  }
  py::dict d;
  d["n"] = n;
  d["pair"] = pair;
  for (int k = 0; k < 12; ++k) d[kSampleColumns[k + 2]] = cols[static_cast<std::size_t>(k)];
  return d;
}

py::dict curves_of(const std::vector<const LevelResult*>& levels) {
  std::size_t rows = 0;
  for (const auto* lv : levels) rows += lv->tdf.delta.size();
  const auto R = static_cast<py::ssize_t>(rows);
  py::array_t<std::int64_t> n(R);
  py::array_t<double> delta(R), pl(R), pb(R), beta(R);
  std::size_t row = 0;
  for (const auto* lv : levels) {
    for (std::size_t k = 0; k < lv->tdf.delta.size(); ++k, ++row) {
      n.mutable_data()[row] = lv->n;
      delta.mutable_data()[row] = lv->tdf.delta[k];
      pl.mutable_data()[row] = lv->tdf.ploss_tdf[k];
      pb.mutable_data()[row] = lv->tdf.pbloss_tdf[k];
      beta.mutable_data()[row] = lv->tdf.beta[k];
    }
  }
  py::dict d;
  d["n"] = n;
  d["delta"] = delta;
  d["ploss_tdf"] = pl;
  d["pbloss_tdf"] = pb;
  d["beta"] = beta;
  return d;
}

py::dict counters_dict(const FilterCounters& c) {
  py::dict d;
  d["updates"] = c.updates;
  d["resampled"] = c.resampled;
  d["likelihood_underflow"] = c.likelihood_underflow;
  d["no_support"] = c.no_support;
  d["ess_collapse"] = c.ess_collapse;
  d["variance_floor"] = c.variance_floor;
  return d;
}

py::dict row_of(const LevelResult& l, double time_original_s) {
  py::dict r;
  r["n"] = l.n;
  r["delta_star"] = l.delta_star;
  r["ploss_tdf_half"] = l.ploss_tdf_half;
  r["pbloss_tdf_half"] = l.pbloss_tdf_half;
  r["beta_half"] = l.beta_half;
  r["ploss_tdf_star"] = l.ploss_tdf_star;
  r["pbloss_tdf_star"] = l.pbloss_tdf_star;
  r["beta_star"] = l.beta_star;
  r["ploss_tdf_zero"] = l.ploss_tdf_zero;
  r["pbloss_tdf_zero"] = l.pbloss_tdf_zero;
  r["beta_zero"] = l.beta_zero;
  r["coverage"] = l.coverage;
  r["coverage_prime"] = l.coverage_prime;
  r["bound_dominates"] = l.bound_dominates;
  r["time_original_s"] = time_original_s;
  r["time_simplified_s"] = l.time_simplified_s;
  r["time_bounds_s"] = l.time_bounds_s;
  r["speedup_predicted"] = l.speedup_predicted;
  r["speedup_measured"] = l.speedup_measured;
  return r;
}

std::vector<const LevelResult*> all_levels(const Characterization& c) {
  std::vector<const LevelResult*> out;
  for (const auto& l : c.levels) out.push_back(&l);
  return out;
}

// ---------------------------------------------------------------------------------------------
// The long computations

Characterization run_characterization(const Problem& problem, const Policy& pi, const Policy& pi_prime,
                                      const CharacterizationParams& params, py::object progress) {
  Interruptible intr(std::move(progress));
  Characterization c;
  bool cancelled = false;
  {
    py::gil_scoped_release nogil;
    ThreadScope threads(params.threads);
    CharacterizationRun run(problem, pi, pi_prime, params);
    run.set_progress(intr.fn());
    run.set_cancel_flag(intr.flag());
    try {
      run.run_all();
      c = run.result();
    } catch (const Cancelled&) {
      cancelled = true;
    }
  }
  if (cancelled) intr.rethrow();
  return c;
}

Decision run_decision(const Problem& problem, const std::vector<Policy>& candidates, const DecisionParams& params,
                      py::object progress) {
  Interruptible intr(std::move(progress));
  Decision d;
  bool cancelled = false;
  {
    py::gil_scoped_release nogil;
    ThreadScope threads(params.threads);
    try {
      d = decide(problem, candidates, params, intr.fn(), intr.flag());
    } catch (const Cancelled&) {
      cancelled = true;
    }
  }
  if (cancelled) intr.rethrow();
  return d;
}

FilterStep make_step(const ParticleBelief& prior, const ParticleBelief& posterior, const py::handle& action,
                     const py::handle& observation, const py::handle& log_likelihood, const py::handle& log_evidence) {
  if (prior.size() != posterior.size() || prior.dim() != posterior.dim())
    throw Error(fmt::format("FilterStep: prior ({} x {}) and posterior ({} x {}) must have the same shape",
                            prior.size(), prior.dim(), posterior.size(), posterior.dim()));
  FilterStep s;
  s.prior = prior;
  s.posterior = posterior;
  s.action = to_vector(action, "FilterStep: action");
  s.observation = to_vector(observation, "FilterStep: observation");
  s.log_likelihood = to_values(log_likelihood, "FilterStep: log_likelihood", posterior.size());
  for (Eigen::Index j = 0; j < s.log_likelihood.size(); ++j)
    if (std::isnan(s.log_likelihood[j]) || s.log_likelihood[j] == std::numeric_limits<double>::infinity())
      throw Error(fmt::format("FilterStep: log_likelihood[{}] is {} (must be finite or -inf)", j, s.log_likelihood[j]));
  if (log_evidence.is_none()) {
    const Eigen::VectorXd t = prior.log_weights() + s.log_likelihood;
    s.log_evidence = log_sum_exp(t);
  } else {
    s.log_evidence = log_evidence.cast<double>();
  }
  s.report.posterior_ess = posterior.ess();
  s.report.max_log_likelihood = s.log_likelihood.maxCoeff();
  return s;
}

void check_step_motion(const FilterStep& step, const AnyTransition& motion, const char* where) {
  if (step.prior.dim() != motion.state_dim())
    throw Error(fmt::format("{}: the step's states have dimension {} but the motion model's {}", where,
                            step.prior.dim(), motion.state_dim()));
  if (step.action.size() != motion.state_dim())
    throw Error(fmt::format("{}: the step's action has dimension {} but the motion model's states {}", where,
                            step.action.size(), motion.state_dim()));
}

// Attribute-setting constructor: T(**fields), each field as its property.
template <class T>
std::unique_ptr<T> from_kwargs(const py::kwargs& kw, const char* name) {
  auto p = std::make_unique<T>();
  py::object o = py::cast(p.get(), py::return_value_policy::reference);
  for (auto item : kw) {
    const std::string key = py::str(item.first);
    if (key.starts_with("_") || !py::hasattr(o, key.c_str()))
      throw py::type_error(fmt::format("{}: unknown field '{}'", name, key));
    py::setattr(o, key.c_str(), item.second);
  }
  return p;
}

const char* pyb(bool b) { return b ? "True" : "False"; }

std::string list_str(const std::vector<int>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return s + "]";
}

}  // namespace

PYBIND11_MODULE(_ploss, m) {
  m.doc() =
      "ploss: simplified decision making under uncertainty with online guarantees (PLoss / PbLoss).\n\n"
      "The compiled part of the `ploss` package; import `ploss`, not this module. docs/PYTHON.md has the guide.";
  m.attr("__version__") = kVersion;
  m.attr("git_revision") = kGitRevision;
  m.attr("MAX_DIM") = kMaxDim;

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const Cancelled& e) {
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    }
  });

  m.def("max_threads", &omp_get_max_threads, "OpenMP's default number of threads (what threads = 0 uses).");
  m.def(
      "set_max_threads",
      [](int n) {
        if (n < 1) throw Error(fmt::format("set_max_threads: n must be >= 1, got {}", n));
        omp_set_num_threads(n);
      },
      py::arg("n"),
      "Sets OpenMP's default number of threads for later calls from this thread (results do not depend on "
      "it).");

  // ----------------------------------------------------------------------------------- rng
  py::enum_<rng::Purpose>(m, "Purpose",
                          "What a random stream is for; distinct purposes give independent streams for the same seed "
                          "and ids. The values are part of the reproducibility contract (rng/stream.hpp).")
      .value("TEST", rng::Purpose::kTest, "tests")
      .value("PRIOR", rng::Purpose::kPrior, "root belief particles")
      .value("RESAMPLE", rng::Purpose::kResample, "resampler offsets")
      .value("TRANSITION", rng::Purpose::kTransition, "motion noise (the particle filter's stream)")
      .value("OBSERVATION", rng::Purpose::kObservation, "observation noise")
      .value("TREE_DRAW", rng::Purpose::kTreeDraw, "states that generate tree observations")
      .value("SUBSAMPLE", rng::Purpose::kSubsample, "simplification subsets")
      .value("REPLICATE", rng::Purpose::kReplicate, "simplified replicates")
      .value("USER", rng::Purpose::kUser, "first value free for users' own models");

  py::class_<rng::Stream>(m, "Stream",
                          "A counter-based random stream (Philox4x64-10) keyed by (seed, purpose, ids): the k-th draw "
                          "is a pure function of the key, the same bits on every machine and thread count.")
      .def(py::init([](std::uint64_t seed, const py::object& purpose, const std::vector<std::uint64_t>& ids) {
             return make_stream(seed, to_purpose(purpose), ids);
           }),
           py::arg("seed"), py::arg("purpose") = rng::Purpose::kTest, py::arg("ids") = std::vector<std::uint64_t>{},
           "Stream(seed, purpose=Purpose.TEST, ids=()): at most 4 ids, ids[0] < 2**32.")
      .def_property_readonly(
          "key",
          [](const rng::Stream& s) {
            const auto& k = s.key();
            return py::make_tuple(k.seed, static_cast<std::uint32_t>(k.purpose),
                                  py::make_tuple(k.ids[0], k.ids[1], k.ids[2], k.ids[3]));
          },
          "(seed, purpose as int, (id0, id1, id2, id3)).")
      .def("next_u64", &rng::Stream::next_u64, "The next 64 uniformly distributed bits, as an int.")
      .def("uniform", py::overload_cast<>(&rng::Stream::uniform), "A uniform draw on the open interval (0, 1).")
      .def("uniform", py::overload_cast<double, double>(&rng::Stream::uniform), py::arg("lo"), py::arg("hi"),
           "A uniform draw on (lo, hi).")
      .def(
          "below",
          [](rng::Stream& s, std::uint64_t n) {
            if (n == 0) throw Error("Stream.below: n must be > 0");
            return s.below(n);
          },
          py::arg("n"), "A uniform integer in [0, n), unbiased.")
      .def("normal", &rng::Stream::normal, "A standard normal draw (Marsaglia's polar method, portable bits).")
      .def("laplace", &rng::Stream::laplace, py::arg("b"), "A Laplace(0, b) draw.")
      .def(
          "uniforms",
          [](rng::Stream& s, py::ssize_t k) {
            if (k < 0) throw Error("Stream.uniforms: k must be >= 0");
            py::array_t<double> a(k);
            for (py::ssize_t i = 0; i < k; ++i) a.mutable_data()[i] = s.uniform();
            return a;
          },
          py::arg("k"), "k uniform draws on (0, 1) as an array (the same as k calls of uniform()).")
      .def(
          "normals",
          [](rng::Stream& s, py::ssize_t k) {
            if (k < 0) throw Error("Stream.normals: k must be >= 0");
            py::array_t<double> a(k);
            for (py::ssize_t i = 0; i < k; ++i) a.mutable_data()[i] = s.normal();
            return a;
          },
          py::arg("k"), "k standard normal draws as an array (the same as k calls of normal()).")
      .def_property_readonly("blocks_used", &rng::Stream::blocks_used, "Philox blocks consumed so far.")
      .def(
          "__copy__", [](const rng::Stream& s) { return s; }, "A copy at the same position.")
      .def("__repr__", [](const rng::Stream& s) {
        const auto& k = s.key();
        return fmt::format("Stream(seed={}, purpose={}, ids=({}, {}, {}, {}))", k.seed,
                           static_cast<std::uint32_t>(k.purpose), k.ids[0], k.ids[1], k.ids[2], k.ids[3]);
      });

  // ----------------------------------------------------------------------------------- beliefs
  py::class_<ParticleBelief>(m, "ParticleBelief",
                             "A weighted particle belief {(w_i, x_i)}: particles (N, d), weights (N,) kept normalised. "
                             "Arrays returned are copies.")
      .def(py::init([](const py::object& particles, const py::object& weights) {
             Eigen::MatrixXd x = to_rows(particles, "ParticleBelief: particles");
             if (weights.is_none()) return ParticleBelief(std::move(x));
             const auto n = x.rows();
             return ParticleBelief(std::move(x), to_values(weights, "ParticleBelief: weights", n));
           }),
           py::arg("particles"), py::arg("weights") = py::none(),
           "ParticleBelief(particles, weights=None): particles of shape (N, d) (1 <= d <= 8, finite), weights of "
           "shape (N,) (finite, >= 0, not all 0; normalised here) or None for uniform weights.")
      .def_static(
          "from_log_weights",
          [](const py::object& particles, const py::object& log_weights) {
            Eigen::MatrixXd x = to_rows(particles, "ParticleBelief.from_log_weights: particles");
            const auto n = x.rows();
            return ParticleBelief::from_log_weights(
                std::move(x), to_values(log_weights, "ParticleBelief.from_log_weights: log_weights", n));
          },
          py::arg("particles"), py::arg("log_weights"),
          "A belief from unnormalised log-weights, w_i = exp(lw_i - logsumexp(lw)) (keeps ratios that would "
          "underflow).")
      .def_static(
          "sample",
          [](const py::object& prior, int n, std::uint64_t seed, const std::vector<std::uint64_t>& ids) {
            if (n < 1) throw Error(fmt::format("ParticleBelief.sample: n must be >= 1, got {}", n));
            const AnyPrior p = to_prior(prior);
            rng::Stream s = make_stream(seed, rng::Purpose::kPrior, ids);
            return ParticleBelief::sample(p, n, s);
          },
          py::arg("prior"), py::arg("n"), py::arg("seed"), py::arg("ids") = std::vector<std::uint64_t>{},
          "n iid draws from a prior with uniform weights, from the stream (seed, Purpose.PRIOR, ids) (what a run's "
          "root belief is, with ids = ()).")
      .def_property_readonly(
          "particles", [](const ParticleBelief& b) { return to_numpy(b.particles()); },
          "The particles, shape (N, d) (a copy).")
      .def_property_readonly(
          "weights", [](const ParticleBelief& b) { return to_numpy(b.weights()); },
          "The normalised weights, shape (N,) (a copy).")
      .def_property_readonly(
          "log_weights", [](const ParticleBelief& b) { return to_numpy(b.log_weights()); },
          "ln w_i, shape (N,) (-inf for zero weights).")
      .def_property_readonly("size", &ParticleBelief::size, "N, the number of particles.")
      .def_property_readonly("dim", &ParticleBelief::dim, "d, the state dimension.")
      .def("__len__", &ParticleBelief::size, "N, the number of particles.")
      .def_property_readonly("ess", &ParticleBelief::ess, "Effective sample size 1 / sum w_i^2, in [1, N].")
      .def_property_readonly(
          "mean", [](const ParticleBelief& b) { return vec_numpy(b.mean()); },
          "Weighted mean sum_i w_i x_i, shape (d,).")
      .def_property_readonly(
          "covariance", [](const ParticleBelief& b) { return to_numpy(b.covariance()); },
          "Weighted (population) covariance, shape (d, d).")
      .def(
          "particle",
          [](const ParticleBelief& b, int i) {
            if (i < 0) i += b.size();
            if (i < 0 || i >= b.size()) throw py::index_error(fmt::format("particle {} of {}", i, b.size()));
            return vec_numpy(b.particle(i));
          },
          py::arg("i"), "Particle i, shape (d,) (negative i counts from the end).")
      .def(
          "copy", [](const ParticleBelief& b) { return b; }, "A copy.")
      .def(
          "__copy__", [](const ParticleBelief& b) { return b; }, "A copy.")
      .def(
          "__deepcopy__", [](const ParticleBelief& b, const py::object&) { return b; }, py::arg("memo"), "A copy.")
      .def(py::pickle(
          [](const ParticleBelief& b) { return py::make_tuple(to_numpy(b.particles()), to_numpy(b.weights())); },
          [](const py::tuple& t) {
            if (t.size() != 2) throw Error("ParticleBelief: bad pickle state");
            Eigen::MatrixXd x = to_rows(t[0], "ParticleBelief: particles");
            const auto n = x.rows();
            return ParticleBelief(std::move(x), to_values(t[1], "ParticleBelief: weights", n));
          }))
      .def("__repr__", [](const ParticleBelief& b) {
        return fmt::format("ParticleBelief(N={}, d={}, ess={:.4g})", b.size(), b.dim(), b.ess());
      });

  py::class_<GaussianBelief>(m, "GaussianBelief", "A Gaussian belief N(mean, covariance) (the Kalman filter's).")
      .def(py::init([](const py::object& mean, const py::object& cov) {
             return GaussianBelief(to_vector(mean, "GaussianBelief: mean"),
                                   to_matrix(cov, "GaussianBelief: covariance"));
           }),
           py::arg("mean"), py::arg("covariance"), "GaussianBelief(mean (d,), covariance (d, d) SPD).")
      .def_property_readonly(
          "mean", [](const GaussianBelief& b) { return vec_numpy(b.mean()); }, "Mean, shape (d,).")
      .def_property_readonly(
          "covariance", [](const GaussianBelief& b) { return to_numpy(b.covariance()); }, "Covariance, shape (d, d).")
      .def_property_readonly("dim", &GaussianBelief::dim, "d.")
      .def_property_readonly("log_det_covariance", &GaussianBelief::log_det_covariance, "ln det covariance.")
      .def_property_readonly(
          "entropy", [](const GaussianBelief& b) { return gaussian_entropy(b); },
          "Closed-form differential entropy 1/2 ln det(2 pi e P).")
      .def("__repr__", [](const GaussianBelief& b) { return fmt::format("GaussianBelief(d={})", b.dim()); });

  // ----------------------------------------------------------------------------------- models
  py::class_<LinearGaussianMotion>(m, "LinearGaussianMotion", "Linear Gaussian motion x' = x + a + w, w ~ N(0, Q).")
      .def(py::init<int, double>(), py::arg("dim"), py::arg("variance"),
           "LinearGaussianMotion(dim, variance): isotropic Q = variance I (variance > 0).")
      .def(py::init([](const py::object& cov) {
             return LinearGaussianMotion(to_matrix(cov, "LinearGaussianMotion: covariance"));
           }),
           py::arg("covariance"), "LinearGaussianMotion(covariance): full Q, (d, d) symmetric positive definite.")
      .def_property_readonly("state_dim", &LinearGaussianMotion::state_dim, "d.")
      .def_property_readonly(
          "covariance", [](const LinearGaussianMotion& t) { return to_numpy(t.covariance()); }, "Q, shape (d, d).")
      .def_property_readonly("isotropic_variance", &LinearGaussianMotion::isotropic_variance,
                             "s2 when Q = s2 I (the entropy kernel's fast path), else None.")
      .def("max_log_pdf", &LinearGaussianMotion::max_log_pdf, "sup ln T = -1/2 ln det(2 pi Q).")
      .def(
          "mean",
          [](const LinearGaussianMotion& t, const py::object& x, const py::object& a) {
            return vec_numpy(t.mean(to_vector(x, "mean: x"), to_vector(a, "mean: a")));
          },
          py::arg("x"), py::arg("a"), "E[x' | x, a] = x + a.")
      .def(
          "sample",
          [](const LinearGaussianMotion& t, const py::object& x, const py::object& a, rng::Stream& s) {
            return vec_numpy(t.sample(to_vector(x, "sample: x"), to_vector(a, "sample: a"), s));
          },
          py::arg("x"), py::arg("a"), py::arg("stream"), "x' = x + a + L n, n ~ N(0, I) from the stream.")
      .def(
          "log_pdf",
          [](const LinearGaussianMotion& t, const py::object& y, const py::object& x, const py::object& a) {
            return t.log_pdf(to_vector(y, "log_pdf: x_next"), to_vector(x, "log_pdf: x"), to_vector(a, "log_pdf: a"));
          },
          py::arg("x_next"), py::arg("x"), py::arg("a"), "ln N(x_next; x + a, Q).")
      .def("__repr__", [](const LinearGaussianMotion& t) {
        return t.isotropic_variance()
                   ? fmt::format("LinearGaussianMotion(dim={}, variance={})", t.state_dim(), *t.isotropic_variance())
                   : fmt::format("LinearGaussianMotion(dim={}, full covariance)", t.state_dim());
      });

  py::class_<LaplaceMotion>(m, "LaplaceMotion", "x' = x + a + w, w_k iid Laplace(0, b) (the toy example's motion).")
      .def(py::init<int, double>(), py::arg("dim"), py::arg("b"), "LaplaceMotion(dim, b), b > 0.")
      .def_property_readonly("state_dim", &LaplaceMotion::state_dim, "d.")
      .def_property_readonly("scale", &LaplaceMotion::scale, "b.")
      .def("max_log_pdf", &LaplaceMotion::max_log_pdf, "sup ln T = -d ln(2b).")
      .def(
          "mean",
          [](const LaplaceMotion& t, const py::object& x, const py::object& a) {
            return vec_numpy(t.mean(to_vector(x, "mean: x"), to_vector(a, "mean: a")));
          },
          py::arg("x"), py::arg("a"), "x + a.")
      .def(
          "sample",
          [](const LaplaceMotion& t, const py::object& x, const py::object& a, rng::Stream& s) {
            return vec_numpy(t.sample(to_vector(x, "sample: x"), to_vector(a, "sample: a"), s));
          },
          py::arg("x"), py::arg("a"), py::arg("stream"), "A draw of x'.")
      .def(
          "log_pdf",
          [](const LaplaceMotion& t, const py::object& y, const py::object& x, const py::object& a) {
            return t.log_pdf(to_vector(y, "log_pdf: x_next"), to_vector(x, "log_pdf: x"), to_vector(a, "log_pdf: a"));
          },
          py::arg("x_next"), py::arg("x"), py::arg("a"), "ln T(x_next | x, a).")
      .def("__repr__",
           [](const LaplaceMotion& t) { return fmt::format("LaplaceMotion(dim={}, b={})", t.state_dim(), t.scale()); });

  py::class_<BeaconObservation>(m, "BeaconObservation",
                                "Beacon sensor z ~ N(x, v(x) I), v from the squared distance d2 to the nearest beacon: "
                                "capped v = max(floor, w min(1, d2)) (scenario 1) or quadratic v = max(floor, w d2) "
                                "(scenario 2).")
      .def(py::init([](const py::object& beacons, double w, const std::string& law, double var_floor) {
             BeaconObservationParams p;
             p.beacons = rows_of(to_rows(beacons, "BeaconObservation: beacons", "(B, d)"));
             p.w = w;
             p.law = parse_noise(law);
             p.var_floor = var_floor;
             return BeaconObservation(std::move(p));
           }),
           py::arg("beacons"), py::arg("w") = 0.1, py::arg("law") = "capped", py::arg("var_floor") = 1e-4,
           "BeaconObservation(beacons (B, d), w=0.1, law='capped' | 'quadratic', var_floor=1e-4).")
      .def_property_readonly("state_dim", &BeaconObservation::state_dim, "d.")
      .def_property_readonly("obs_dim", &BeaconObservation::obs_dim, "d (z lives where x does).")
      .def_property_readonly(
          "beacons", [](const BeaconObservation& o) { return rows_numpy(o.params().beacons); },
          "Beacon positions, shape (B, d).")
      .def_property_readonly(
          "w", [](const BeaconObservation& o) { return o.params().w; }, "The noise scale w.")
      .def_property_readonly(
          "law",
          [](const BeaconObservation& o) {
            return std::string(o.params().law == BeaconNoise::kCapped ? "capped" : "quadratic");
          },
          "'capped' or 'quadratic'.")
      .def_property_readonly(
          "var_floor", [](const BeaconObservation& o) { return o.params().var_floor; }, "Lower clamp of v(x).")
      .def(
          "nearest_beacon",
          [](const BeaconObservation& o, const py::object& x) {
            const auto nb = o.nearest_beacon(to_vector(x, "nearest_beacon: x"));
            return py::make_tuple(nb.index, nb.d2);
          },
          py::arg("x"), "(index, squared distance) of the beacon nearest to x (lowest index on ties).")
      .def(
          "variance",
          [](const BeaconObservation& o, const py::object& x) { return o.variance(to_vector(x, "variance: x")); },
          py::arg("x"), "v(x), floor applied.")
      .def(
          "sample",
          [](const BeaconObservation& o, const py::object& x, rng::Stream& s) {
            return vec_numpy(o.sample(to_vector(x, "sample: x"), s));
          },
          py::arg("x"), py::arg("stream"), "z = x + sqrt(v(x)) n, n ~ N(0, I) from the stream.")
      .def(
          "log_pdf",
          [](const BeaconObservation& o, const py::object& z, const py::object& x) {
            return o.log_pdf(to_vector(z, "log_pdf: z"), to_vector(x, "log_pdf: x"));
          },
          py::arg("z"), py::arg("x"), "ln N(z; x, v(x) I).")
      .def("max_log_pdf", &BeaconObservation::max_log_pdf, "sup ln O = -d/2 ln(2 pi floor).")
      .def("__repr__", [](const BeaconObservation& o) {
        return fmt::format("BeaconObservation({} beacons, w={}, law='{}')", o.params().beacons.size(), o.params().w,
                           o.params().law == BeaconNoise::kCapped ? "capped" : "quadratic");
      });

  py::class_<LinearGaussianObservation>(m, "LinearGaussianObservation",
                                        "Linear Gaussian sensor z = H x + v, v ~ N(0, R).")
      .def(py::init([](const py::object& H, const py::object& R) {
             return LinearGaussianObservation(to_matrix(H, "LinearGaussianObservation: H"),
                                              to_matrix(R, "LinearGaussianObservation: R"));
           }),
           py::arg("H"), py::arg("R"), "LinearGaussianObservation(H (k, d), R (k, k) SPD).")
      .def_static("identity", &LinearGaussianObservation::identity, py::arg("dim"), py::arg("variance"),
                  "Direct sensor: H = I, R = variance I.")
      .def_property_readonly("state_dim", &LinearGaussianObservation::state_dim, "d.")
      .def_property_readonly("obs_dim", &LinearGaussianObservation::obs_dim, "k.")
      .def_property_readonly(
          "H", [](const LinearGaussianObservation& o) { return to_numpy(o.H()); }, "H, shape (k, d).")
      .def_property_readonly(
          "R", [](const LinearGaussianObservation& o) { return to_numpy(o.R()); }, "R, shape (k, k).")
      .def(
          "sample",
          [](const LinearGaussianObservation& o, const py::object& x, rng::Stream& s) {
            return vec_numpy(o.sample(to_vector(x, "sample: x"), s));
          },
          py::arg("x"), py::arg("stream"), "z = H x + L n from the stream.")
      .def(
          "log_pdf",
          [](const LinearGaussianObservation& o, const py::object& z, const py::object& x) {
            return o.log_pdf(to_vector(z, "log_pdf: z"), to_vector(x, "log_pdf: x"));
          },
          py::arg("z"), py::arg("x"), "ln N(z; H x, R).")
      .def("max_log_pdf", &LinearGaussianObservation::max_log_pdf, "sup ln O = -1/2 ln det(2 pi R).")
      .def("__repr__", [](const LinearGaussianObservation& o) {
        return fmt::format("LinearGaussianObservation(state_dim={}, obs_dim={})", o.state_dim(), o.obs_dim());
      });

  py::class_<AnyTransition>(m, "TransitionModel",
                            "A transition model behind the library's type-erased wrapper (a Problem's; any motion "
                            "class converts to it).")
      .def(py::init([](const py::object& motion) { return to_transition(motion); }), py::arg("motion"),
           "Wraps LinearGaussianMotion or LaplaceMotion.")
      .def_property_readonly("state_dim", &AnyTransition::state_dim, "d.")
      .def_property_readonly("isotropic_variance", &AnyTransition::isotropic_variance,
                             "s2 when isotropic Gaussian, else None.")
      .def("max_log_pdf", &AnyTransition::max_log_pdf, "sup ln T, or None when the model does not know it.")
      .def(
          "sample",
          [](const AnyTransition& t, const py::object& x, const py::object& a, rng::Stream& s) {
            return vec_numpy(t.sample(to_vector(x, "sample: x"), to_vector(a, "sample: a"), s));
          },
          py::arg("x"), py::arg("a"), py::arg("stream"), "A draw of x'.")
      .def(
          "log_pdf",
          [](const AnyTransition& t, const py::object& y, const py::object& x, const py::object& a) {
            return t.log_pdf(to_vector(y, "log_pdf: x_next"), to_vector(x, "log_pdf: x"), to_vector(a, "log_pdf: a"));
          },
          py::arg("x_next"), py::arg("x"), py::arg("a"), "ln T(x_next | x, a).")
      .def("__repr__",
           [](const AnyTransition& t) { return fmt::format("TransitionModel(state_dim={})", t.state_dim()); });

  py::class_<AnyObservation>(m, "ObservationModel",
                             "An observation model behind the library's type-erased wrapper (a Problem's; any sensor "
                             "class converts to it).")
      .def(py::init([](const py::object& sensor) { return to_observation(sensor); }), py::arg("sensor"),
           "Wraps BeaconObservation or LinearGaussianObservation.")
      .def_property_readonly("state_dim", &AnyObservation::state_dim, "d.")
      .def_property_readonly("obs_dim", &AnyObservation::obs_dim, "k.")
      .def("max_log_pdf", &AnyObservation::max_log_pdf, "sup ln O, or None when the model does not know it.")
      .def(
          "sample",
          [](const AnyObservation& o, const py::object& x, rng::Stream& s) {
            return vec_numpy(o.sample(to_vector(x, "sample: x"), s));
          },
          py::arg("x"), py::arg("stream"), "A draw of z.")
      .def(
          "log_pdf",
          [](const AnyObservation& o, const py::object& z, const py::object& x) {
            return o.log_pdf(to_vector(z, "log_pdf: z"), to_vector(x, "log_pdf: x"));
          },
          py::arg("z"), py::arg("x"), "ln O(z | x).")
      .def("__repr__", [](const AnyObservation& o) {
        return fmt::format("ObservationModel(state_dim={}, obs_dim={})", o.state_dim(), o.obs_dim());
      });

  py::class_<UniformBoxPrior>(m, "UniformBoxPrior",
                              "Uniform prior on the box [lo, hi] (the beacon scenarios' unit square).")
      .def(py::init([](const py::object& lo, const py::object& hi) {
             return UniformBoxPrior(to_vector(lo, "UniformBoxPrior: lo"), to_vector(hi, "UniformBoxPrior: hi"));
           }),
           py::arg("lo"), py::arg("hi"), "UniformBoxPrior(lo (d,), hi (d,)), lo < hi.")
      .def_property_readonly("dim", &UniformBoxPrior::dim, "d.")
      .def_property_readonly(
          "lo", [](const UniformBoxPrior& p) { return vec_numpy(p.lo()); }, "lo, shape (d,).")
      .def_property_readonly(
          "hi", [](const UniformBoxPrior& p) { return vec_numpy(p.hi()); }, "hi, shape (d,).")
      .def(
          "sample", [](const UniformBoxPrior& p, rng::Stream& s) { return vec_numpy(p.sample(s)); }, py::arg("stream"),
          "One state: coordinate k is lo_k + (hi_k - lo_k) U(0, 1).")
      .def("__repr__", [](const UniformBoxPrior& p) { return fmt::format("UniformBoxPrior(dim={})", p.dim()); });

  py::class_<GaussianPrior>(m, "GaussianPrior", "Gaussian prior N(mean, covariance).")
      .def(py::init([](const py::object& mean, const py::object& cov) {
             return GaussianPrior(to_vector(mean, "GaussianPrior: mean"), to_matrix(cov, "GaussianPrior: covariance"));
           }),
           py::arg("mean"), py::arg("covariance"), "GaussianPrior(mean (d,), covariance (d, d) SPD).")
      .def_property_readonly("dim", &GaussianPrior::dim, "d.")
      .def_property_readonly(
          "mean", [](const GaussianPrior& p) { return vec_numpy(p.mean()); }, "Mean, shape (d,).")
      .def_property_readonly(
          "covariance", [](const GaussianPrior& p) { return to_numpy(p.covariance()); }, "Covariance, shape (d, d).")
      .def(
          "sample", [](const GaussianPrior& p, rng::Stream& s) { return vec_numpy(p.sample(s)); }, py::arg("stream"),
          "One state: mean + L n.")
      .def("__repr__", [](const GaussianPrior& p) { return fmt::format("GaussianPrior(dim={})", p.dim()); });

  py::class_<GaussianMixturePrior>(m, "GaussianMixturePrior",
                                   "Mixture of isotropic Gaussians sum_c p_c N(mu_c, sd_c^2 I).")
      .def(py::init([](const py::object& weights, const py::object& means, const py::object& sds) {
             const Eigen::VectorXd w = to_values(weights, "GaussianMixturePrior: weights");
             const Eigen::MatrixXd mu = to_rows(means, "GaussianMixturePrior: means", "(C, d)");
             const Eigen::VectorXd sd = to_values(sds, "GaussianMixturePrior: sds", w.size());
             if (mu.rows() != w.size())
               throw Error(fmt::format("GaussianMixturePrior: {} weights but {} means", w.size(), mu.rows()));
             std::vector<GaussianMixturePrior::Component> c;
             for (Eigen::Index i = 0; i < w.size(); ++i) c.push_back({w[i], mu.row(i).transpose(), sd[i]});
             return GaussianMixturePrior(std::move(c));
           }),
           py::arg("weights"), py::arg("means"), py::arg("sds"),
           "GaussianMixturePrior(weights (C,), means (C, d), sds (C,)); weights normalised here.")
      .def_property_readonly("dim", &GaussianMixturePrior::dim, "d.")
      .def_property_readonly(
          "components",
          [](const GaussianMixturePrior& p) {
            py::list out;
            for (const auto& c : p.components()) out.append(py::make_tuple(c.weight, vec_numpy(c.mean), c.sd));
            return out;
          },
          "[(weight, mean (d,), sd), ...], weights normalised.")
      .def_property_readonly(
          "mean", [](const GaussianMixturePrior& p) { return vec_numpy(p.mean()); }, "Mean of the mixture, shape (d,).")
      .def(
          "sample", [](const GaussianMixturePrior& p, rng::Stream& s) { return vec_numpy(p.sample(s)); },
          py::arg("stream"), "One state (one uniform picks the component, then its normals).")
      .def("__repr__", [](const GaussianMixturePrior& p) {
        return fmt::format("GaussianMixturePrior({} components, dim={})", p.components().size(), p.dim());
      });
  m.def("toy_prior", &toy_prior, "The toy example's root belief 0.6 N(-2, 0.5^2) + 0.4 N(-5, 1^2).");

  py::class_<AnyPrior>(m, "Prior", "A prior behind the library's type-erased wrapper (a Problem's).")
      .def(py::init([](const py::object& prior) { return to_prior(prior); }), py::arg("prior"),
           "Wraps UniformBoxPrior, GaussianPrior or GaussianMixturePrior.")
      .def_property_readonly("dim", &AnyPrior::dim, "d.")
      .def(
          "sample", [](const AnyPrior& p, rng::Stream& s) { return vec_numpy(p.sample(s)); }, py::arg("stream"),
          "One state.")
      .def("__repr__", [](const AnyPrior& p) { return fmt::format("Prior(dim={})", p.dim()); });

  // ----------------------------------------------------------------------------------- filter
  py::class_<ParticleFilterParams>(m, "ParticleFilterParams", "Settings of the bootstrap particle filter psi_st.")
      .def(py::init([](const py::kwargs& kw) { return from_kwargs<ParticleFilterParams>(kw, "ParticleFilterParams"); }),
           "ParticleFilterParams(**fields): resampling='always' | 'when_ess_below', ess_fraction=0.5, "
           "ess_collapse_fraction=0.01.")
      .def_property(
          "resampling",
          [](const ParticleFilterParams& p) {
            return std::string(p.resampling == Resampling::kAlways ? "always" : "when_ess_below");
          },
          [](ParticleFilterParams& p, const std::string& s) { p.resampling = parse_resampling(s); },
          "'always' (the paper's psi_st) or 'when_ess_below' (resample only when ESS < ess_fraction N).")
      .def_readwrite("ess_fraction", &ParticleFilterParams::ess_fraction, "Threshold of 'when_ess_below', in (0, 1].")
      .def_readwrite("ess_collapse_fraction", &ParticleFilterParams::ess_collapse_fraction,
                     "Report a collapse when the posterior ESS < this N.");

  py::class_<UpdateReport>(m, "UpdateReport", "What happened in one filter update.")
      .def_readonly("resampled", &UpdateReport::resampled, "The input belief was resampled.")
      .def_readonly("posterior_ess", &UpdateReport::posterior_ess, "ESS of the posterior weights.")
      .def_readonly("max_log_likelihood", &UpdateReport::max_log_likelihood, "max_j ln O(z | x'_j).")
      .def_readonly("likelihood_underflow", &UpdateReport::likelihood_underflow,
                    "Every likelihood is below the smallest normal double (handled in the log domain).")
      .def_readonly("no_support", &UpdateReport::no_support,
                    "No particle explains z (all log-likelihoods -inf): prior weights kept, rewards meaningless.")
      .def_readonly("ess_collapse", &UpdateReport::ess_collapse, "Posterior ESS below ess_collapse_fraction N.")
      .def("__repr__", [](const UpdateReport& r) {
        return fmt::format(
            "UpdateReport(resampled={}, posterior_ess={:.4g}, likelihood_underflow={}, no_support={}, "
            "ess_collapse={})",
            pyb(r.resampled), r.posterior_ess, pyb(r.likelihood_underflow), pyb(r.no_support), pyb(r.ess_collapse));
      });

  py::class_<FilterCounters>(m, "FilterCounters", "Filter reports added up.")
      .def_readonly("updates", &FilterCounters::updates, "Filter updates.")
      .def_readonly("resampled", &FilterCounters::resampled, "Updates that resampled.")
      .def_readonly("likelihood_underflow", &FilterCounters::likelihood_underflow, "Updates with likelihood underflow.")
      .def_readonly("no_support", &FilterCounters::no_support, "Updates without support.")
      .def_readonly("ess_collapse", &FilterCounters::ess_collapse, "Updates with an ESS collapse.")
      .def("as_dict", &counters_dict, "The counters as a dict.")
      .def("__repr__", [](const FilterCounters& c) {
        return fmt::format(
            "FilterCounters(updates={}, resampled={}, likelihood_underflow={}, no_support={}, ess_collapse={})",
            c.updates, c.resampled, c.likelihood_underflow, c.no_support, c.ess_collapse);
      });

  py::class_<FilterStep>(m, "FilterStep",
                         "One particle-filter update b' = psi_st(b, a, z) with what the rewards need: the propagated "
                         "set (prior), the posterior (propagated particles, posterior weights), the log-likelihoods "
                         "and the log evidence.")
      .def(
          py::init([](const ParticleBelief& prior, const ParticleBelief& posterior, const py::object& action,
                      const py::object& observation, const py::object& log_likelihood, const py::object& log_evidence) {
            return make_step(prior, posterior, action, observation, log_likelihood, log_evidence);
          }),
          py::arg("prior"), py::arg("posterior"), py::arg("action"), py::arg("observation"), py::arg("log_likelihood"),
          py::arg("log_evidence") = py::none(),
          "A step from a given belief pair: prior = the set that was propagated (x_i, w_i), posterior = (x'_j, w'_j) "
          "of the same shape, log_likelihood[j] = ln O(z | x'_j); log_evidence defaults to "
          "logsumexp(ln w_i + log_likelihood[i]).")
      .def_static(
          "from_beliefs",
          [](const ParticleBelief& prior, const ParticleBelief& posterior, const py::object& action,
             const py::object& observation, const py::object& sensor) {
            const AnyObservation o = to_observation(sensor);
            const Vector z = to_vector(observation, "FilterStep.from_beliefs: observation");
            if (o.state_dim() != posterior.dim())
              throw Error(fmt::format("FilterStep.from_beliefs: the sensor's states have dimension {}, the beliefs {}",
                                      o.state_dim(), posterior.dim()));
            Eigen::VectorXd ll(posterior.size());
            for (int j = 0; j < posterior.size(); ++j) ll[j] = o.log_pdf(z, posterior.particle(j));
            return make_step(prior, posterior, action, vec_numpy(z), to_numpy(ll), py::none());
          },
          py::arg("prior"), py::arg("posterior"), py::arg("action"), py::arg("observation"), py::arg("sensor"),
          "A step from a given belief pair, with log_likelihood[j] = sensor.log_pdf(observation, x'_j).")
      .def_readonly("prior", &FilterStep::prior, "The set that was propagated (after resampling): x_i, w_i.")
      .def_readonly("posterior", &FilterStep::posterior, "Propagated particles x'_j with posterior weights w'_j.")
      .def_property_readonly(
          "action", [](const FilterStep& s) { return vec_numpy(s.action); }, "a, shape (d,).")
      .def_property_readonly(
          "observation", [](const FilterStep& s) { return vec_numpy(s.observation); }, "z, shape (k,).")
      .def_property_readonly(
          "log_likelihood", [](const FilterStep& s) { return to_numpy(s.log_likelihood); },
          "ln O(z | x'_j), shape (N,).")
      .def_readonly("log_evidence", &FilterStep::log_evidence, "ln sum_i w_i O(z | x'_i).")
      .def_readonly("report", &FilterStep::report, "The UpdateReport of this update.")
      .def("__repr__", [](const FilterStep& s) {
        return fmt::format("FilterStep(N={}, d={}, log_evidence={:.6g})", s.posterior.size(), s.posterior.dim(),
                           s.log_evidence);
      });

  m.def(
      "filter_step",
      [](const ParticleBelief& belief, const py::object& action, const py::object& observation,
         const py::object& motion, const py::object& sensor, std::optional<std::uint64_t> seed,
         const std::vector<std::uint64_t>& ids, rng::Stream* stream, std::optional<ParticleFilterParams> params) {
        const AnyTransition t = to_transition(motion);
        const AnyObservation o = to_observation(sensor);
        const Vector a = to_vector(action, "filter_step: action");
        const Vector z = to_vector(observation, "filter_step: observation");
        if (t.state_dim() != belief.dim() || o.state_dim() != belief.dim())
          throw Error(fmt::format("filter_step: the belief has dimension {}, the motion model {}, the sensor {}",
                                  belief.dim(), t.state_dim(), o.state_dim()));
        if (a.size() != belief.dim())
          throw Error(fmt::format("filter_step: the action has dimension {}, the states {}", a.size(), belief.dim()));
        if (z.size() != o.obs_dim())
          throw Error(
              fmt::format("filter_step: the observation has dimension {}, the sensor's {}", z.size(), o.obs_dim()));
        std::optional<rng::Stream> own;
        if (!stream) {
          if (!seed) throw Error("filter_step: give seed (and ids) or stream");
          own = make_stream(*seed, rng::Purpose::kTransition, ids);
          stream = &*own;
        } else if (seed || !ids.empty()) {
          throw Error("filter_step: give either seed/ids or stream, not both");
        }
        const ParticleFilterParams p = params.value_or(ParticleFilterParams{});
        py::gil_scoped_release nogil;
        return particle_filter_step(belief, a, z, t, o, *stream, p);
      },
      py::arg("belief"), py::arg("action"), py::arg("observation"), py::arg("motion"), py::arg("sensor"),
      py::arg("seed") = py::none(), py::arg("ids") = std::vector<std::uint64_t>{}, py::kw_only(),
      py::arg("stream") = py::none(), py::arg("params") = py::none(),
      "One bootstrap particle-filter update psi_st(belief, action, observation): low-variance resampling, "
      "propagation through the motion model, weighting by the sensor. Randomness from the stream "
      "(seed, Purpose.TRANSITION, ids), or from `stream` (which advances). Returns a FilterStep; its posterior "
      "is the new belief.");

  m.def(
      "low_variance_resample",
      [](const py::object& weights, int count, rng::Stream& s) {
        const std::vector<double> w = to_doubles(weights, "low_variance_resample: weights");
        const std::vector<int> idx = low_variance_resample(w, count, s);
        py::array_t<std::int64_t> out(static_cast<py::ssize_t>(idx.size()));
        for (std::size_t i = 0; i < idx.size(); ++i) out.mutable_data()[i] = idx[i];
        return out;
      },
      py::arg("weights"), py::arg("count"), py::arg("stream"),
      "The low-variance (systematic) resampler: `count` indices drawn from normalised weights with one uniform.");

  m.def(
      "kalman_step",
      [](const GaussianBelief& b, const py::object& a, const py::object& z, const LinearGaussianMotion& motion,
         const LinearGaussianObservation& sensor) {
        return kalman_step(b, to_vector(a, "kalman_step: action"), to_vector(z, "kalman_step: observation"), motion,
                           sensor);
      },
      py::arg("belief"), py::arg("action"), py::arg("observation"), py::arg("motion"), py::arg("sensor"),
      "One Kalman filter step (predict, then Joseph-form update) for linear-Gaussian models.");
  m.def("gaussian_entropy", &gaussian_entropy, py::arg("belief"), "H(N(mu, P)) = d/2 (1 + ln 2 pi) + 1/2 ln det P.");

  // ----------------------------------------------------------------------------------- rewards, bounds
  py::class_<EntropyTerms>(m, "EntropyTerms", "The three terms of the Boers particle entropy H.")
      .def_readonly("observation", &EntropyTerms::observation, "- sum_j w'_j ln O(z | x'_j).")
      .def_readonly("kernel", &EntropyTerms::kernel, "- sum_j w'_j ln sum_i w_i T(x'_j | x_i, a) (the O(N^2) part).")
      .def_readonly("evidence", &EntropyTerms::evidence, "ln sum_i w_i O(z | x'_i).")
      .def_property_readonly("value", &EntropyTerms::value, "H = observation + kernel + evidence.")
      .def("__repr__", [](const EntropyTerms& t) {
        return fmt::format("EntropyTerms(observation={}, kernel={}, evidence={}, value={})", t.observation, t.kernel,
                           t.evidence, t.value());
      });

  m.def(
      "particle_entropy",
      [](const FilterStep& step, const py::object& motion, const std::string& precision) {
        const AnyTransition t = to_transition(motion);
        check_step_motion(step, t, "particle_entropy");
        const KernelPrecision p = parse_precision(precision);
        py::gil_scoped_release nogil;
        return particle_entropy(step, t, p);
      },
      py::arg("step"), py::arg("motion"), py::arg("precision") = "double",
      "The Boers particle estimator of the posterior's differential entropy H (eq: differential_entropy); the reward "
      "is rho = -H. O(N^2); precision 'float' evaluates the kernel term in single precision (faster).");
  m.def(
      "particle_entropy_terms",
      [](const FilterStep& step, const py::object& motion, const std::string& precision) {
        const AnyTransition t = to_transition(motion);
        check_step_motion(step, t, "particle_entropy_terms");
        const KernelPrecision p = parse_precision(precision);
        py::gil_scoped_release nogil;
        return particle_entropy_terms(step, t, p);
      },
      py::arg("step"), py::arg("motion"), py::arg("precision") = "double", "The three terms of H (EntropyTerms).");
  m.def(
      "entropy_bounds",
      [](const FilterStep& step, const py::object& subset, const py::object& motion, const py::object& sensor,
         std::optional<double> log_max_transition, std::optional<double> log_max_observation) {
        const AnyTransition t = to_transition(motion);
        check_step_motion(step, t, "entropy_bounds");
        const std::vector<int> idx = to_indices(subset, "entropy_bounds: subset");
        std::optional<double> mx = log_max_transition, mz = log_max_observation;
        if (!mx) mx = t.max_log_pdf();
        if (!mz && !sensor.is_none()) mz = to_observation(sensor).max_log_pdf();
        if (!mx) throw Error("entropy_bounds: the motion model has no max_log_pdf(); give log_max_transition");
        if (!mz) throw Error("entropy_bounds: give a sensor with max_log_pdf() or log_max_observation");
        py::gil_scoped_release nogil;
        const EntropyBounds b = entropy_bounds(step, std::span<const int>(idx), t, EntropyBoundParams{*mx, *mz});
        return std::make_pair(b.lower, b.upper);
      },
      py::arg("step"), py::arg("subset"), py::arg("motion"), py::arg("sensor") = py::none(), py::kw_only(),
      py::arg("log_max_transition") = py::none(), py::arg("log_max_observation") = py::none(),
      "Analytical bounds (H_low, H_up) on the particle entropy H of the step from the particle subset `subset` "
      "(distinct indices in [0, N)): H_low <= H <= H_up with probability one, O(nN). ln sup T and ln sup O come "
      "from the models' max_log_pdf() unless given.");

  // ----------------------------------------------------------------------------------- loss
  m.def("ploss_value", &ploss_value, py::arg("g"), py::arg("g_prime"), py::arg("g_simpl"), py::arg("g_simpl_prime"),
        "f_L (eq:plossExpr): the loss of one pair.");
  m.def("pbloss_value", &pbloss_value, py::arg("g_simpl"), py::arg("l"), py::arg("u"), py::arg("g_simpl_prime"),
        py::arg("l_prime"), py::arg("u_prime"), "f_Lbar (eq:pblossExpr): the online bound on the loss of one pair.");
  m.def("beta_bound", &beta_bound, py::arg("pbloss_tdf"), py::arg("alpha"),
        "beta(Delta) = min(1, P(Lbar > Delta) / (1 - alpha)^2 + 2 alpha - alpha^2).");
  m.def(
      "delta_star",
      [](const py::object& gs, const py::object& gsp) {
        const auto a = to_doubles(gs, "delta_star: g_simpl"), b = to_doubles(gsp, "delta_star: g_simpl_prime");
        return delta_star(a, b);
      },
      py::arg("g_simpl"), py::arg("g_simpl_prime"), "Delta* = |mean(g_simpl) - mean(g_simpl')|.");
  m.def(
      "tdf_curve",
      [](const py::object& loss, const py::object& loss_bound, double alpha, double step) {
        const auto l = to_doubles(loss, "tdf_curve: loss"), lb = to_doubles(loss_bound, "tdf_curve: loss_bound");
        const TdfCurve c = tdf_curve(l, lb, alpha, step);
        py::dict d;
        d["delta"] = values_numpy(c.delta);
        d["ploss_tdf"] = values_numpy(c.ploss_tdf);
        d["pbloss_tdf"] = values_numpy(c.pbloss_tdf);
        d["beta"] = values_numpy(c.beta);
        return d;
      },
      py::arg("loss"), py::arg("loss_bound"), py::arg("alpha"), py::arg("step"),
      "TDFs of L and Lbar and beta on the Delta grid 0, step, ...: a dict of arrays delta, ploss_tdf, pbloss_tdf, "
      "beta.");

  // ----------------------------------------------------------------------------------- policies, problems
  py::class_<Policy>(m, "Policy",
                     "A policy pi(belief, depth) -> action: an open-loop action sequence or a closed-loop function. "
                     "Calling it gives the action.")
      .def_static(
          "open_loop",
          [](const py::object& actions, std::string name) {
            return Policy::open_loop(rows_of(to_rows(actions, "Policy.open_loop: actions", "(L, d)")), std::move(name));
          },
          py::arg("actions"), py::arg("name") = "open-loop", "a_l = actions[l]; actions of shape (L, d).")
      .def_static("closed_loop", &py_closed_loop, py::arg("fn"), py::arg("action_dim"), py::arg("name") = "closed-loop",
                  py::arg("horizon") = 0,
                  "a_l = fn(belief, depth) for a Python callable returning an array of shape (action_dim,); horizon = "
                  "how many depths it is defined for (0: any). The library calls fn from its worker threads, one at "
                  "a time under the GIL; each call gets a copy of the belief.")
      .def(
          "__call__", [](const Policy& p, const ParticleBelief& b, int depth) { return vec_numpy(p.action(b, depth)); },
          py::arg("belief"), py::arg("depth"), "The action at this belief and depth, shape (d,).")
      .def_property_readonly("is_open_loop", &Policy::is_open_loop, "True for an action sequence.")
      .def_property_readonly(
          "actions",
          [](const Policy& p) -> py::object {
            if (!p.is_open_loop()) return py::none();
            return rows_numpy(p.actions());
          },
          "The sequence, shape (L, d), or None for a closed-loop policy.")
      .def_property_readonly("action_dim", &Policy::action_dim, "d of the actions.")
      .def_property_readonly("horizon", &Policy::horizon, "Open loop: L; closed loop: the horizon given (0: any).")
      .def_property_readonly("name", &Policy::name, "The policy's name (in decisions).")
      .def("__repr__", [](const Policy& p) {
        return p.is_open_loop()
                   ? fmt::format("Policy.open_loop(name='{}', L={}, d={})", p.name(), p.horizon(), p.action_dim())
                   : fmt::format("Policy.closed_loop(name='{}', d={})", p.name(), p.action_dim());
      });

  py::class_<Problem>(m, "Problem",
                      "A planning problem: transition and observation models, the prior of the root belief, the "
                      "belief-dependent reward and the filter's settings.")
      .def(py::init([](const py::object& transition, const py::object& observation, const py::object& prior,
                       const py::object& reward, const py::object& reward_vector,
                       std::optional<ParticleFilterParams> filter, std::string name) {
             RewardSpec r;
             if (PyCallable_Check(reward.ptr())) {
               r = py_custom_reward(reward);
             } else {
               if (!py::isinstance<py::str>(reward))
                 throw py::type_error("Problem: reward must be a string or a callable");
               const std::string kind = reward.cast<std::string>();
               if (kind == "entropy") {
                 r = RewardSpec::entropy();
               } else if (kind == "mean_state" || kind == "goal_distance") {
                 if (reward_vector.is_none())
                   throw Error(fmt::format("Problem: the {} reward needs reward_vector", kind));
                 const Vector v = to_vector(reward_vector, "Problem: reward_vector");
                 r = kind == "mean_state" ? RewardSpec::mean_state(v) : RewardSpec::goal_distance(v);
               } else {
                 throw Error(fmt::format(
                     "Problem: reward must be 'entropy', 'mean_state', 'goal_distance' or a callable, got '{}'", kind));
               }
             }
             Problem p{to_transition(transition),
                       to_observation(observation),
                       to_prior(prior),
                       std::move(r),
                       filter.value_or(ParticleFilterParams{}),
                       std::move(name)};
             p.validate();
             return p;
           }),
           py::arg("transition"), py::arg("observation"), py::arg("prior"), py::arg("reward") = "entropy",
           py::arg("reward_vector") = py::none(), py::kw_only(), py::arg("filter") = py::none(),
           py::arg("name") = "problem",
           "Problem(transition, observation, prior, reward='entropy', reward_vector=None, *, filter=None, "
           "name='problem'): reward is 'entropy' (rho = -H), 'mean_state' (rho = c . mean, c = reward_vector), "
           "'goal_distance' (rho = -E|x - goal|, goal = reward_vector) or a callable reward(step: FilterStep) -> "
           "float (called under the GIL from worker threads).")
      .def_readonly("transition", &Problem::transition, "The transition model.")
      .def_readonly("observation", &Problem::observation, "The observation model.")
      .def_readonly("prior", &Problem::prior, "The prior of the root belief.")
      .def_readwrite("filter", &Problem::filter, "The particle filter's settings.")
      .def_readwrite("name", &Problem::name, "The problem's name.")
      .def_property_readonly(
          "reward", [](const Problem& p) { return p.reward.name(); },
          "'entropy', 'mean_state', 'goal_distance' or 'custom'.")
      .def_property_readonly(
          "reward_vector",
          [](const Problem& p) -> py::object {
            if (p.reward.vector.size() == 0) return py::none();
            return vec_numpy(p.reward.vector);
          },
          "c of mean_state or the goal of goal_distance, else None.")
      .def_property_readonly(
          "state_dim", [](const Problem& p) { return p.prior.dim(); }, "d.")
      .def_property_readonly(
          "obs_dim", [](const Problem& p) { return p.observation.obs_dim(); }, "k.")
      .def(
          "reward_of", [](const Problem& p, const FilterStep& step) { return p.reward(step, p.transition); },
          py::arg("step"), "rho of one filter step with this problem's reward.")
      .def("validate", &Problem::validate,
           "Raises ValueError if the models' dimensions disagree or the reward is unusable.")
      .def("__repr__", [](const Problem& p) {
        return fmt::format("Problem(name='{}', d={}, reward='{}')", p.name, p.prior.dim(), p.reward.name());
      });

  // ----------------------------------------------------------------------------------- parameters
  py::class_<TreeParams>(m, "TreeParams", "Shape of the extended belief trees (tree.*).")
      .def(py::init([](const py::kwargs& kw) { return from_kwargs<TreeParams>(kw, "TreeParams"); }),
           "TreeParams(**fields).")
      .def_readwrite("horizon", &TreeParams::horizon, "L >= 1 (tree.horizon).")
      .def_readwrite("root_observations", &TreeParams::root_observations,
                     "n_z(1) >= 1: histories per tree with the default dwindle (tree.root_observations).")
      .def_readwrite("dwindle", &TreeParams::dwindle, "c > 0 (tree.dwindle).")
      .def_readwrite("beliefs_per_observation", &TreeParams::beliefs_per_observation,
                     "n_b >= 1 (tree.beliefs_per_observation).")
      .def("validate", &TreeParams::validate, "Raises ValueError naming the bad field.");

  py::class_<SimplificationParams>(m, "SimplificationParams", "The simplification (simplification.*).")
      .def(py::init([](const py::kwargs& kw) { return from_kwargs<SimplificationParams>(kw, "SimplificationParams"); }),
           "SimplificationParams(**fields).")
      .def_property(
          "operator", [](const SimplificationParams& p) { return operator_name(p.op); },
          [](SimplificationParams& p, const std::string& s) { p.op = parse_operator(s); },
          "'a' (subsample the root once, re-filter with n particles) or 'b' (subsample every tree belief).")
      .def_readwrite("n", &SimplificationParams::n, "The levels n, each in [2, N] (a list; assign a new list).")
      .def_readwrite("repetitions", &SimplificationParams::repetitions, "m >= 2 replicates per history.")
      .def("validate", &SimplificationParams::validate, py::arg("particles"), "Raises ValueError naming the bad key.");

  py::class_<BoundParams>(m, "BoundParams", "Bounds on the return (bounds.*).")
      .def(py::init([](const py::kwargs& kw) { return from_kwargs<BoundParams>(kw, "BoundParams"); }),
           "BoundParams(**fields).")
      .def_property(
          "kind", [](const BoundParams& p) { return to_string(p.kind); },
          [](BoundParams& p, const std::string& s) { p.kind = parse_bound_kind(s); },
          "'clt', 'minmax' (mean_state reward) or 'entropy_analytic' (entropy reward).")
      .def_readwrite("alpha", &BoundParams::alpha, "alpha in (0, 1) of the clt bounds.")
      .def_readwrite("z", &BoundParams::z, "z_{alpha/2} override (> 0), or None for Phi^-1(1 - alpha/2).")
      .def("z_value", &BoundParams::z_value, "The z the clt bounds use.")
      .def("effective_alpha", &BoundParams::effective_alpha, "The alpha entering beta (0 for probability-one bounds).")
      .def("validate", &BoundParams::validate, "Raises ValueError naming the bad key.");

  py::class_<CharacterizationParams>(m, "CharacterizationParams", "Settings of a characterization run (Algorithm 1).")
      .def(py::init(
               [](const py::kwargs& kw) { return from_kwargs<CharacterizationParams>(kw, "CharacterizationParams"); }),
           "CharacterizationParams(**fields).")
      .def_readwrite("seed", &CharacterizationParams::seed, "run.seed.")
      .def_readwrite("particles", &CharacterizationParams::particles, "N >= 2 (belief.particles).")
      .def_readwrite("tree", &CharacterizationParams::tree, "TreeParams (tree.*); edit in place.")
      .def_readwrite("simplification", &CharacterizationParams::simplification,
                     "SimplificationParams (simplification.*); edit in place.")
      .def_readwrite("bounds", &CharacterizationParams::bounds, "BoundParams (bounds.*); edit in place.")
      .def_readwrite("delta_step", &CharacterizationParams::delta_step, "Step > 0 of the Delta grid.")
      .def_readwrite("threads", &CharacterizationParams::threads,
                     "Threads (<= 0: OpenMP's default); results do not depend on it.")
      .def("validate", &CharacterizationParams::validate, "Raises ValueError naming the bad key.")
      .def(
          "copy", [](const CharacterizationParams& p) { return p; }, "A copy.")
      .def(
          "__copy__", [](const CharacterizationParams& p) { return p; }, "A copy.")
      .def(
          "__deepcopy__", [](const CharacterizationParams& p, const py::object&) { return p; }, py::arg("memo"),
          "A copy.");

  py::class_<DecisionParams>(m, "DecisionParams", "Settings of a decision among K candidates ([decision] and friends).")
      .def(py::init([](const py::kwargs& kw) { return from_kwargs<DecisionParams>(kw, "DecisionParams"); }),
           "DecisionParams(**fields).")
      .def_readwrite("seed", &DecisionParams::seed, "run.seed.")
      .def_readwrite("particles", &DecisionParams::particles, "N >= 2.")
      .def_readwrite("tree", &DecisionParams::tree, "TreeParams; edit in place.")
      .def_property(
          "operator", [](const DecisionParams& p) { return operator_name(p.op); },
          [](DecisionParams& p, const std::string& s) { p.op = parse_operator(s); }, "'a' or 'b'.")
      .def_readwrite("levels", &DecisionParams::levels, "Strictly increasing levels n, cheapest first.")
      .def_readwrite("repetitions", &DecisionParams::repetitions, "m >= 2.")
      .def_readwrite("bounds", &DecisionParams::bounds, "BoundParams; edit in place.")
      .def_property(
          "projection", [](const DecisionParams& p) { return projection_name(p.projection); },
          [](DecisionParams& p, const std::string& s) { p.projection = parse_projection(s); },
          "'expectation' or 'cvar' (the mean of the worst cvar_level of the returns).")
      .def_readwrite("cvar_level", &DecisionParams::cvar_level, "q of the CVaR, in (0, 1].")
      .def_readwrite("delta", &DecisionParams::delta, "Delta >= 0.")
      .def_readwrite("risk", &DecisionParams::risk, "Accepted probability of losing more than Delta, in (0, 1).")
      .def_readwrite("validate", &DecisionParams::validate,
                     "Also compute the original returns (offline) and check the claim.")
      .def_readwrite("threads", &DecisionParams::threads, "Threads (<= 0: OpenMP's default).")
      .def("validate_params", &DecisionParams::validate_params, "Raises ValueError naming the bad key.")
      .def(
          "copy", [](const DecisionParams& p) { return p; }, "A copy.")
      .def(
          "__copy__", [](const DecisionParams& p) { return p; }, "A copy.")
      .def(
          "__deepcopy__", [](const DecisionParams& p, const py::object&) { return p; }, py::arg("memo"), "A copy.");

  // ----------------------------------------------------------------------------------- scenarios, configs
  py::class_<Scenario>(m, "Scenario",
                       "A paper experiment: problem, the two candidate policies and the paper's settings.")
      .def_readwrite("problem", &Scenario::problem, "The Problem.")
      .def_readwrite("pi", &Scenario::pi, "The first policy.")
      .def_readwrite("pi_prime", &Scenario::pi_prime, "The second policy.")
      .def_readwrite("params", &Scenario::params, "CharacterizationParams; edit in place to run smaller.")
      .def("__repr__", [](const Scenario& s) {
        return fmt::format("Scenario(problem='{}', N={}, n={})", s.problem.name, s.params.particles,
                           list_str(s.params.simplification.n));
      });
  m.def("beacon_scenario1", &beacon_scenario1,
        "Scenario 1: capped beacon noise w = 0.1, N = 1500, n in {175, ..., 25}, m = 50, alpha = 0.01, z = 2.56, "
        "L = 12, 500 histories, simplification (a).");
  m.def("beacon_scenario2", &beacon_scenario2,
        "Scenario 2: quadratic noise, one beacon removed on pi''s route, N = 1000, n in {100, 75, 50, 25}.");
  m.def("toy_scenario", &toy_scenario, "The toy example: 1-D, bimodal prior, Laplace motion, reward = sample mean.");
  m.def(
      "beacon_layout", [](bool scenario2) { return rows_numpy(beacon_layout(scenario2)); },
      py::arg("scenario2") = false, "The beacons of scenario 1 (or 2), shape (B, 2).");

  py::class_<RunConfig>(m, "RunConfig", "A parsed configuration: the runnable experiment and its resolved keys.")
      .def_readonly("source", &RunConfig::source, "The file, or the source name given to parse_config.")
      .def_readonly("kind", &RunConfig::kind, "scenario.kind.")
      .def_readwrite("problem", &RunConfig::problem, "The Problem.")
      .def_readwrite("pi", &RunConfig::pi, "The first policy (policy.pi).")
      .def_readwrite("pi_prime", &RunConfig::pi_prime, "The second policy (policy.pi_prime).")
      .def_readwrite("params", &RunConfig::params, "CharacterizationParams of `ploss run`.")
      .def_readwrite("candidates", &RunConfig::candidates, "The candidates of `ploss decide` (a list of Policy).")
      .def_readwrite("decision", &RunConfig::decision, "DecisionParams of `ploss decide`.")
      .def_property_readonly(
          "beacons",
          [](const RunConfig& c) -> py::object {
            if (c.beacons.empty()) return py::none();
            return rows_numpy(c.beacons);
          },
          "Beacon scenarios: the layout, shape (B, 2); else None.")
      .def_readonly("resolved_toml", &RunConfig::resolved_toml, "Every key with its resolved value, as TOML text.")
      .def_readonly("resolved_json", &RunConfig::resolved_json, "The same as JSON text (summary.json's config).")
      .def_readonly("memory_estimate_bytes", &RunConfig::memory_estimate_bytes,
                    "An upper estimate of a run's peak memory.")
      .def_readonly("fingerprint", &RunConfig::fingerprint, "The resolved configuration without run.threads.")
      .def("__repr__", [](const RunConfig& c) {
        return fmt::format("RunConfig(source='{}', kind='{}', N={}, n={})", c.source, c.kind, c.params.particles,
                           list_str(c.params.simplification.n));
      });

  m.def(
      "load_config",
      [](const std::filesystem::path& path, const std::vector<std::string>& overrides) {
        return load_config(path.string(), overrides);
      },
      py::arg("path"), py::arg("overrides") = std::vector<std::string>{},
      "Parses a TOML config file; overrides are 'key=value' strings as for `ploss run --set` (a TOML value after "
      "'='). Raises ValueError naming the file, line, key and value on bad input (unknown keys included).");
  m.def(
      "parse_config",
      [](const std::string& text, const std::string& source, const std::vector<std::string>& overrides) {
        return parse_config(text, source, overrides);
      },
      py::arg("text"), py::arg("source") = "<string>", py::arg("overrides") = std::vector<std::string>{},
      "Parses TOML text (see load_config); `source` names it in messages.");
  m.def("config_keys", &config_keys, "Every key a config may hold, dotted.");

  // ----------------------------------------------------------------------------------- results
  py::class_<LevelResult>(m, "LevelResult", "The characterization at one simplification level n.")
      .def_readonly("n", &LevelResult::n, "n.")
      .def_property_readonly(
          "pair_count", [](const LevelResult& l) { return l.pairs.size(); }, "Number of pairs.")
      .def_property_readonly(
          "samples", [](const LevelResult& l) { return samples_of({&l}); },
          "This level's rows of samples.csv: a dict of column arrays (n, pair, g, ..., loss, loss_bound).")
      .def_property_readonly(
          "tdf",
          [](const LevelResult& l) {
            py::dict d;
            d["delta"] = values_numpy(l.tdf.delta);
            d["ploss_tdf"] = values_numpy(l.tdf.ploss_tdf);
            d["pbloss_tdf"] = values_numpy(l.tdf.pbloss_tdf);
            d["beta"] = values_numpy(l.tdf.beta);
            return d;
          },
          "The TDFs on the Delta grid: a dict of arrays delta, ploss_tdf (P(L > Delta)), pbloss_tdf (P(Lbar > Delta)), "
          "beta.")
      .def_readonly("delta_star", &LevelResult::delta_star, "Delta* = |mean g_simpl - mean g_simpl'|.")
      .def_readonly("ploss_tdf_half", &LevelResult::ploss_tdf_half, "P(L > 0.5 Delta*).")
      .def_readonly("pbloss_tdf_half", &LevelResult::pbloss_tdf_half, "P(Lbar > 0.5 Delta*).")
      .def_readonly("beta_half", &LevelResult::beta_half, "beta(0.5 Delta*).")
      .def_readonly("ploss_tdf_star", &LevelResult::ploss_tdf_star, "P(L > Delta*).")
      .def_readonly("pbloss_tdf_star", &LevelResult::pbloss_tdf_star, "P(Lbar > Delta*).")
      .def_readonly("beta_star", &LevelResult::beta_star, "beta(Delta*).")
      .def_readonly("ploss_tdf_zero", &LevelResult::ploss_tdf_zero, "P(L > 0).")
      .def_readonly("pbloss_tdf_zero", &LevelResult::pbloss_tdf_zero, "P(Lbar > 0).")
      .def_readonly("beta_zero", &LevelResult::beta_zero, "beta(0).")
      .def_readonly("coverage", &LevelResult::coverage, "P(l <= g <= u) for pi.")
      .def_readonly("coverage_prime", &LevelResult::coverage_prime, "P(l' <= g' <= u') for pi'.")
      .def_readonly("bound_dominates", &LevelResult::bound_dominates, "Fraction of pairs with Lbar >= L (Theorem 1).")
      .def_readonly("time_simplified_s", &LevelResult::time_simplified_s, "Seconds for the simplified returns.")
      .def_readonly("time_bounds_s", &LevelResult::time_bounds_s, "Seconds for the bounds.")
      .def_readonly("speedup_predicted", &LevelResult::speedup_predicted, "N^2 / (n^2 m).")
      .def_readonly("speedup_measured", &LevelResult::speedup_measured, "time_original_s / time_simplified_s.")
      .def_readonly("simplified_counters", &LevelResult::simplified_counters, "Filter events of (a)'s n-particle runs.")
      .def("__repr__", [](const LevelResult& l) {
        return fmt::format("LevelResult(n={}, pairs={}, delta_star={:.4g}, beta_star={:.4g}, ploss_tdf_star={:.4g})",
                           l.n, l.pairs.size(), l.delta_star, l.beta_star, l.ploss_tdf_star);
      });

  py::class_<Characterization>(m, "Characterization", py::dynamic_attr(),
                               "The result of Algorithm 1: per level n the samples, TDFs, beta, Delta*, coverage and "
                               "timings. `samples` and `curves` hold exactly the columns of samples.csv and "
                               "characterization.csv, the same numbers as `ploss run`.")
      .def_readonly("levels", &Characterization::levels, "LevelResult per n, in the order of simplification.n.")
      .def_readonly("pairs", &Characterization::pairs, "Pairs of histories.")
      .def_readonly("alpha", &Characterization::alpha, "The alpha entering beta (0 for probability-one bounds).")
      .def_readonly("z", &Characterization::z, "z_{alpha/2} of the clt bounds (0 otherwise).")
      .def_readonly("kappa", &Characterization::kappa, "kappa of the clt bounds.")
      .def_readonly("time_tree_s", &Characterization::time_tree_s, "Seconds building both trees.")
      .def_readonly("time_original_s", &Characterization::time_original_s, "Seconds for the original rewards.")
      .def_readonly("time_total_s", &Characterization::time_total_s, "Seconds in all.")
      .def_readonly("tree_counters", &Characterization::tree_counters, "Filter events of both trees.")
      .def_property_readonly(
          "samples", [](const Characterization& c) { return samples_of(all_levels(c)); },
          "samples.csv as a dict of column arrays: n, pair (int64), g, g_prime, g_simpl, g_simpl_prime, se, "
          "se_prime, l, u, l_prime, u_prime, loss, loss_bound (float64).")
      .def_property_readonly(
          "curves", [](const Characterization& c) { return curves_of(all_levels(c)); },
          "characterization.csv as a dict of column arrays: n (int64), delta, ploss_tdf, pbloss_tdf, beta.")
      .def_property_readonly(
          "rows",
          [](const Characterization& c) {
            py::list out;
            for (const auto& l : c.levels) out.append(row_of(l, c.time_original_s));
            return out;
          },
          "summary.json's rows: one dict per n (delta_star, beta_star, coverage, timings, ...).")
      .def("__repr__", [](const Characterization& c) {
        std::vector<int> ns;
        for (const auto& l : c.levels) ns.push_back(l.n);
        return fmt::format("Characterization(pairs={}, n={})", c.pairs, list_str(ns));
      });

  py::class_<LevelDecision>(m, "LevelDecision", "The decision rule at one level n.")
      .def_readonly("n", &LevelDecision::n, "n.")
      .def_readonly("chosen", &LevelDecision::chosen, "Index of the best candidate at this level.")
      .def_readonly("objective", &LevelDecision::objective, "phi(g_simpl_k) per candidate.")
      .def_readonly("pbloss_tdf", &LevelDecision::pbloss_tdf, "P(Lbar_ck > Delta) per candidate (0 for the chosen).")
      .def_readonly("beta", &LevelDecision::beta, "beta_ck(Delta) per candidate (0 for the chosen).")
      .def_readonly("beta_union", &LevelDecision::beta_union, "sum_k beta_ck.")
      .def_readonly("accepted", &LevelDecision::accepted, "beta_union <= risk.")
      .def_readonly("time_s", &LevelDecision::time_s, "Seconds for this level.")
      .def("__repr__", [](const LevelDecision& l) {
        return fmt::format("LevelDecision(n={}, chosen={}, beta_union={:.4g}, accepted={})", l.n, l.chosen,
                           l.beta_union, pyb(l.accepted));
      });

  py::class_<Decision>(m, "Decision", py::dynamic_attr(), "The result of decide.")
      .def_readonly("names", &Decision::names, "Candidate names.")
      .def_readonly("chosen", &Decision::chosen, "Index of the chosen candidate.")
      .def_property_readonly(
          "chosen_name",
          [](const Decision& d) -> py::object {
            if (d.chosen < 0 || static_cast<std::size_t>(d.chosen) >= d.names.size()) return py::none();
            return py::str(d.names[static_cast<std::size_t>(d.chosen)]);
          },
          "Name of the chosen candidate.")
      .def_readonly("n", &Decision::n, "The accepted level, or N when none was.")
      .def_readonly("guaranteed", &Decision::guaranteed, "A level met the risk.")
      .def_readonly("levels", &Decision::levels, "Every level tried (LevelDecision), in order.")
      .def_readonly("objectives", &Decision::objectives, "Objectives at the decision.")
      .def_readonly("beta", &Decision::beta, "beta against the chosen one at the accepted level.")
      .def_readonly("beta_union", &Decision::beta_union, "sum of beta at the accepted level.")
      .def_readonly("delta", &Decision::delta, "Delta.")
      .def_readonly("risk", &Decision::risk, "risk.")
      .def_readonly("time_tree_s", &Decision::time_tree_s, "Seconds building the trees (once).")
      .def_readonly("tree_reuse_saved_s", &Decision::tree_reuse_saved_s, "(levels tried - 1) x time_tree_s.")
      .def_readonly("time_decision_s", &Decision::time_decision_s, "Seconds for the whole decision.")
      .def_readonly("time_full_estimate_s", &Decision::time_full_estimate_s,
                    "Seconds an evaluation with N particles takes.")
      .def_readonly("time_full_measured", &Decision::time_full_measured, "time_full_estimate_s was measured.")
      .def_readonly("validated", &Decision::validated, "The original returns were computed (params.validate).")
      .def_readonly("original_objectives", &Decision::original_objectives, "Objectives with N particles (validated).")
      .def_readonly("original_best", &Decision::original_best, "Best candidate with N particles (validated).")
      .def_readonly("actual_loss_tdf_union", &Decision::actual_loss_tdf_union,
                    "P(max_k L_ck > Delta) with the original returns (validated).")
      .def_readonly("speedup", &Decision::speedup, "Time with N particles / time of the decision (validated).")
      .def_property_readonly(
          "statement",
          [](const Decision& d) {
            if (d.chosen < 0) return std::string("no decision");
            const std::string& name = d.names[static_cast<std::size_t>(d.chosen)];
            return d.guaranteed
                       ? fmt::format(
                             "with n = {}, the chosen plan '{}' loses more than Delta = {} against any alternative "
                             "with probability at most {:.4g} <= risk = {}",
                             d.n, name, d.delta, d.beta_union, d.risk)
                       : fmt::format(
                             "no simplification level met risk = {} at Delta = {}; decided with all N = {} particles",
                             d.risk, d.delta, d.n);
          },
          "The guarantee in words (as decision.json's statement).")
      .def("__repr__", [](const Decision& d) {
        return fmt::format("Decision(chosen='{}', n={}, guaranteed={}, beta_union={:.4g})",
                           d.chosen >= 0 ? d.names[static_cast<std::size_t>(d.chosen)] : "", d.n, pyb(d.guaranteed),
                           d.beta_union);
      });

  m.def("_characterize", &run_characterization, py::arg("problem"), py::arg("pi"), py::arg("pi_prime"),
        py::arg("params"), py::arg("progress") = py::none(),
        "Algorithm 1 (internal; use ploss.characterize or ploss.run): releases the GIL, calls progress(phase, done, "
        "total) from the calling thread, stops on Ctrl-C.");
  m.def("_decide", &run_decision, py::arg("problem"), py::arg("candidates"), py::arg("params"),
        py::arg("progress") = py::none(), "decide (internal; use ploss.decide).");
  m.def(
      "_time_policy_calls",
      [](const Policy& p, const ParticleBelief& b, long long calls, int threads) {
        if (calls < 1) throw Error("_time_policy_calls: calls must be >= 1");
        const int depths = p.horizon() > 0 ? p.horizon() : 1;
        py::gil_scoped_release nogil;
        const auto t0 = std::chrono::steady_clock::now();
        detail::parallel_for(calls, threads, [&](long long k) { (void)p.action(b, static_cast<int>(k % depths)); });
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      },
      py::arg("policy"), py::arg("belief"), py::arg("calls"), py::arg("threads") = 0,
      "Seconds for `calls` calls of policy(belief, depth) from the library's OpenMP threads, as the belief "
      "trees make them (internal: the callback cost in docs/PYTHON.md).");
  m.def(
      "project",
      [](const py::object& returns, const std::string& projection, double cvar_level) {
        const auto r = to_doubles(returns, "project: returns");
        return project(r, parse_projection(projection), cvar_level);
      },
      py::arg("returns"), py::arg("projection") = "expectation", py::arg("cvar_level") = 0.1,
      "phi(returns): the mean ('expectation') or CVaR_q ('cvar': the mean of the ceil(q P) smallest).");
}
