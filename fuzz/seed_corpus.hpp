#pragma once
// What the two seed-corpus writers share (checkpoint_seeds.cpp, decision_checkpoint_seeds.cpp):
// the DIR argument, and the two seed files of one real checkpoint in the fuzz targets' input
// layout (byte 0 = (variant << 1) | mode; mode 0: the checkpoint file, mode 1: its bare payload).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

namespace ploss::fuzz {

// The seed directory named by the one argument, created; nullopt (after the usage line) otherwise.
inline std::optional<std::filesystem::path> seed_dir(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return std::nullopt;
  }
  const std::filesystem::path dir(argv[1]);
  std::filesystem::create_directories(dir);
  return dir;
}

// Writes DIR/<stem>-mode0 (the checkpoint file) and DIR/<stem>-mode1 (its payload), each after
// its mode byte; returns how many of the two were written whole.
inline int write_seed_pair(const std::filesystem::path& dir, const std::string& stem, int variant,
                           const std::string& file, const std::string& payload) {
  int written = 0;
  for (int mode = 0; mode < 2; ++mode) {
    std::ofstream f(dir / (stem + "-mode" + std::to_string(mode)), std::ios::binary);
    f.put(static_cast<char>((variant << 1) | mode));
    f << (mode == 0 ? file : payload);
    written += f.good();
  }
  return written;
}

}  // namespace ploss::fuzz
