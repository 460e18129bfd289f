// Writes the seed corpus of fuzz_decision_checkpoint into DIR: for every variant of
// fuzz/decision_fixture.hpp, the real checkpoints of a decision (after the trees and after every
// stage), as a file (mode 0) and as a bare payload (mode 1). Made at test time, so the seeds
// follow the format.
//   ploss_fuzz_decision_checkpoint_seeds DIR
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "decision_fixture.hpp"
#include "ploss/core/execution.hpp"
#include "ploss/experiment/checkpoint.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir(argv[1]);
  std::filesystem::create_directories(dir);
  int written = 0;
  for (int v = 0; v < ploss::fuzz::kDecisionVariants; ++v) {
    const ploss::fuzz::DecisionCase c = ploss::fuzz::decision_case(v);
    std::vector<std::string> sealed;
    ploss::DecideHooks hooks;
    hooks.fingerprint = ploss::fuzz::kDecisionFingerprint;
    hooks.on_checkpoint = [&](const std::function<std::string()>& seal) { sealed.push_back(seal()); };
    (void)ploss::decide(c.scenario.problem, c.candidates, c.params, ploss::ExecutionContext{}, hooks);
    if (sealed.empty()) {
      std::fprintf(stderr, "variant %d made no checkpoint\n", v);
      return 1;
    }
    for (std::size_t k = 0; k < sealed.size(); ++k) {
      const std::string payload(ploss::open_checkpoint(sealed[k], ploss::fuzz::kDecisionFingerprint));
      for (int mode = 0; mode < 2; ++mode) {
        std::ofstream f(dir / ("v" + std::to_string(v) + "-checkpoint" + std::to_string(k) + "-mode" +
                               std::to_string(mode)),
                        std::ios::binary);
        f.put(static_cast<char>((v << 1) | mode));
        f << (mode == 0 ? sealed[k] : payload);
        if (!f.good()) return 1;
        ++written;
      }
    }
  }
  std::printf("%d seed files in %s\n", written, dir.string().c_str());
  return 0;
}
