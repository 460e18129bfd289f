// Fuzzes the reader of `ploss episode`'s finished runs (parse_episode_runs, what --resume reads
// inside the sealed frame; input layout: fuzz/episode_fixture.hpp). A ploss::Error is the
// expected answer to a bad payload; a payload that is accepted must write back to the same bytes
// (serialize_episode_runs: the format is canonical, so nothing accepted was read otherwise than
// written), and anything else (a crash, a sanitizer report, another exception) is a defect.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "episode_fixture.hpp"
#include "ploss/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const ploss::fuzz::EpisodeCase c;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  std::vector<ploss::EpisodeRun> runs;
  try {
    runs = ploss::parse_episode_runs(bytes, c.episodes, c.state_dim(), 2);
  } catch (const ploss::Error&) {
    return 0;
  }
  if (ploss::serialize_episode_runs(runs) != bytes) __builtin_trap();
  return 0;
}
