// Writes the seed corpus of fuzz_checkpoint into DIR: for every variant of
// fuzz/checkpoint_fixture.hpp, real checkpoints after the trees and after each level, as a file
// (mode 0) and as a bare payload (mode 1). Made at test time, so the seeds follow the format.
//   ploss_fuzz_checkpoint_seeds DIR
#include <cstdio>
#include <sstream>
#include <string>

#include "checkpoint_fixture.hpp"
#include "ploss/experiment/checkpoint.hpp"
#include "seed_corpus.hpp"

int main(int argc, char** argv) {
  const auto dir = ploss::fuzz::seed_dir(argc, argv);
  if (!dir) return 2;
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
      written += ploss::fuzz::write_seed_pair(*dir, "v" + std::to_string(v) + "-stage" + std::to_string(stage), v,
                                              file, payload);
    }
  }
  std::printf("%d seeds in %s\n", written, dir->string().c_str());
  return written == 2 * ploss::fuzz::kVariants * 3 ? 0 : 1;
}
