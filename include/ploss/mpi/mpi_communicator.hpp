#pragma once
// The Communicator over MPI (target ploss::mpi, built with PLOSS_WITH_MPI): one rank per MPI
// process of MPI_COMM_WORLD. The library calls MPI from one thread only, outside its OpenMP
// regions (MPI_THREAD_FUNNELED).
//
//   int main(int argc, char** argv) {
//     ploss::MpiSession mpi(argc, argv);           // MPI_Init only when started by a launcher
//     const ploss::Communicator& comm = mpi.communicator();
//     ...                                          // every rank runs the same calls
//   }                                              // MPI_Finalize
#include <memory>

#include "ploss/core/communicator.hpp"

namespace ploss {

class MpiSession {
 public:
  // Initialises MPI when this process was started by an MPI launcher (mpirun, mpiexec, srun):
  // a plain `ploss run` stays a single process and never touches MPI.
  MpiSession(int& argc, char**& argv);
  ~MpiSession();  // MPI_Finalize
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  // Whether the environment says a launcher started this process (OMPI_COMM_WORLD_SIZE,
  // PMIX_RANK, PMI_RANK or PMI_SIZE).
  static bool launched();
  bool active() const { return active_; }
  // MPI_COMM_WORLD when active, else the serial communicator.
  const Communicator& communicator() const;
  // Ends every rank of the job with `code` (MPI_Abort): for failures on one rank that the others
  // cannot learn of, so that none of them waits for it forever.
  [[noreturn]] void abort(int code) const;

 private:
  bool active_ = false;
  std::unique_ptr<Communicator> world_;
};

}  // namespace ploss
