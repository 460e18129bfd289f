// Writes the seed corpus of fuzz_episode_runs into DIR: the payload of real runs of
// fuzz/episode_fixture.hpp, every run and a subset of them. Made at test time, so the seeds
// follow the format.
//   ploss_fuzz_episode_runs_seeds DIR
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "episode_fixture.hpp"
#include "seed_corpus.hpp"

int main(int argc, char** argv) {
  const auto dir = ploss::fuzz::seed_dir(argc, argv);
  if (!dir) return 2;
  const ploss::fuzz::EpisodeCase c;
  const ploss::EpisodeResults all = ploss::run_episodes(c.scenario.problem, c.candidates, c.decision, c.episodes);
  const std::vector<ploss::EpisodeRun> some = {all.runs[4], all.runs[1]};
  int written = 0;
  const std::vector<std::pair<std::string, std::string>> seeds = {
      {"all", ploss::serialize_episode_runs(all.runs)}, {"some", ploss::serialize_episode_runs(some)}};
  for (const auto& [name, bytes] : seeds) {
    std::ofstream f(*dir / name, std::ios::binary);
    f << bytes;
    written += f.good();
  }
  std::printf("%d seeds in %s\n", written, dir->string().c_str());
  return written == 2 ? 0 : 1;
}
