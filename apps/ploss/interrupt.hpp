#pragma once
// SIGINT / SIGTERM for the long commands: while an Interrupts object lives, either signal raises
// a flag (the library's cancel flag) instead of killing the process; the default handlers come
// back when it goes. One at a time (the handler's state is process-wide).
#include <atomic>

#include "ploss/core/communicator.hpp"

namespace ploss::cli {

class Interrupts {
 public:
  Interrupts();   // clears the flag, installs the handlers
  ~Interrupts();  // restores SIG_DFL
  Interrupts(const Interrupts&) = delete;
  Interrupts& operator=(const Interrupts&) = delete;

  const std::atomic<bool>* flag() const;
  // The signal that stopped the run, agreed over the ranks (it may have reached some only;
  // SIGTERM wins over SIGINT); SIGINT when none was seen. Collective.
  int agreed_signal(const Communicator& comm) const;
  static const char* name(int sig);  // "SIGINT" or "SIGTERM"
};

}  // namespace ploss::cli
