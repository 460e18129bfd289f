#pragma once
// The checkpoint file: a sealed frame around a payload, so that a damaged, truncated, foreign or
// other-version file is refused before any of its payload is used (docs/ROBUSTNESS.md).
//
// Layout (native byte order, every field fixed-width):
//   offset  0  magic "PLOSSCKP"                            8 bytes
//           8  format version (kCheckpointFormatVersion)   u32
//          12  stream-contract version (rng)               u32
//          16  XXH3-64 of the resolved configuration       u64
//          24  payload length P                            u64
//          32  payload                                     P bytes
//     32 + P   XXH3-64 of bytes [0, 32 + P)                u64
//
// Contract of open_checkpoint: it returns the payload only if the file has exactly this length,
// the checksum matches, and the three versions/hashes equal the expected ones; otherwise it throws
// Error("checkpoint: <what is wrong>"). The checksum is checked before any header field other than
// the length is trusted, so a damaged header reads as "damaged", not as another version. The
// payload's own reader must still check its structure: a payload forged with a valid checksum is
// not trusted further than its parser's checks (fuzz/fuzz_checkpoint.cpp).
//
// A resumable call, characterize() (experiment/characterization.hpp) or decide()
// (experiment/decision.hpp), takes CheckpointHooks: it seals its finished stages into such a file
// after each one, and resumes from one; check_checkpoint() checks a file whole against the call it
// is meant for without running anything. Each payload begins with what it is, so a `ploss run`
// checkpoint is refused by decide() and the other way round. The library makes and checks the
// bytes; where they are kept is the caller's.
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace ploss {

struct Problem;
class Policy;
struct CharacterizationParams;
struct DecisionParams;

// Version 3: the sealed frame (versions 1 and 2 were bare payloads with a magic at each end).
// Version 4: the same frame; the forest products in one layout in both payloads
// (src/experiment/checkpoint_codec.hpp), so a version-3 file is refused by its version.
// Version 5: a tree node holds its state reward (TreeNode::state_reward) after its reward.
inline constexpr std::uint32_t kCheckpointFormatVersion = 5;
inline constexpr std::size_t kCheckpointHeaderBytes = 32;
inline constexpr std::size_t kCheckpointTrailerBytes = 8;

// XXH3-64 of bytes (seed 0).
std::uint64_t checkpoint_hash(std::string_view bytes);

// header(fingerprint) + payload + checksum, as laid out above.
std::string seal_checkpoint(std::string_view payload, std::string_view fingerprint);

// The payload of a sealed file made with this fingerprint, this format and this stream contract.
// The returned view points into `file`.
std::string_view open_checkpoint(std::string_view file, std::string_view fingerprint);

// The checkpoints of one resumable call.
struct CheckpointHooks {
  std::string fingerprint;  // the configuration's: sealed into every checkpoint, checked on resume
  // A sealed checkpoint of an interrupted call with the same inputs: the call takes its finished
  // stages instead of computing them (the same bits as the uninterrupted call's; a restored stage
  // keeps the seconds it took when it was computed). Empty: afresh.
  std::string_view resume;
  // Called on every rank (collectively, in the same order) after each newly finished stage;
  // seal() makes the checkpoint's bytes (costly: call it on the rank that keeps them). Unset: no
  // checkpoints.
  std::function<void(const std::function<std::string()>& seal)> on_checkpoint;
};

// Throw Error("checkpoint: <what is wrong>") unless `file` is a sealed checkpoint that the call
// with these inputs and this fingerprint made: the frame, then the whole payload (the trees'
// shapes, the products' sizes, every stage's size). Run nothing; for a caller that must refuse
// before it changes a file.
// characterize(problem, pi, pi_prime, params, ...):
void check_checkpoint(std::string_view file, const Problem& problem, const Policy& pi, const Policy& pi_prime,
                      const CharacterizationParams& params, std::string_view fingerprint);
// decide(problem, candidates, params, ...) (--validate aside: it changes no stage):
void check_checkpoint(std::string_view file, const Problem& problem, const std::vector<Policy>& candidates,
                      const DecisionParams& params, std::string_view fingerprint);

}  // namespace ploss
