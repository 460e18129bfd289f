#include "ploss/experiment/characterization.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <istream>
#include <iterator>
#include <ostream>
#include <string_view>

#include "ploss/bounds/entropy_analytic.hpp"
#include "ploss/core/error.hpp"
#include "ploss/core/distributed.hpp"
#include "ploss/experiment/checkpoint.hpp"

namespace ploss {

void CharacterizationParams::validate() const {
  detail::require(particles >= 2, "belief.particles", fmt::format("must be >= 2, got {}", particles));
  tree.validate();
  simplification.validate(particles);
  bounds.validate();
  detail::require(std::isfinite(delta_step) && delta_step > 0, "characterization.delta_step",
                  fmt::format("must be finite and > 0, got {}", delta_step));
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void add_counters(FilterCounters& into, const FilterCounters& c) {
  into.updates += c.updates;
  into.resampled += c.resampled;
  into.likelihood_underflow += c.likelihood_underflow;
  into.no_support += c.no_support;
  into.ess_collapse += c.ess_collapse;
  into.variance_floor += c.variance_floor;
}

std::size_t idx(long long v) { return static_cast<std::size_t>(v); }

}  // namespace

struct CharacterizationRun::State {
  State(Problem pr, Policy a, Policy b, CharacterizationParams c)
      : problem(std::move(pr)), pi(std::move(a)), pi_prime(std::move(b)), params(std::move(c)) {}
  Problem problem;
  Policy pi, pi_prime;
  CharacterizationParams params;
  ProgressFn progress;
  const std::atomic<bool>* cancel = nullptr;
  TreeLevelVisitor extra;
  const Communicator* comm = &serial_communicator();
  WorkStats work;       // this rank's share of the distributed work, this process only
  LoadBalance balance;  // the ranks' shares, learnt stage by stage (not checkpointed)
  EntropyBoundParams ebp{0, 0};
  ParticleBelief root;

  // Stage "trees".
  bool built = false;
  std::array<BeliefTree, 2> trees;
  // (b) replicates [p][k][node * m + r]; per-step bounds [p][k][node] (minmax: k = 0 only).
  std::array<std::vector<std::vector<double>>, 2> rep_b, step_lo, step_hi;
  double time_tree = 0, time_original = 0;
  std::vector<double> time_simpl_tree, time_bounds_tree;  // per level, spent in the tree stage
  FilterCounters tree_counters;

  // Stage "level k".
  std::vector<char> done;
  std::vector<LevelResult> levels;

