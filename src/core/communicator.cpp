#include "ploss/core/communicator.hpp"

#include <cstring>
#include <fmt/format.h>
#include <stdexcept>

namespace ploss {

const Communicator& serial_communicator() {
  static const SerialCommunicator instance;
  return instance;
}

std::vector<double> all_gather_doubles(const Communicator& comm, std::span<const double> mine) {
  std::string bytes(mine.size() * sizeof(double), '\0');
  if (!mine.empty()) std::memcpy(bytes.data(), mine.data(), bytes.size());
  const auto parts = comm.all_gather(bytes);
  std::size_t total = 0;
  for (const auto& p : parts) {
    if (p.size() % sizeof(double) != 0) throw std::runtime_error("all_gather_doubles: a rank sent a partial double");
    total += p.size() / sizeof(double);
  }
  std::vector<double> out(total);
  std::size_t at = 0;
  for (const auto& p : parts) {
    if (!p.empty()) std::memcpy(out.data() + at, p.data(), p.size());
    at += p.size() / sizeof(double);
  }
  return out;
}

void agree(const Communicator& comm, StepStatus status, const std::string& message) {
  const int worst = comm.all_reduce_max(static_cast<int>(status));
  if (worst == static_cast<int>(StepStatus::kOk)) return;
  if (worst == static_cast<int>(StepStatus::kCancelled)) throw Cancelled();
  // One message for every rank: the lowest rank's with the worst status.
  const std::string mine = static_cast<int>(status) == worst ? message : std::string();
  const auto all = comm.all_gather(std::string(1, static_cast<char>(status)) + mine);
  std::string what = "another rank failed";
  for (int q = 0; q < static_cast<int>(all.size()); ++q)
    if (!all[static_cast<std::size_t>(q)].empty() && static_cast<int>(all[static_cast<std::size_t>(q)][0]) == worst) {
      what = comm.size() > 1 && q != 0 ? fmt::format("rank {}: {}", q, all[static_cast<std::size_t>(q)].substr(1))
                                       : all[static_cast<std::size_t>(q)].substr(1);
      break;
    }
  if (worst == static_cast<int>(StepStatus::kBadInput)) throw Error(what);
  throw std::runtime_error(what);
}

}  // namespace ploss
