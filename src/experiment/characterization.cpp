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

#include "ploss/core/error.hpp"
#include "ploss/engine/forest_pass.hpp"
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
  ParticleBelief root;

  // Stage "trees": the forest pass with K = 2.
  bool built = false;
  std::array<BeliefTree, 2> trees;
  ForestProducts products;
  FilterCounters tree_counters;

  // Stage "level k".
  std::vector<char> done;
  std::vector<LevelResult> levels;

  int m() const { return params.simplification.repetitions; }
  int K() const { return static_cast<int>(params.simplification.n.size()); }
  BoundKind kind() const { return params.bounds.kind; }
  // The bounds' time of level k in the tree stage (minmax: the shared pass, under every n).
  double time_bounds_tree(int k) const { return products.time_bounds_s[idx(k)] + products.time_bounds_shared_s; }
  ForestPass pass() const {
    ForestPassParams fp;
    fp.seed = params.seed;
    fp.particles = params.particles;
    fp.tree = params.tree;
    fp.levels = params.simplification.n;
    fp.repetitions = m();
    fp.op = params.simplification.op;
    fp.bounds = params.bounds;
    return ForestPass(problem, std::move(fp));
  }
  ExecutionContext context() {
    return ExecutionContext{comm, params.threads, cancel, progress, &balance, &work};
  }
  void build();
  void level(int k);
  void finalize(LevelResult& lr) const;
};

CharacterizationRun::CharacterizationRun(Problem problem, Policy pi, Policy pi_prime, CharacterizationParams params) {
  params.validate();
  problem.validate();
  (void)check_bounds_fit(problem, params.bounds.kind);
  s_ = std::make_unique<State>(std::move(problem), std::move(pi), std::move(pi_prime), std::move(params));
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

// The trees, the original returns and the per-belief work of (b) and of the probability-one
// bounds (the forest pass with K = 2). A cancelled stage leaves the run unchanged.
void CharacterizationRun::State::build() {
  ForestProducts out;
  auto forest = pass().build({pi, pi_prime}, root, context(), out, extra);
  // Commit.
  std::move(forest.begin(), forest.end(), trees.begin());
  products = std::move(out);
  tree_counters = {};
  for (const auto& t : trees)
    for (const auto& node : t.nodes)
      if (node.depth > 0) tree_counters.add(node.report);
  built = true;
}

// One simplification level: the m simplified returns per history, the bounds and the losses.
void CharacterizationRun::State::level(int k) {
  const ForestPass fp = pass();
  const LevelReplicates reps = fp.replicates(trees, root, products, k, context());
  const auto t_b = Clock::now();
  const HistorySamples hs = fp.samples(trees, products, reps, k);
  LevelResult lr;
  lr.n = params.simplification.n[idx(k)];
  lr.time_simplified_s = products.time_simplified_s[idx(k)] + reps.time_s;
  lr.simplified_counters = reps.counters;
  const int P = trees[0].leaf_count();
  lr.pairs.resize(idx(P));
  for (int i = 0; i < P; ++i) {
    PairSample& s = lr.pairs[idx(i)];
    s.g = trees[0].original_return(i);
    s.g_prime = trees[1].original_return(i);
    s.g_simpl = hs.g_simpl[0][idx(i)];
    s.g_simpl_prime = hs.g_simpl[1][idx(i)];
    s.se = hs.se[0][idx(i)];
    s.se_prime = hs.se[1][idx(i)];
    s.l = hs.lower[0][idx(i)];
    s.u = hs.upper[0][idx(i)];
    s.l_prime = hs.lower[1][idx(i)];
    s.u_prime = hs.upper[1][idx(i)];
    s.loss = ploss_value(s.g, s.g_prime, s.g_simpl, s.g_simpl_prime);
    s.loss_bound = pbloss_value(s.g_simpl, s.l, s.u, s.g_simpl_prime, s.l_prime, s.u_prime);
  }
  lr.time_bounds_s = time_bounds_tree(k) + seconds_since(t_b);
  finalize(lr);
  levels[idx(k)] = std::move(lr);
  done[idx(k)] = 1;
  if (progress) progress("characterization", k + 1, K());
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
  lr.speedup_measured = lr.time_simplified_s > 0 ? products.time_original_s / lr.time_simplified_s : 0.0;
}

Characterization CharacterizationRun::result() const {
  Characterization c;
  c.alpha = s_->params.bounds.effective_alpha();
  if (s_->kind() == BoundKind::kClt) {
    c.z = s_->params.bounds.z_value();
    c.kappa = clt_kappa(s_->params.simplification.op);
  }
  c.pairs = s_->built ? s_->trees[0].leaf_count() : 0;
  c.time_tree_s = s_->products.time_tree_s;
  c.time_original_s = s_->products.time_original_s;
  c.tree_counters = s_->tree_counters;
  c.time_total_s = c.time_tree_s + c.time_original_s;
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
  for (const auto& f : kFilterCounterFields) w.pod(c.*f.member);
}
FilterCounters read_counters(Reader& r) {
  FilterCounters c;
  for (const auto& f : kFilterCounterFields) {
    c.*f.member = r.pod<long long>();
    if (c.*f.member < 0) Reader::damaged("a counter is negative");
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
    const ForestProducts& fp = s_->products;
    for (int p = 0; p < 2; ++p) {
      write_nested(w, fp.rep_b[idx(p)]);
      write_nested(w, fp.step_lo[idx(p)]);
      write_nested(w, fp.step_hi[idx(p)]);
    }
    w.pod(fp.time_tree_s);
    w.pod(fp.time_original_s);
    w.vec(fp.time_simplified_s);
    std::vector<double> time_bounds(idx(s_->K()));
    for (int k = 0; k < s_->K(); ++k) time_bounds[idx(k)] = s_->time_bounds_tree(k);
    w.vec(time_bounds);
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
    ForestProducts& fp = next.products;
    fp = ForestProducts{};
    fp.rep_b.resize(2);
    fp.step_lo.resize(2);
    fp.step_hi.resize(2);
    const bool op_b = next.params.simplification.op == SimplificationOperator::kB;
    for (int p = 0; p < 2; ++p) {
      fp.rep_b[idx(p)] = read_nested(r, op_b ? idx(KK) : 0, nodes * idx(mm));
      fp.step_lo[idx(p)] = read_nested(r, bound_rows, nodes);
      fp.step_hi[idx(p)] = read_nested(r, bound_rows, nodes);
    }
    fp.time_tree_s = r.pod<double>();
    fp.time_original_s = r.pod<double>();
    fp.time_simplified_s = r.vec();
    fp.time_bounds_s = r.vec();  // minmax's shared pass included
    next.tree_counters = read_counters(r);
    if (fp.time_simplified_s.size() != idx(KK) || fp.time_bounds_s.size() != idx(KK))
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