  int m() const { return params.simplification.repetitions; }
  int K() const { return static_cast<int>(params.simplification.n.size()); }
  bool op_b() const { return params.simplification.op == SimplificationOperator::kB; }
  BoundKind kind() const { return params.bounds.kind; }
  void report(const std::string& phase, long long d, long long t) const {
    if (progress) progress(phase, d, t);
  }
  void check_cancel() const {
    if (cancel && cancel->load()) throw Cancelled();
  }
  void build();
  void level(int k);
  void finalize(LevelResult& lr) const;
};

CharacterizationRun::CharacterizationRun(Problem problem, Policy pi, Policy pi_prime, CharacterizationParams params) {
  params.validate();
  problem.validate();
  const BoundKind kind = params.bounds.kind;
  detail::require(kind != BoundKind::kMinMax || problem.reward.kind == RewardSpec::Kind::kMeanState, "bounds.kind",
                  "minmax bounds hold for the mean_state reward only");
  detail::require(kind != BoundKind::kEntropyAnalytic || problem.reward.kind == RewardSpec::Kind::kEntropy,
                  "bounds.kind", "entropy_analytic bounds hold for the entropy reward only");
  if (kind == BoundKind::kEntropyAnalytic) {
    const auto mx = problem.transition.max_log_pdf();
    const auto mz = problem.observation.max_log_pdf();
    detail::require(mx.has_value() && mz.has_value(), "bounds.kind",
                    "entropy_analytic needs transition and observation models with max_log_pdf()");
  }
  s_ = std::make_unique<State>(std::move(problem), std::move(pi), std::move(pi_prime), std::move(params));
  if (kind == BoundKind::kEntropyAnalytic)
    s_->ebp = {*s_->problem.transition.max_log_pdf(), *s_->problem.observation.max_log_pdf()};
  rng::Stream prior_stream(s_->params.seed, rng::Purpose::kPrior);
  s_->root = ParticleBelief::sample(s_->problem.prior, s_->params.particles, prior_stream);
  s_->done.assign(idx(s_->K()), 0);
  s_->levels.resize(idx(s_->K()));
  for (int k = 0; k < s_->K(); ++k) s_->levels[idx(k)].n = s_->params.simplification.n[idx(k)];
}

CharacterizationRun::~CharacterizationRun() = default;
CharacterizationRun::CharacterizationRun(CharacterizationRun&&) noexcept = default;
CharacterizationRun& CharacterizationRun::operator=(CharacterizationRun&&) noexcept = default;

void CharacterizationRun::set_progress(ProgressFn progress) { s_->progress = std::move(progress); }
void CharacterizationRun::set_cancel_flag(const std::atomic<bool>* flag) { s_->cancel = flag; }
void CharacterizationRun::set_tree_visitor(TreeLevelVisitor visitor) { s_->extra = std::move(visitor); }
void CharacterizationRun::set_communicator(const Communicator* comm) {
  s_->comm = comm ? comm : &serial_communicator();
}
const Communicator& CharacterizationRun::communicator() const { return *s_->comm; }
const WorkStats& CharacterizationRun::work() const { return s_->work; }
bool CharacterizationRun::trees_built() const { return s_->built; }
int CharacterizationRun::level_count() const { return s_->K(); }
bool CharacterizationRun::level_done(int k) const { return s_->done.at(idx(k)) != 0; }
const CharacterizationParams& CharacterizationRun::params() const { return s_->params; }
const ParticleBelief& CharacterizationRun::root() const { return s_->root; }
const std::array<BeliefTree, 2>& CharacterizationRun::trees() const {
  detail::require(s_->built, "CharacterizationRun::trees", "the trees are not built yet");
  return s_->trees;
}

bool CharacterizationRun::complete() const {
  if (!s_->built) return false;
  for (char d : s_->done)
    if (!d) return false;
  return true;
}

void CharacterizationRun::build_trees() {
  if (!s_->built) s_->build();
}

void CharacterizationRun::run_level(int k) {
  detail::require(k >= 0 && k < s_->K(), "CharacterizationRun::run_level", "level index out of range");
  build_trees();
  if (!s_->done[idx(k)]) s_->level(k);
}

void CharacterizationRun::run_all() {
  build_trees();
  for (int k = 0; k < s_->K(); ++k) run_level(k);
}

// The trees, the original returns, and the per-belief work of (b) and of the probability-one
// bounds, level by level while the filter steps are alive. Everything goes to locals first, so a
// cancelled stage leaves the run unchanged.
void CharacterizationRun::State::build() {
  const auto t_start = Clock::now();
  const int N = params.particles;
  const int mm = m();
  const int KK = K();
  const auto& ns = params.simplification.n;
  const std::uint64_t seed = params.seed;
  const int threads = params.threads;

  long long total_nodes = 0;
  for (int l = 0; l <= params.tree.horizon; ++l) total_nodes += beliefs_at_depth(params.tree, l);
  std::array<std::vector<std::vector<double>>, 2> rb, lo, hi;
  for (int p = 0; p < 2; ++p) {
    if (op_b()) rb[idx(p)].assign(idx(KK), std::vector<double>(idx(total_nodes * mm)));
    if (kind() != BoundKind::kClt) {
      const int kb = kind() == BoundKind::kMinMax ? 1 : KK;
      lo[idx(p)].assign(idx(kb), std::vector<double>(idx(total_nodes)));
      hi[idx(p)].assign(idx(kb), std::vector<double>(idx(total_nodes)));
    }
  }
  double t_visit = 0, t_original = 0;
  std::vector<double> t_simpl(idx(KK), 0.0), t_bounds(idx(KK), 0.0);

  auto visit = [&](const TreeLevel& level) {
    agreed(*comm, [&] { check_cancel(); });  // every rank stops, or none
    const auto t_v = Clock::now();
    const long long per_tree = static_cast<long long>(level.steps[0]->size());
    auto locate = [&](long long item, int& p, int& pos, int& node) {
      p = item < per_tree ? 0 : 1;
      pos = static_cast<int>(item - p * per_tree);
      node = level.offset[idx(p)] + pos;
    };
    auto step_at = [&](int p, int pos) -> const FilterStep& { return (*level.steps[idx(p)])[idx(pos)]; };
    auto scatter_bounds = [&](std::size_t kb, const std::vector<double>& b) {
      for (long long item = 0; item < 2 * per_tree; ++item) {
        int p, pos, node;
        locate(item, p, pos, node);
        lo[idx(p)][kb][idx(node)] = b[2 * idx(item)];
        hi[idx(p)][kb][idx(node)] = b[2 * idx(item) + 1];
      }
    };
    // Original rewards, N particles.
    auto t0 = Clock::now();
    const auto rewards = distributed_for(
        *comm, 2 * per_tree, 1, threads,
        [&](long long item, double* out) {
          int p, pos, node;
          locate(item, p, pos, node);
          out[0] = problem.reward(step_at(p, pos), problem.transition);
        },
        cancel, &work, {}, &balance);
    for (long long item = 0; item < 2 * per_tree; ++item) {
      int p, pos, node;
      locate(item, p, pos, node);
      level.trees[idx(p)]->nodes[idx(node)].reward = rewards[idx(item)];
    }
    t_original += seconds_since(t0);
    // (b): m subsampled rewards per belief and n.
    if (op_b()) {
      for (int k = 0; k < KK; ++k) {
        const int n = ns[idx(k)];
        t0 = Clock::now();
        const auto reps = distributed_for(
            *comm, 2 * per_tree, mm, threads,
            [&](long long item, double* out) {
              int p, pos, node;
              locate(item, p, pos, node);
              for (int r = 0; r < mm; ++r)
                out[r] = problem.reward(subsample_step(step_at(p, pos), subsample_indices(N, n, seed, p, node, r)),
                                        problem.transition);
            },
            cancel, &work, {}, &balance);
        for (long long item = 0; item < 2 * per_tree; ++item) {
          int p, pos, node;
          locate(item, p, pos, node);
          std::copy_n(reps.data() + idx(item) * idx(mm), mm, rb[idx(p)][idx(k)].data() + idx(node) * idx(mm));
        }
        t_simpl[idx(k)] += seconds_since(t0);
      }
    }
    // Per-step probability-one bounds.
    if (kind() == BoundKind::kMinMax) {
      t0 = Clock::now();
      const auto b = distributed_for(
          *comm, 2 * per_tree, 2, threads,
          [&](long long item, double* out) {
            int p, pos, node;
            locate(item, p, pos, node);
            const auto mb = mean_state_minmax(step_at(p, pos), problem.reward.vector);
            out[0] = mb.lower;
            out[1] = mb.upper;
          },
          cancel, &work, {}, &balance);
      scatter_bounds(0, b);
      const double dt = seconds_since(t0);
      for (auto& t : t_bounds) t += dt;  // one shared pass, reported under every n
    } else if (kind() == BoundKind::kEntropyAnalytic) {
      for (int k = 0; k < KK; ++k) {
        const int n = ns[idx(k)];
        t0 = Clock::now();
        const auto b = distributed_for(
            *comm, 2 * per_tree, 2, threads,
            [&](long long item, double* out) {
              int p, pos, node;
              locate(item, p, pos, node);
              // The subset of replicate 0: for (b) the very subset of the simplified reward.
              const auto eb =
                  entropy_bounds(step_at(p, pos), subsample_indices(N, n, seed, p, node, 0), problem.transition, ebp);
              out[0] = -eb.upper;  // rho = -H
              out[1] = -eb.lower;
            },
            cancel, &work, {}, &balance);
        scatter_bounds(idx(k), b);
        t_bounds[idx(k)] += seconds_since(t0);
      }
    }
    agreed(*comm, [&] {  // a failing visitor on one rank stops every rank
      if (extra) extra(level);
    });
    t_visit += seconds_since(t_v);
    report("tree", level.depth, params.tree.horizon);
  };

  auto built_trees = build_coupled_trees(problem, pi, pi_prime, root, params.tree, seed, visit, threads);
  agreed(*comm, [&] { check_cancel(); });
  // Commit.
  trees = std::move(built_trees);
  rep_b = std::move(rb);
  step_lo = std::move(lo);
  step_hi = std::move(hi);
  time_original = t_original;
  time_tree = seconds_since(t_start) - t_visit;
  time_simpl_tree = t_simpl;
  time_bounds_tree = t_bounds;
  tree_counters = {};
  for (const auto& t : trees)
    for (const auto& node : t.nodes)
      if (node.depth > 0) tree_counters.add(node.report);
  built = true;
}

// One simplification level: the m simplified returns per history ((a): n-particle filters along
// the histories; (b): sums of the tree stage's subsampled rewards), the bounds and the losses.
void CharacterizationRun::State::level(int k) {
  const int n = params.simplification.n[idx(k)];
  const int mm = m();
  const std::uint64_t seed = params.seed;
  const int P = trees[0].leaf_count();
  std::array<std::vector<std::vector<int>>, 2> paths;
  for (int p = 0; p < 2; ++p)
    for (int i = 0; i < P; ++i) paths[idx(p)].push_back(trees[idx(p)].path(i));

  LevelResult lr;
  lr.n = n;
  lr.time_simplified_s = time_simpl_tree[idx(k)];
  lr.time_bounds_s = time_bounds_tree[idx(k)];
  std::array<std::vector<double>, 2> R;  // R[p][i * m + r]
  for (auto& v : R) v.assign(idx(P) * idx(mm), 0.0);
  if (op_b()) {
    for (int p = 0; p < 2; ++p)
      for (int i = 0; i < P; ++i)
        for (int r = 0; r < mm; ++r) {
          double s = 0;
          for (int node : paths[idx(p)][idx(i)]) s += rep_b[idx(p)][idx(k)][idx(node) * idx(mm) + idx(r)];
          R[idx(p)][idx(i) * idx(mm) + idx(r)] = s;
        }
  } else {
    const auto t0 = Clock::now();
    const ParticleBelief root_n = simplified_root(root, n, seed);
    // Per history: its m returns, then its filter counters (as doubles: exact below 2^53).
    constexpr int kCounters = 6;
    const std::string phase = fmt::format("simplified n={}", n);
    const auto vals = distributed_for(
        *comm, 2LL * P, mm + kCounters, params.threads,
        [&](long long item, double* out) {
          const int p = item < P ? 0 : 1;
          const int i = static_cast<int>(item - static_cast<long long>(p) * P);
          FilterCounters c;
          simplified_returns_a(problem, root_n, trees[idx(p)], paths[idx(p)][idx(i)], seed, p, i, mm, out, &c);
          double* o = out + mm;
          o[0] = static_cast<double>(c.updates);
          o[1] = static_cast<double>(c.resampled);
          o[2] = static_cast<double>(c.likelihood_underflow);
          o[3] = static_cast<double>(c.no_support);
          o[4] = static_cast<double>(c.ess_collapse);
          o[5] = static_cast<double>(c.variance_floor);
        },
        cancel, &work, [&](long long d, long long t) { report(phase, d, t); }, &balance);
    const std::size_t w = idx(mm + kCounters);
    for (long long item = 0; item < 2LL * P; ++item) {
      const int p = item < P ? 0 : 1;
      const int i = static_cast<int>(item - static_cast<long long>(p) * P);
      const double* v = vals.data() + idx(item) * w;
      std::copy_n(v, mm, R[idx(p)].data() + idx(i) * idx(mm));
      const double* o = v + mm;
      FilterCounters c;
      c.updates = static_cast<long long>(o[0]);
      c.resampled = static_cast<long long>(o[1]);
      c.likelihood_underflow = static_cast<long long>(o[2]);
      c.no_support = static_cast<long long>(o[3]);
      c.ess_collapse = static_cast<long long>(o[4]);
      c.variance_floor = static_cast<long long>(o[5]);
      add_counters(lr.simplified_counters, c);
    }
    lr.time_simplified_s += seconds_since(t0);
  }
  const auto t_b = Clock::now();
  const BoundKind bk = kind();
  const double kappa = clt_kappa(params.simplification.op);
  const double z = bk == BoundKind::kClt ? params.bounds.z_value() : 0.0;
  lr.pairs.resize(idx(P));
  for (int i = 0; i < P; ++i) {
    std::array<double, 2> gs{}, se{}, l{}, u{};
    for (int p = 0; p < 2; ++p) {
      const double* rep = R[idx(p)].data() + idx(i) * idx(mm);
      gs[idx(p)] = rep[0];
      se[idx(p)] = replicate_sd(rep, mm);
      if (bk == BoundKind::kClt) {
        const auto b = clt_bounds(gs[idx(p)], se[idx(p)], kappa, z);
        l[idx(p)] = b.lower;
        u[idx(p)] = b.upper;
      } else {
        const std::size_t kb = bk == BoundKind::kMinMax ? 0 : idx(k);
        for (int node : paths[idx(p)][idx(i)]) {
          l[idx(p)] += step_lo[idx(p)][kb][idx(node)];
          u[idx(p)] += step_hi[idx(p)][kb][idx(node)];
        }
      }
    }
    PairSample& s = lr.pairs[idx(i)];
    s.g = trees[0].original_return(i);
    s.g_prime = trees[1].original_return(i);
    s.g_simpl = gs[0];
    s.g_simpl_prime = gs[1];
    s.se = se[0];
    s.se_prime = se[1];
    s.l = l[0];
    s.u = u[0];
    s.l_prime = l[1];
    s.u_prime = u[1];
    s.loss = ploss_value(s.g, s.g_prime, s.g_simpl, s.g_simpl_prime);
    s.loss_bound = pbloss_value(s.g_simpl, s.l, s.u, s.g_simpl_prime, s.l_prime, s.u_prime);
  }
  lr.time_bounds_s += seconds_since(t_b);
  finalize(lr);
  levels[idx(k)] = std::move(lr);
  done[idx(k)] = 1;
  report("characterization", k + 1, K());
}

// The statistics of a level, from its pairs (also after loading a checkpoint).
void CharacterizationRun::State::finalize(LevelResult& lr) const {
  const double alpha = params.bounds.effective_alpha();
  std::vector<double> L, Lb, gs, gsp, g, gp, l0, u0, l1, u1;
  for (const auto& s : lr.pairs) {
    L.push_back(s.loss);
    Lb.push_back(s.loss_bound);
    gs.push_back(s.g_simpl);
    gsp.push_back(s.g_simpl_prime);
    g.push_back(s.g);
    gp.push_back(s.g_prime);
    l0.push_back(s.l);
    u0.push_back(s.u);
    l1.push_back(s.l_prime);
    u1.push_back(s.u_prime);
  }
  lr.tdf = tdf_curve(L, Lb, alpha, params.delta_step);
  lr.delta_star = delta_star(gs, gsp);
  auto at = [&](double delta, double& pl, double& pb, double& beta) {
    pl = tail_fraction(L, delta);
    pb = tail_fraction(Lb, delta);
    beta = beta_bound(pb, alpha);
  };
  at(0.5 * lr.delta_star, lr.ploss_tdf_half, lr.pbloss_tdf_half, lr.beta_half);
  at(lr.delta_star, lr.ploss_tdf_star, lr.pbloss_tdf_star, lr.beta_star);
  at(0.0, lr.ploss_tdf_zero, lr.pbloss_tdf_zero, lr.beta_zero);
  lr.coverage = coverage(g, l0, u0);
  lr.coverage_prime = coverage(gp, l1, u1);
  lr.bound_dominates = fraction_bound_dominates(L, Lb);
  const double N = params.particles, n = lr.n;
  lr.speedup_predicted = N * N / (n * n * m());
  lr.speedup_measured = lr.time_simplified_s > 0 ? time_original / lr.time_simplified_s : 0.0;
}

Characterization CharacterizationRun::result() const {
  Characterization c;
  c.alpha = s_->params.bounds.effective_alpha();
  if (s_->kind() == BoundKind::kClt) {
    c.z = s_->params.bounds.z_value();
    c.kappa = clt_kappa(s_->params.simplification.op);
  }
  c.pairs = s_->built ? s_->trees[0].leaf_count() : 0;
  c.time_tree_s = s_->time_tree;
  c.time_original_s = s_->time_original;
  c.tree_counters = s_->tree_counters;
  c.time_total_s = s_->time_tree + s_->time_original;
  for (int k = 0; k < s_->K(); ++k) {
    if (!s_->done[idx(k)]) continue;
    c.levels.push_back(s_->levels[idx(k)]);
    c.time_total_s += c.levels.back().time_simplified_s + c.levels.back().time_bounds_s;
  }
  return c;
}

// ---- checkpoints ----------------------------------------------------------------------------
// The payload of the sealed frame (experiment/checkpoint.hpp). Its reader trusts nothing: every
// size is checked against the bytes left and against the run's parameters, and the trees' shape
// against the tree parameters, so that even a payload with a valid checksum cannot make the run
// index out of range (fuzz/fuzz_checkpoint.cpp).

namespace {

struct Writer {
  std::string o;
  template <class T>
  void pod(const T& v) {
    o.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    o.append(s);
  }
  void vec(const std::vector<double>& v) {
    pod<std::uint64_t>(v.size());
    if (!v.empty()) o.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  }
  void vector(const Vector& v) {
    pod<std::int32_t>(static_cast<std::int32_t>(v.size()));
    for (Eigen::Index k = 0; k < v.size(); ++k) pod(v[k]);
  }
};

struct Reader {
  std::string_view in;
  std::size_t at = 0;
  [[noreturn]] static void damaged(const char* what) { throw Error(fmt::format("checkpoint: damaged ({})", what)); }
  void need(std::size_t bytes) {
    if (bytes > in.size() - at) damaged("the payload ends early");
  }
  template <class T>
  T pod() {
    need(sizeof(T));
    T v{};
    std::memcpy(&v, in.data() + at, sizeof(T));
    at += sizeof(T);
    return v;
  }
  // A count of items of `item_bytes` each, which must fit in what is left.
  std::size_t count(std::size_t item_bytes) {
    const auto n = pod<std::uint64_t>();
    if (n > (in.size() - at) / std::max<std::size_t>(item_bytes, 1)) damaged("a size is out of range");
    return static_cast<std::size_t>(n);
  }
  std::string str() {
    const std::size_t n = count(1);
    std::string s(in.substr(at, n));
    at += n;
    return s;
  }
  std::vector<double> vec() {
    std::vector<double> v(count(sizeof(double)));
    if (!v.empty()) std::memcpy(v.data(), in.data() + at, v.size() * sizeof(double));  // data() may be null
    at += v.size() * sizeof(double);
    return v;
  }
  Vector vector() {
    const auto d = pod<std::int32_t>();
    if (d < 0 || d > kMaxDim) damaged("a vector dimension is out of range");
    Vector v(d);
    for (int k = 0; k < d; ++k) v[k] = pod<double>();
    return v;
  }
  bool flag() {
    const auto b = pod<std::uint8_t>();
    if (b > 1) damaged("a flag is neither 0 nor 1");
    return b != 0;
  }
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void write_counters(Writer& w, const FilterCounters& c) {
  w.pod(c.updates);
  w.pod(c.resampled);
  w.pod(c.likelihood_underflow);
  w.pod(c.no_support);
  w.pod(c.ess_collapse);
  w.pod(c.variance_floor);
}
FilterCounters read_counters(Reader& r) {
  FilterCounters c;
  for (long long* f : {&c.updates, &c.resampled, &c.likelihood_underflow, &c.no_support, &c.ess_collapse,
                       &c.variance_floor}) {
    *f = r.pod<long long>();
    if (*f < 0) Reader::damaged("a counter is negative");
  }
  return c;
}
void write_nested(Writer& w, const std::vector<std::vector<double>>& v) {
  w.pod<std::uint64_t>(v.size());
  for (const auto& x : v) w.vec(x);
}
// rows x cols doubles, exactly (rows = 0: the run has none of these).
std::vector<std::vector<double>> read_nested(Reader& r, std::size_t rows, std::size_t cols) {
  std::vector<std::vector<double>> v(r.count(sizeof(std::uint64_t)));
  if (v.size() != rows) Reader::damaged("a table has the wrong number of rows");
  for (auto& x : v) {
    x = r.vec();
    if (x.size() != cols) Reader::damaged("a table has the wrong number of columns");
  }
  return v;
}
}  // namespace

void CharacterizationRun::save_checkpoint(std::ostream& out, const std::string& fingerprint) const {
  Writer w;
  w.str(fingerprint);
  w.pod<std::uint8_t>(s_->built);
  if (s_->built) {
    for (const auto& t : s_->trees) {
      w.pod<std::uint64_t>(t.level_offset.size());
      for (int o : t.level_offset) w.pod<std::int32_t>(o);
      w.pod<std::uint64_t>(t.nodes.size());
      for (const auto& nd : t.nodes) {
        w.pod<std::int32_t>(nd.parent);
        w.pod<std::int32_t>(nd.depth);
        w.pod<std::int32_t>(nd.observation_index);
        w.pod<std::int32_t>(nd.posterior_index);
        w.pod<std::int32_t>(nd.generating_index);
        w.vector(nd.action);
        w.vector(nd.observation);
        w.vector(nd.generating_state);
        w.pod(nd.reward);
        w.pod<std::uint8_t>(nd.report.resampled);
        w.pod(nd.report.posterior_ess);
        w.pod(nd.report.max_log_likelihood);
        w.pod<std::uint8_t>(nd.report.likelihood_underflow);
        w.pod<std::uint8_t>(nd.report.no_support);
        w.pod<std::uint8_t>(nd.report.ess_collapse);
        w.pod<std::int32_t>(nd.report.variance_floor_hits);
      }
    }
    for (int p = 0; p < 2; ++p) {
      write_nested(w, s_->rep_b[idx(p)]);
      write_nested(w, s_->step_lo[idx(p)]);
      write_nested(w, s_->step_hi[idx(p)]);
    }
    w.pod(s_->time_tree);
    w.pod(s_->time_original);
    w.vec(s_->time_simpl_tree);
    w.vec(s_->time_bounds_tree);
    write_counters(w, s_->tree_counters);
  }
  w.pod<std::uint64_t>(s_->done.size());
  for (std::size_t k = 0; k < s_->done.size(); ++k) {
    w.pod<std::uint8_t>(s_->done[k]);
    if (!s_->done[k]) continue;
    const LevelResult& lr = s_->levels[k];
    w.pod<std::int32_t>(lr.n);
    w.pod(lr.time_simplified_s);
    w.pod(lr.time_bounds_s);
    write_counters(w, lr.simplified_counters);
    w.pod<std::uint64_t>(lr.pairs.size());
    for (const auto& ps : lr.pairs) w.pod(ps);
  }
  const std::string sealed = seal_checkpoint(w.o, fingerprint);
  out.write(sealed.data(), static_cast<std::streamsize>(sealed.size()));
  if (!out) throw Error("checkpoint: write failed");
}

void CharacterizationRun::load_checkpoint(std::istream& in, const std::string& fingerprint) {
  std::string file{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad()) throw Error("checkpoint: unreadable");
  Reader r{open_checkpoint(file, fingerprint)};
  if (r.str() != fingerprint) throw Error("checkpoint: it was made with another configuration");
  State next = *s_;  // load into a copy: a damaged checkpoint leaves the run as it was
  const int mm = next.m(), KK = next.K();
  next.built = r.flag();
  if (next.built) {
    const int policies_dims[2] = {next.pi.action_dim(), next.pi_prime.action_dim()};
    for (int p = 0; p < 2; ++p) {
      BeliefTree& t = next.trees[idx(p)];
      t.level_offset.resize(r.count(sizeof(std::int32_t)));
      for (auto& o : t.level_offset) o = r.pod<std::int32_t>();
      t.nodes.resize(r.count(5 * sizeof(std::int32_t)));
      for (auto& nd : t.nodes) {
        nd.parent = r.pod<std::int32_t>();
        nd.depth = r.pod<std::int32_t>();
        nd.observation_index = r.pod<std::int32_t>();
        nd.posterior_index = r.pod<std::int32_t>();
        nd.generating_index = r.pod<std::int32_t>();
        nd.action = r.vector();
        nd.observation = r.vector();
        nd.generating_state = r.vector();
        nd.reward = r.pod<double>();
        nd.report.resampled = r.flag();
        nd.report.posterior_ess = r.pod<double>();
        nd.report.max_log_likelihood = r.pod<double>();
        nd.report.likelihood_underflow = r.flag();
        nd.report.no_support = r.flag();
        nd.report.ess_collapse = r.flag();
        nd.report.variance_floor_hits = r.pod<std::int32_t>();
      }
      check_tree_shape(t, next.params.tree, policies_dims[p], next.problem.observation.obs_dim(),
                       next.problem.prior.dim(), next.params.particles, "checkpoint: damaged");
    }
    const std::size_t nodes = next.trees[0].nodes.size();
    const std::size_t bound_rows = next.kind() == BoundKind::kClt ? 0 : next.kind() == BoundKind::kMinMax ? 1 : idx(KK);
    for (int p = 0; p < 2; ++p) {
      next.rep_b[idx(p)] = read_nested(r, next.op_b() ? idx(KK) : 0, nodes * idx(mm));
      next.step_lo[idx(p)] = read_nested(r, bound_rows, nodes);
      next.step_hi[idx(p)] = read_nested(r, bound_rows, nodes);
    }
    next.time_tree = r.pod<double>();
    next.time_original = r.pod<double>();
    next.time_simpl_tree = r.vec();
    next.time_bounds_tree = r.vec();
    next.tree_counters = read_counters(r);
    if (next.time_simpl_tree.size() != idx(KK) || next.time_bounds_tree.size() != idx(KK))
      Reader::damaged("the level count differs");
  }
  if (r.pod<std::uint64_t>() != idx(KK)) Reader::damaged("the level count differs");
  for (int k = 0; k < KK; ++k) {
    next.done[idx(k)] = r.flag();
    if (!next.done[idx(k)]) continue;
    if (!next.built) Reader::damaged("a level without trees");
    LevelResult lr;
    lr.n = r.pod<std::int32_t>();
    if (lr.n != next.params.simplification.n[idx(k)]) Reader::damaged("a level's n differs");
    lr.time_simplified_s = r.pod<double>();
    lr.time_bounds_s = r.pod<double>();
    lr.simplified_counters = read_counters(r);
    lr.pairs.resize(r.count(sizeof(PairSample)));
    if (lr.pairs.size() != idx(next.trees[0].leaf_count())) Reader::damaged("a level has the wrong number of pairs");
    for (std::size_t i = 0; i < lr.pairs.size(); ++i) {
      // What the level derives from the trees and from the other columns must be what it holds.
      PairSample& ps = lr.pairs[i] = r.pod<PairSample>();
      const int leaf = static_cast<int>(i);
      if (!same_bits(ps.g, next.trees[0].original_return(leaf)) ||
          !same_bits(ps.g_prime, next.trees[1].original_return(leaf)) ||
          !same_bits(ps.loss, ploss_value(ps.g, ps.g_prime, ps.g_simpl, ps.g_simpl_prime)) ||
          !same_bits(ps.loss_bound, pbloss_value(ps.g_simpl, ps.l, ps.u, ps.g_simpl_prime, ps.l_prime, ps.u_prime)))
        Reader::damaged("a sample disagrees with the trees or with itself");
    }
    next.finalize(lr);
    next.levels[idx(k)] = std::move(lr);
  }
  if (r.at != r.in.size()) Reader::damaged("bytes after the last level");
  *s_ = std::move(next);
}

Characterization characterize(const Problem& problem, const Policy& pi, const Policy& pi_prime,
                              const CharacterizationParams& params, const ProgressFn& progress) {
  CharacterizationRun run(problem, pi, pi_prime, params);
  run.set_progress(progress);
  run.run_all();
  return run.result();
}

}  // namespace ploss
