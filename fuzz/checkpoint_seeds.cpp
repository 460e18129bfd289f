// Writes the seed corpus of fuzz_checkpoint into DIR: for every variant of
// fuzz/checkpoint_fixture.hpp, real checkpoints after the trees and after each level, as a file
// (mode 0) and as a bare payload (mode 1). Made at test time, so the seeds follow the format.
//   ploss_fuzz_checkpoint_seeds DIR
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "checkpoint_fixture.hpp"
#include "ploss/experiment/checkpoint.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir(argv[1]);
  std::filesystem::create_directories(dir);
  int written = 0;
  for (int v = 0; v < ploss::fuzz::kVariants; ++v) {
    ploss::CharacterizationRun run = ploss::fuzz::checkpoint_run(v);
    for (int stage = 0; stage <= run.level_count(); ++stage) {
      if (stage == 0)
        run.build_trees();
      else
        run.run_level(stage - 1);
      std::ostringstream out;
      run.save_checkpoint(out, ploss::fuzz::kFingerprint);
      const std::string file = out.str();
      const std::string payload(ploss::open_checkpoint(file, ploss::fuzz::kFingerprint));
      for (int mode = 0; mode < 2; ++mode) {
        std::ofstream f(dir / ("v" + std::to_string(v) + "-stage" + std::to_string(stage) + "-mode" +
                               std::to_string(mode)), std::ios::binary);
        f.put(static_cast<char>((v << 1) | mode));
        f << (mode == 0 ? file : payload);
        written += f.good();
      }
    }
  }
  std::printf("%d seeds in %s\n", written, dir.string().c_str());
  return written == 2 * ploss::fuzz::kVariants * 3 ? 0 : 1;
}
