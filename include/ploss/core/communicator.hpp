#pragma once
// Communicator: the processes ("ranks") that share one run, seen by the library. A run is SPMD:
// every rank calls the same collectives in the same order; the library divides work with
// distributed_for (core/distributed.hpp) and every rank ends with the same results.
//
// Extension point (implement it to run on another transport):
//   essential: rank(), size(), all_gather(), broadcast(), all_reduce_max().
//   optional:  name() (for reports).
// Contract: 0 <= rank() < size(); all_gather returns every rank's bytes in rank order on every
// rank; broadcast replaces `bytes` on every rank with the root's; all_reduce_max returns the
// maximum over the ranks' values on every rank. Each is a collective: every rank must call it,
// in the same order. A rank that dies must not leave the others blocked forever (MPI aborts the
// job). Values travel as raw bytes: ranks must agree on the layout of a double (one CPU family).
//
// SerialCommunicator is the one-rank implementation (the default everywhere); MpiCommunicator
// (ploss/mpi/mpi_communicator.hpp, target ploss::mpi) runs over MPI.
#include <exception>
#include <span>
#include <string>
#include <vector>

#include "ploss/core/error.hpp"

namespace ploss {

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  virtual std::vector<std::string> all_gather(const std::string& mine) const = 0;
  virtual void broadcast(std::string& bytes, int root) const = 0;
  virtual int all_reduce_max(int value) const = 0;
  virtual std::string name() const { return "serial"; }
  bool is_root() const { return rank() == 0; }
};

class SerialCommunicator final : public Communicator {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  std::vector<std::string> all_gather(const std::string& mine) const override { return {mine}; }
  void broadcast(std::string&, int) const override {}
  int all_reduce_max(int value) const override { return value; }
};

// The one-rank communicator (stateless, so one shared instance is safe).
const Communicator& serial_communicator();

// all_gather of doubles: every rank's values, concatenated in rank order.
std::vector<double> all_gather_doubles(const Communicator& comm, std::span<const double> mine);

// The outcome of a step that every rank ran, agreed on by all ranks.
enum class StepStatus : int { kOk = 0, kCancelled = 1, kBadInput = 2, kFailure = 3 };

// Agrees on the worst status over the ranks (max) and the message of the lowest rank that has it.
// Collective. Throws on every rank when the worst status is not kOk: Cancelled, Error(message) or
// std::runtime_error(message), prefixed with the rank that failed when size() > 1.
void agree(const Communicator& comm, StepStatus status, const std::string& message);

// Runs fn() (on every rank, or on the root only when root_only) and agrees on its outcome: when
// it throws on any rank, every rank throws (see agree). With one rank the exception is rethrown
// as it was. Collective.
template <class F>
void agreed(const Communicator& comm, F&& fn, bool root_only = false) {
  StepStatus status = StepStatus::kOk;
  std::string message;
  std::exception_ptr error;
  if (!root_only || comm.is_root()) {
    try {
      fn();
    } catch (const Cancelled&) {
      status = StepStatus::kCancelled;
      error = std::current_exception();
    } catch (const Error& e) {
      status = StepStatus::kBadInput;
      message = e.what();
      error = std::current_exception();
    } catch (const std::exception& e) {
      status = StepStatus::kFailure;
      message = e.what();
      error = std::current_exception();
    }
  }
  if (comm.size() == 1) {
    if (error) std::rethrow_exception(error);
    return;
  }
  agree(comm, status, message);
}

}  // namespace ploss
