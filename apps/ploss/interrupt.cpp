#include "interrupt.hpp"

#include <csignal>

namespace ploss::cli {

namespace {
std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_signal(int sig) {
  g_signal = sig;
  g_stop.store(true);
}
}  // namespace

Interrupts::Interrupts() {
  g_stop = false;
  g_signal = 0;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

Interrupts::~Interrupts() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

const std::atomic<bool>* Interrupts::flag() const { return &g_stop; }

int Interrupts::agreed_signal(const Communicator& comm) const {
  const int got = comm.all_reduce_max(static_cast<int>(g_signal));
  return got ? got : SIGINT;
}

const char* Interrupts::name(int sig) { return sig == SIGTERM ? "SIGTERM" : "SIGINT"; }

}  // namespace ploss::cli
