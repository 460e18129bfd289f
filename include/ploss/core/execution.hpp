#pragma once
// ExecutionContext: where one library call runs and how it reports, as one value: the ranks
// (Communicator), the threads of this rank, the cancel flag, the progress callback, the load
// balance learnt over the call's loops and the work this rank did. Every distributed loop of the
// engine takes it (distributed_for in core/distributed.hpp).
//
// Threads apply per call: every parallel region of the call is given `threads` explicitly
// (num_threads), so no OpenMP state of the process is changed. threads <= 0: OpenMP's default
// (default_threads()).
#include <atomic>
#include <functional>
#include <string>

#include "ploss/core/communicator.hpp"

namespace ploss {

class LoadBalance;
struct WorkStats;

// Called from the calling thread between work items: phase name, items done, items in total.
using ProgressFn = std::function<void(const std::string& phase, long long done, long long total)>;

// OpenMP's default number of threads for the calling thread (what threads <= 0 means); here so
// that users' builds need no <omp.h>.
int default_threads();

struct ExecutionContext {
  const Communicator* comm = nullptr;         // nullptr: this process alone
  int threads = 0;                            // this rank's threads; <= 0: default_threads()
  const std::atomic<bool>* cancel = nullptr;  // when it becomes true, the call throws Cancelled
  ProgressFn progress = {};                   // optional
  LoadBalance* balance = nullptr;             // optional: the ranks' shares, learnt loop by loop
  WorkStats* work = nullptr;                  // optional: this rank's share of the work, added to

  const Communicator& communicator() const { return comm ? *comm : serial_communicator(); }
  int resolved_threads() const { return threads > 0 ? threads : default_threads(); }
  void report(const std::string& phase, long long done, long long total) const {
    if (progress) progress(phase, done, total);
  }
  // Throws Cancelled on every rank when the flag is up on any (collective).
  void agreed_check_cancel() const;
};

}  // namespace ploss
