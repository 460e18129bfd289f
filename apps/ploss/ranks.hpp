#pragma once
// The CLI's side of a run over several ranks (docs/CLUSTER.md): rank 0 alone touches the run
// directory and the terminal; every rank reports its share of the work for summary.json.
#include <nlohmann/json.hpp>
#include <string>

#include "ploss/core/communicator.hpp"
#include "ploss/core/distributed.hpp"

namespace ploss::cli {

// Every rank's share, gathered on every rank (collective): a JSON array, one object per rank
// ({rank, host, threads, busy_s, items, replicated_s}), and the balance max(busy) / mean(busy).
nlohmann::json gather_rank_stats(const Communicator& comm, const WorkStats& work, int threads, double replicated_s);

// summary.json's and decision.json's "parallel" object: ranks, threads per rank, the rank table.
nlohmann::json parallel_json(const Communicator& comm, const nlohmann::json& ranks);

}  // namespace ploss::cli
