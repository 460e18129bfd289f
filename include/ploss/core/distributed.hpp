#pragma once
// distributed_for: a loop over items divided over the ranks of a Communicator and, within a
// rank, over its OpenMP threads; every rank ends with every item's values.
//
// Who computes which item: without a LoadBalance, item % size == rank (equal shares); with one,
// shares that follow the ranks' measured speed, so that a node with more or faster cores gets
// more items (a cluster of 20- and 40-core nodes). Either way neighbouring items, which cost
// about the same (the beliefs of one tree level, the histories of one n), are spread over all
// ranks, so each rank gets its share of every kind of work, whatever its cost. Each item writes
// only its own `width` values, and every random draw is keyed by the item (rng::Stream), so the
// values are the same bits whichever rank and thread computes them.
#include <functional>
#include <string>
#include <vector>

#include "ploss/core/communicator.hpp"
#include "ploss/core/execution.hpp"

namespace ploss {

// What one rank computed: the base of the per-rank busy times in summary.json.
struct WorkStats {
  double busy_s = 0;    // wall time spent on this rank's own items (its threads at work)
  long long items = 0;  // items this rank computed
  double share = 1;     // this rank's share of the last loop's items (LoadBalance)
};

// The number of items of [0, count) that `rank` of `size` owns (item % size == rank).
inline long long owned_count(long long count, int rank, int size) {
  return rank < count ? (count - rank + size - 1) / size : 0;
}

// The ranks' shares of the items, learnt from their speed. Invariants: shares() has one entry
// per rank, each > 0, summing to 1; every rank holds the same bits (it learns only from values
// that every rank has), so every rank computes the same owner() for every item.
class LoadBalance {
 public:
  // Speeds to start from (e.g. each rank's thread count); any positive scale.
  void start(std::vector<double> speeds);
  bool started() const { return !speed_.empty(); }
  const std::vector<double>& shares() const { return share_; }
  // The rank whose share interval [c_r, c_r+1) holds frac((item + 1/2) phi), phi = golden ratio
  // conjugate: a low-discrepancy sequence, so every range of items is divided in proportion to
  // the shares, within a few items.
  int owner(long long item) const;
  // Learns from one loop: each rank's busy time and item count (the same arrays on every rank).
  // The relative speed items / busy enters an exponential average (weight 1/2); loops shorter
  // than 20 ms are too noisy and are ignored; no rank's share falls below 1/20 of the mean.
  void observe(const std::vector<double>& busy_s, const std::vector<long long>& items);

 private:
  void update_shares();
  std::vector<double> speed_, share_, cum_;
};

// Runs body(item, out) for every item of [0, count) this rank owns, on ctx's threads; out points
// to the item's `width` doubles. Returns the count * width values of all items, in item order, on
// every rank. Collective over ctx's communicator. When ctx's cancel flag rises on any rank, or
// body throws on any rank, every rank throws (agree() in core/communicator.hpp).
// With a phase name, ctx.progress(phase, done, count) is called from the calling thread with an
// estimate of the items done over all ranks (this rank's share, scaled).
// ctx.balance (optional): the shares to use, started from the ranks' thread counts on first use
// and updated from this loop's busy times; ctx.work (optional) gets this rank's busy time and items.
using ItemBody = std::function<void(long long item, double* out)>;
std::vector<double> distributed_for(const ExecutionContext& ctx, long long count, int width, const ItemBody& body,
                                    const std::string& progress_phase = {});

}  // namespace ploss
