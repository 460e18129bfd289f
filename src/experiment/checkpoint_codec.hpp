#pragma once
// Internal: the byte codec of the checkpoint payloads (`ploss run`'s characterization_checkpoint.cpp
// and `ploss decide`'s decision_checkpoint.cpp), inside the sealed frame of
// ploss/experiment/checkpoint.hpp. The reader trusts nothing: every size is checked against the
// bytes left, and a tree's shape against the tree parameters (check_tree_shape), so that even a
// payload with a valid checksum cannot make a caller index out of range.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fmt/format.h>
#include <string>
#include <string_view>
#include <vector>

#include "ploss/core/error.hpp"
#include "ploss/core/types.hpp"
#include "ploss/engine/forest_pass.hpp"
#include "ploss/filter/particle_filter.hpp"
#include "ploss/tree/belief_tree.hpp"

namespace ploss::detail {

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

inline void write_counters(Writer& w, const FilterCounters& c) {
  for (const auto& f : kFilterCounterFields) w.pod(c.*f.member);
}
inline FilterCounters read_counters(Reader& r) {
  FilterCounters c;
  for (const auto& f : kFilterCounterFields) {
    c.*f.member = r.pod<long long>();
    if (c.*f.member < 0) Reader::damaged("a counter is negative");
  }
  return c;
}
inline void write_nested(Writer& w, const std::vector<std::vector<double>>& v) {
  w.pod<std::uint64_t>(v.size());
  for (const auto& x : v) w.vec(x);
}
// rows x cols doubles, exactly (rows = 0: the run has none of these).
inline std::vector<std::vector<double>> read_nested(Reader& r, std::size_t rows, std::size_t cols) {
  std::vector<std::vector<double>> v(r.count(sizeof(std::uint64_t)));
  if (v.size() != rows) Reader::damaged("a table has the wrong number of rows");
  for (auto& x : v) {
    x = r.vec();
    if (x.size() != cols) Reader::damaged("a table has the wrong number of columns");
  }
  return v;
}

// A belief tree: its level offsets and every node (shape, vectors, reward, state reward, filter report).
inline void write_tree(Writer& w, const BeliefTree& t) {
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
    w.pod(nd.state_reward);
    w.pod<std::uint8_t>(nd.report.resampled);
    w.pod(nd.report.posterior_ess);
    w.pod(nd.report.max_log_likelihood);
    w.pod<std::uint8_t>(nd.report.likelihood_underflow);
    w.pod<std::uint8_t>(nd.report.no_support);
    w.pod<std::uint8_t>(nd.report.ess_collapse);
    w.pod<std::int32_t>(nd.report.variance_floor_hits);
  }
}
// The reader of write_tree; the tree must have the shape build_coupled_forest gives for `params`.
inline void read_tree(Reader& r, BeliefTree& t, const TreeParams& params, int action_dim, int obs_dim, int state_dim,
                      int particles) {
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
    nd.state_reward = r.pod<double>();
    nd.report.resampled = r.flag();
    nd.report.posterior_ess = r.pod<double>();
    nd.report.max_log_likelihood = r.pod<double>();
    nd.report.likelihood_underflow = r.flag();
    nd.report.no_support = r.flag();
    nd.report.ess_collapse = r.flag();
    nd.report.variance_floor_hits = r.pod<std::int32_t>();
  }
  check_tree_shape(t, params, action_dim, obs_dim, state_dim, particles, "checkpoint: damaged");
}

// The products of a forest pass (ForestProducts), every field, in one layout for both payloads:
//   per tree p: rep_b[p], step_lo[p], step_hi[p] (write_nested's tables); then belief_lo,
//   belief_hi (tables); then time_tree_s, time_original_s, time_simplified_s (vec), time_bounds_s
//   (vec), time_bounds_shared_s, estimate_per_belief_s, time_belief_bounds_s.
// read_products(write_products(p)) == p, bit for bit.
inline void write_products(Writer& w, const ForestProducts& fp) {
  for (std::size_t p = 0; p < fp.rep_b.size(); ++p) {
    write_nested(w, fp.rep_b[p]);
    write_nested(w, fp.step_lo[p]);
    write_nested(w, fp.step_hi[p]);
  }
  write_nested(w, fp.belief_lo);
  write_nested(w, fp.belief_hi);
  w.pod(fp.time_tree_s);
  w.pod(fp.time_original_s);
  w.vec(fp.time_simplified_s);
  w.vec(fp.time_bounds_s);
  w.pod(fp.time_bounds_shared_s);
  w.pod(fp.estimate_per_belief_s);
  w.pod(fp.time_belief_bounds_s);
}
// The reader of write_products for `trees` trees of `nodes` nodes each: every table must have
// the shape the pass `pass` makes (ForestPassParams::rep_b_rows, step_bound_rows; belief bounds
// per tree where its plan has intervals), every per-level time one entry per level.
inline ForestProducts read_products(Reader& r, std::size_t trees, std::size_t nodes, const ForestPassParams& pass) {
  ForestProducts fp;
  fp.rep_b.resize(trees);
  fp.step_lo.resize(trees);
  fp.step_hi.resize(trees);
  for (std::size_t p = 0; p < trees; ++p) {
    fp.rep_b[p] = read_nested(r, pass.rep_b_rows(), nodes * static_cast<std::size_t>(pass.repetitions));
    fp.step_lo[p] = read_nested(r, pass.step_bound_rows(), nodes);
    fp.step_hi[p] = read_nested(r, pass.step_bound_rows(), nodes);
  }
  const std::size_t belief_rows = pass.plan.has_intervals() ? trees : 0;
  fp.belief_lo = read_nested(r, belief_rows, nodes);
  fp.belief_hi = read_nested(r, belief_rows, nodes);
  fp.time_tree_s = r.pod<double>();
  fp.time_original_s = r.pod<double>();
  fp.time_simplified_s = r.vec();
  fp.time_bounds_s = r.vec();
  fp.time_bounds_shared_s = r.pod<double>();
  fp.estimate_per_belief_s = r.pod<double>();
  fp.time_belief_bounds_s = r.pod<double>();
  if (fp.time_simplified_s.size() != pass.levels.size() || fp.time_bounds_s.size() != pass.levels.size())
    Reader::damaged("the level count differs");
  return fp;
}

// The first bytes of a `ploss decide` checkpoint's payload: a run's payload begins with the
// length of its fingerprint instead, so each command refuses the other's checkpoint by name.
inline constexpr char kDecisionPayloadMagic[8] = {'P', 'L', 'O', 'S', 'S', 'D', 'E', 'C'};
inline bool is_decision_payload(std::string_view payload) {
  return payload.size() >= sizeof kDecisionPayloadMagic &&
         std::memcmp(payload.data(), kDecisionPayloadMagic, sizeof kDecisionPayloadMagic) == 0;
}

}  // namespace ploss::detail
