// CharacterizationRun's checkpoint payload: the finished stages, bit for bit, inside the sealed
// frame of ploss/experiment/checkpoint.hpp (format version 5).
//
// Payload (native byte order): the fingerprint (string); built (flag); if built, the two trees
// (checkpoint_codec.hpp's tree format) and the products (its products format, shared with the
// decision checkpoint); the level count, then per level done (flag) and, if done, n, its times,
// its filter counters and its pairs (PairSample each). The trees' filter counters are not stored:
// they are the sums of the trees' reports.
#include <cstring>
#include <string>
#include <string_view>

#include "characterization_state.hpp"
#include "checkpoint_codec.hpp"
#include "ploss/core/error.hpp"
#include "ploss/experiment/checkpoint.hpp"

namespace ploss {

using detail::idx;

// The payload of the sealed frame (experiment/checkpoint.hpp). Its reader trusts nothing: every
// size is checked against the bytes left and against the run's parameters, and the trees' shape
// against the tree parameters, so that even a payload with a valid checksum cannot make the run
// index out of range (fuzz/fuzz_checkpoint.cpp).

namespace {

using detail::read_counters;
using detail::Reader;
using detail::write_counters;
using detail::Writer;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

std::string CharacterizationRun::seal(std::string_view fingerprint) const {
  Writer w;
  w.str(std::string(fingerprint));
  w.pod<std::uint8_t>(s_->built);
  if (s_->built) {
    for (const auto& t : s_->trees) detail::write_tree(w, t);
    detail::write_products(w, s_->products);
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
  return seal_checkpoint(w.o, fingerprint);
}

void CharacterizationRun::resume(std::string_view file, std::string_view fingerprint) {
  Reader r{open_checkpoint(file, fingerprint)};
  if (detail::is_decision_payload(r.in))
    throw Error("checkpoint: a `ploss decide` checkpoint, not a `ploss run` one");
  if (r.str() != fingerprint) throw Error("checkpoint: it was made with another configuration");
  State next = *s_;  // load into a copy: a damaged checkpoint leaves the run as it was
  const int KK = next.K();
  next.built = r.flag();
  if (next.built) {
    const int policies_dims[2] = {next.pi.action_dim(), next.pi_prime.action_dim()};
    for (int p = 0; p < 2; ++p) {
      detail::read_tree(r, next.trees[idx(p)], next.params.tree, policies_dims[p], next.problem.observation.obs_dim(),
                        next.problem.prior.dim(), next.params.particles);
    }
    next.products =
        detail::read_products(r, 2, next.trees[0].nodes.size(), forest_pass_params(next.params, next.params.simplification));
    next.tree_counters = next.counters_of_trees();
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
