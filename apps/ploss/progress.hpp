#pragma once
// A progress line on stderr: phase, done / total, rate, ETA. Silent for the first second (short
// runs print nothing); on a terminal it redraws one line, otherwise it prints a line every 10 s.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace ploss::cli {

class Progress {
 public:
  explicit Progress(bool enabled) : enabled_(enabled), tty_(isatty(fileno(stderr)) != 0) {}

  void update(const std::string& phase, long long done, long long total) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (phase != phase_) {
      phase_ = phase;
      phase_start_ = now;
    }
    if (seconds(start_, now) < 1.0) return;
    if (seconds(last_, now) < (tty_ ? 0.2 : 10.0) && done < total) return;
    last_ = now;
    const double el = seconds(phase_start_, now);
    const double rate = el > 0 ? done / el : 0;
    const double eta = rate > 0 ? (total - done) / rate : 0;
    std::fprintf(stderr, "%s%-22s %lld/%lld  %.1f/s  ETA %s%s", tty_ ? "\r" : "", phase.c_str(), done, total, rate,
                 format_eta(eta).c_str(), tty_ ? "   " : "\n");
    std::fflush(stderr);
    shown_ = true;
  }
  // Ends the redrawn line before other output.
  void finish() {
    if (enabled_ && shown_ && tty_) std::fprintf(stderr, "\n");
    shown_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  static double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }
  static std::string format_eta(double s) {
    char buf[32];
    if (s >= 3600) std::snprintf(buf, sizeof buf, "%dh%02dm", int(s / 3600), int(s / 60) % 60);
    else if (s >= 60) std::snprintf(buf, sizeof buf, "%dm%02ds", int(s / 60), int(s) % 60);
    else std::snprintf(buf, sizeof buf, "%ds", int(s));
    return buf;
  }
  bool enabled_, tty_, shown_ = false;
  std::string phase_;
  Clock::time_point start_ = Clock::now(), last_{}, phase_start_ = Clock::now();
};

}  // namespace ploss::cli
