#pragma once
// distributed_for: a loop over items divided over the ranks of a Communicator and, within a
// rank, over its OpenMP threads; every rank ends with every item's values.
//
// Items are owned cyclically (item % size == rank): neighbouring items, which cost about the
// same (the beliefs of one tree level, the histories of one n), go to different ranks, so each
// rank gets an equal share of every kind of work, whatever its cost. Each item writes only its
// own `width` values, and every random draw is keyed by the item (rng::Stream), so the values
// are the same bits whichever rank and thread computes them.
#include <atomic>
#include <functional>
#include <vector>

#include "ploss/core/communicator.hpp"

namespace ploss {

// What one rank computed: the base of the per-rank busy times in summary.json.
struct WorkStats {
  double busy_s = 0;    // wall time spent on this rank's own items (its threads at work)
  long long items = 0;  // items this rank computed
};

// The number of items of [0, count) that `rank` of `size` owns (item % size == rank).
inline long long owned_count(long long count, int rank, int size) {
  return rank < count ? (count - rank + size - 1) / size : 0;
}

// Runs body(item, out) for every item of [0, count) this rank owns, on `threads` OpenMP threads
// (<= 0: OpenMP's default); out points to the item's `width` doubles. Returns the count * width
// values of all items, in item order, on every rank. Collective. When the cancel flag rises on
// any rank, or body throws on any rank, every rank throws (agree() in core/communicator.hpp).
// progress(done, count), optional, is called from the calling thread with an estimate of the
// items done over all ranks (this rank's share, scaled).
using ItemBody = std::function<void(long long item, double* out)>;
std::vector<double> distributed_for(const Communicator& comm, long long count, int width, int threads,
                                    const ItemBody& body, const std::atomic<bool>* cancel = nullptr,
                                    WorkStats* stats = nullptr,
                                    const std::function<void(long long, long long)>& progress = {});

}  // namespace ploss
