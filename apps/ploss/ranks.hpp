#pragma once
// The CLI's side of a run over several ranks (docs/CLUSTER.md): rank 0 alone touches the run
// directory and the terminal; every rank reports its share of the work for summary.json.
#include <nlohmann/json.hpp>
#include <string>

#include "ploss/core/communicator.hpp"
#include "ploss/core/distributed.hpp"

namespace ploss::cli {

// Every rank's share, gathered on every rank (collective): a JSON array, one object per rank
// ({rank, host, threads, busy_s, items, share, replicated_s, simd_target, peak_rss_mib}; share:
// of the last stage, as learnt by the LoadBalance).
nlohmann::json gather_rank_stats(const Communicator& comm, const WorkStats& work, int threads, double replicated_s);

// This process's peak resident memory so far, MiB (getrusage's ru_maxrss; 0 where unknown).
double peak_rss_mib();

// summary.json's and decision.json's "parallel" object: ranks, threads per rank, the rank table.
nlohmann::json parallel_json(const Communicator& comm, const nlohmann::json& ranks);

// A warning when the ranks' entropy kernels ran different SIMD targets (a mixed cluster), else "".
std::string simd_mismatch(const nlohmann::json& ranks);

// The ranks on this node, from the launcher's environment (1 when it says nothing): each holds
// its own copy of the trees, so the memory check counts them all.
int local_ranks();

}  // namespace ploss::cli
