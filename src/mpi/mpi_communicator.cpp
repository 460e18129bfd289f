#include "ploss/mpi/mpi_communicator.hpp"

#include <mpi.h>

#include <cstdint>
#include <cstdlib>
#include <fmt/format.h>
#include <limits>
#include <stdexcept>

namespace ploss {

namespace {

int checked_int(std::uint64_t v, const char* what) {
  if (v > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
    throw std::runtime_error(fmt::format("MPI: {} of {} bytes is more than one message can carry", what, v));
  return static_cast<int>(v);
}

class MpiCommunicator final : public Communicator {
 public:
  MpiCommunicator() {
    // A communicator of our own, so that a library user's messages on MPI_COMM_WORLD never mix
    // with ours.
    MPI_Comm_dup(MPI_COMM_WORLD, &comm_);
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
    char host[MPI_MAX_PROCESSOR_NAME] = {};
    int len = 0;
    MPI_Get_processor_name(host, &len);
    host_.assign(host, static_cast<std::size_t>(len));
  }
  ~MpiCommunicator() override { MPI_Comm_free(&comm_); }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  std::string name() const override { return fmt::format("mpi rank {} of {} on {}", rank_, size_, host_); }

  std::vector<std::string> all_gather(const std::string& mine) const override {
    const auto n = static_cast<std::uint64_t>(mine.size());
    std::vector<std::uint64_t> sizes(static_cast<std::size_t>(size_));
    MPI_Allgather(&n, 1, MPI_UINT64_T, sizes.data(), 1, MPI_UINT64_T, comm_);
    std::vector<int> counts(sizes.size()), displs(sizes.size());
    std::uint64_t total = 0;
    for (std::size_t q = 0; q < sizes.size(); ++q) {
      counts[q] = checked_int(sizes[q], "a rank's part");
      displs[q] = checked_int(total, "a gather");
      total += sizes[q];
    }
    checked_int(total, "a gather");
    std::string all(static_cast<std::size_t>(total), '\0');
    MPI_Allgatherv(mine.data(), counts[static_cast<std::size_t>(rank_)], MPI_CHAR, all.data(), counts.data(),
                   displs.data(), MPI_CHAR, comm_);
    std::vector<std::string> out(sizes.size());
    for (std::size_t q = 0; q < sizes.size(); ++q)
      out[q] = all.substr(static_cast<std::size_t>(displs[q]), static_cast<std::size_t>(counts[q]));
    return out;
  }

  void broadcast(std::string& bytes, int root) const override {
    auto n = static_cast<std::uint64_t>(bytes.size());
    MPI_Bcast(&n, 1, MPI_UINT64_T, root, comm_);
    bytes.resize(static_cast<std::size_t>(n));
    // In pieces below 2 GiB (MPI counts are int).
    constexpr std::uint64_t kPiece = 1ULL << 30;
    for (std::uint64_t at = 0; at < n; at += kPiece) {
      const int len = static_cast<int>(std::min(kPiece, n - at));
      MPI_Bcast(bytes.data() + at, len, MPI_CHAR, root, comm_);
    }
  }

  int all_reduce_max(int value) const override {
    int out = value;
    MPI_Allreduce(&value, &out, 1, MPI_INT, MPI_MAX, comm_);
    return out;
  }

  [[noreturn]] void abort(int code) const {
    MPI_Abort(comm_, code);
    std::_Exit(code);
  }

 private:
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  std::string host_;
};

}  // namespace

bool MpiSession::launched() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

MpiSession::MpiSession(int& argc, char**& argv) {
  if (!launched()) return;
  int provided = 0;
  if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
    throw std::runtime_error("MPI_Init_thread failed");
  active_ = true;
  world_ = std::make_unique<MpiCommunicator>();
}

MpiSession::~MpiSession() {
  if (!active_) return;
  world_.reset();
  MPI_Finalize();
}

const Communicator& MpiSession::communicator() const { return active_ ? *world_ : serial_communicator(); }

void MpiSession::abort(int code) const {
  if (active_) static_cast<const MpiCommunicator&>(*world_).abort(code);
  std::_Exit(code);
}

}  // namespace ploss
