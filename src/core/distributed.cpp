#include "ploss/core/distributed.hpp"

#include <chrono>
#include <cstring>
#include <omp.h>
#include <stdexcept>

#include "ploss/core/parallel.hpp"

namespace ploss {

std::vector<double> distributed_for(const Communicator& comm, long long count, int width, int threads,
                                    const ItemBody& body, const std::atomic<bool>* cancel, WorkStats* stats,
                                    const std::function<void(long long, long long)>& progress) {
  detail::require(count >= 0 && width >= 0, "distributed_for", "count and width must be >= 0");
  const int rank = comm.rank(), size = comm.size();
  const long long mine = owned_count(count, rank, size);
  const auto w = static_cast<std::size_t>(width);
  std::vector<double> local(static_cast<std::size_t>(mine) * w);
  std::atomic<long long> done{0};
  double busy = 0;
  agreed(comm, [&] {
    const auto t0 = std::chrono::steady_clock::now();
    detail::parallel_for(
        mine, threads,
        [&](long long j) {
          body(rank + j * size, local.data() + static_cast<std::size_t>(j) * w);
          const long long d = ++done;
          // From the calling thread only: the callback need not be thread-safe.
          if (progress && omp_get_thread_num() == 0) progress(d * count / mine, count);
        },
        cancel);
    busy = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  if (stats) {  // the time at work, not the wait for the other ranks
    stats->busy_s += busy;
    stats->items += mine;
  }
  if (size == 1) return local;
  const std::vector<double> all = all_gather_doubles(comm, local);
  std::vector<double> out(static_cast<std::size_t>(count) * w);
  std::size_t at = 0;
  for (int q = 0; q < size; ++q)
    for (long long j = 0, nq = owned_count(count, q, size); j < nq; ++j, at += w)
      std::memcpy(out.data() + static_cast<std::size_t>(q + j * size) * w, all.data() + at, w * sizeof(double));
  if (at != all.size()) throw std::runtime_error("distributed_for: the ranks gathered an unexpected number of values");
  return out;
}

}  // namespace ploss
