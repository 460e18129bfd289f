// CharacterizationRun's checkpoint payload: the finished stages, bit for bit, inside the sealed
// frame of ploss/experiment/checkpoint.hpp (format version 3).
#include <algorithm>
#include <cstring>
#include <fmt/format.h>
#include <istream>
#include <iterator>
#include <ostream>
#include <string>
#include <string_view>

#include "characterization_state.hpp"
#include "ploss/core/error.hpp"
#include "ploss/experiment/checkpoint.hpp"

namespace ploss {

using detail::idx;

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

}  // namespace ploss
