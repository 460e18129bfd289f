#include "ploss/core/distributed.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <omp.h>
#include <stdexcept>

#include "core/parallel.hpp"

namespace ploss {

void LoadBalance::start(std::vector<double> speeds) {
  detail::require(!speeds.empty(), "LoadBalance::start", "needs one speed per rank");
  for (double& v : speeds) v = std::isfinite(v) && v > 0 ? v : 1.0;
  speed_ = std::move(speeds);
  update_shares();
}

void LoadBalance::update_shares() {
  double sum = 0;
  for (double v : speed_) sum += v;
  const double floor = sum / static_cast<double>(speed_.size()) / 20;
  for (double& v : speed_) v = std::max(v, floor);
  sum = 0;
  for (double v : speed_) sum += v;
  share_.resize(speed_.size());
  cum_.resize(speed_.size());
  double c = 0;
  for (std::size_t r = 0; r < speed_.size(); ++r) {
    share_[r] = speed_[r] / sum;
    c += share_[r];
    cum_[r] = c;  // the upper end of rank r's interval
  }
  cum_.back() = 2.0;  // every u in [0, 1) lands somewhere
}

int LoadBalance::owner(long long item) const {
  constexpr double kPhi = 0.6180339887498949;  // (sqrt(5) - 1) / 2
  const double x = (static_cast<double>(item) + 0.5) * kPhi;
  const double u = x - std::floor(x);
  return static_cast<int>(std::upper_bound(cum_.begin(), cum_.end(), u) - cum_.begin());
}

void LoadBalance::observe(const std::vector<double>& busy_s, const std::vector<long long>& items) {
  if (busy_s.size() != speed_.size() || items.size() != speed_.size()) return;
  if (*std::max_element(busy_s.begin(), busy_s.end()) < 0.02) return;
  // Relative speeds, each against the mean of those measured.
  std::vector<double> rate(speed_.size(), 0.0);
  double rate_sum = 0, speed_sum = 0;
  int measured = 0;
  for (std::size_t r = 0; r < speed_.size(); ++r)
    if (items[r] > 0 && busy_s[r] > 0) {
      rate[r] = static_cast<double>(items[r]) / busy_s[r];
      rate_sum += rate[r];
      speed_sum += speed_[r];
      ++measured;
    }
  if (measured < 2) return;
  for (std::size_t r = 0; r < speed_.size(); ++r)
    if (rate[r] > 0) speed_[r] = 0.5 * speed_[r] + 0.5 * rate[r] / rate_sum * speed_sum;
  update_shares();
}

std::vector<double> distributed_for(const ExecutionContext& ctx, long long count, int width, const ItemBody& body,
                                    const std::string& progress_phase) {
  detail::require(count >= 0 && width >= 0, "distributed_for", "count and width must be >= 0");
  const Communicator& comm = ctx.communicator();
  LoadBalance* const balance = ctx.balance;
  WorkStats* const stats = ctx.work;
  const bool progress = !progress_phase.empty() && ctx.progress;
  const int rank = comm.rank(), size = comm.size();
  const int nt = ctx.resolved_threads();
  if (balance && size > 1 && !balance->started()) {
    std::vector<double> speeds;
    for (const double t : all_gather_doubles(comm, std::vector<double>{static_cast<double>(nt)})) speeds.push_back(t);
    balance->start(std::move(speeds));
  }
  const bool balanced = balance && size > 1;
  // This rank's items, in increasing order.
  std::vector<long long> items;
  if (!balanced) {
    for (long long i = rank; i < count; i += size) items.push_back(i);
  } else {
    for (long long i = 0; i < count; ++i)
      if (balance->owner(i) == rank) items.push_back(i);
  }
  const auto mine = static_cast<long long>(items.size());
  const auto w = static_cast<std::size_t>(width);
  // Its values, then (with several ranks) its busy time and item count for the balance.
  std::vector<double> local(static_cast<std::size_t>(mine) * w + (size > 1 ? 2 : 0));
  std::atomic<long long> done{0};
  double busy = 0;
  agreed(comm, [&] {
    const auto t0 = std::chrono::steady_clock::now();
    detail::parallel_for(
        mine, nt,
        [&](long long j) {
          body(items[static_cast<std::size_t>(j)], local.data() + static_cast<std::size_t>(j) * w);
          const long long d = ++done;
          // From the calling thread only: the callback need not be thread-safe.
          if (progress && omp_get_thread_num() == 0) ctx.progress(progress_phase, d * count / mine, count);
        },
        ctx.cancel);
    busy = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  if (stats) {  // the time at work, not the wait for the other ranks
    stats->busy_s += busy;
    stats->items += mine;
    stats->share = balanced ? balance->shares()[static_cast<std::size_t>(rank)] : 1.0 / size;
  }
  if (size == 1) return local;
  local[local.size() - 2] = busy;
  local[local.size() - 1] = static_cast<double>(mine);
  const std::vector<double> all = all_gather_doubles(comm, local);
  // Unpack rank by rank: rank q's items are those it owns, in increasing order.
  std::vector<std::vector<long long>> owned(static_cast<std::size_t>(size));
  for (long long i = 0; i < count; ++i)
    owned[static_cast<std::size_t>(balanced ? balance->owner(i) : static_cast<int>(i % size))].push_back(i);
  std::vector<double> out(static_cast<std::size_t>(count) * w);
  std::vector<double> busy_all(static_cast<std::size_t>(size));
  std::vector<long long> items_all(static_cast<std::size_t>(size));
  std::size_t at = 0;
  for (int q = 0; q < size; ++q) {
    const auto& oq = owned[static_cast<std::size_t>(q)];
    if (at + oq.size() * w + 2 > all.size())
      throw std::runtime_error("distributed_for: the ranks gathered fewer values than they own");
    for (long long i : oq) {
      std::memcpy(out.data() + static_cast<std::size_t>(i) * w, all.data() + at, w * sizeof(double));
      at += w;
    }
    busy_all[static_cast<std::size_t>(q)] = all[at];
    items_all[static_cast<std::size_t>(q)] = static_cast<long long>(all[at + 1]);
    at += 2;
  }
  if (at != all.size()) throw std::runtime_error("distributed_for: the ranks gathered an unexpected number of values");
  if (balanced) balance->observe(busy_all, items_all);
  return out;
}

}  // namespace ploss
