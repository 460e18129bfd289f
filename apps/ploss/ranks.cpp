#include "ranks.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fmt/format.h>

#include "ploss/reward/particle_entropy.hpp"

namespace ploss::cli {

double peak_rss_mib() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0.0;
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux: KiB
}

nlohmann::json gather_rank_stats(const Communicator& comm, const WorkStats& work, int threads, double replicated_s) {
  char host[256] = {0};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  const nlohmann::json mine = {{"rank", comm.rank()},     {"host", host},
                               {"threads", threads},        {"busy_s", work.busy_s},
                               {"items", work.items},       {"replicated_s", replicated_s},
                               {"share", work.share},       {"simd_target", detail::kernel_simd_target()},
                               {"peak_rss_mib", peak_rss_mib()}};
  nlohmann::json all = nlohmann::json::array();
  for (const auto& s : comm.all_gather(mine.dump())) all.push_back(nlohmann::json::parse(s));
  return all;
}

std::string simd_mismatch(const nlohmann::json& ranks) {
  if (ranks.empty()) return {};
  const auto first = ranks[0].at("simd_target").get<std::string>();
  for (const auto& r : ranks)
    if (r.at("simd_target").get<std::string>() != first)
      return fmt::format("ploss: warning: the ranks ran different SIMD targets ({} on rank 0, {} on rank {}); the "
                         "entropies may differ from a one-process run in their last bits (docs/CLUSTER.md)",
                         first, r.at("simd_target").get<std::string>(), r.at("rank").get<int>());
  return {};
}

int local_ranks() {
  for (const char* v : {"OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS", "SLURM_NTASKS_PER_NODE"})
    if (const char* s = std::getenv(v)) {
      const int n = std::atoi(s);
      if (n >= 1) return n;
    }
  return 1;
}

nlohmann::json parallel_json(const Communicator& comm, const nlohmann::json& ranks) {
  double max_busy = 0, sum_busy = 0;
  for (const auto& r : ranks) {
    const double b = r.at("busy_s").get<double>();
    max_busy = std::max(max_busy, b);
    sum_busy += b;
  }
  const double mean = ranks.empty() ? 0.0 : sum_busy / static_cast<double>(ranks.size());
  return {{"ranks", comm.size()},
          {"transport", comm.size() > 1 ? "mpi" : "none"},
          // 1 = perfect; the time of the slowest rank over the mean, for the distributed work.
          {"load_imbalance", mean > 0 ? max_busy / mean : 1.0},
          {"per_rank", ranks}};
}

}  // namespace ploss::cli
