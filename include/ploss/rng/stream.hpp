#pragma once
// Counter-based random streams (Random123's Philox4x64-10).
//
// A stream is a pure function of its key (seed, purpose, ids...): the n-th number it yields does
// not depend on which thread or process asks, on what other streams did, or on the order in
// which streams are used. Every draw in ploss comes from a stream keyed by what it is for, e.g.
// (seed, Purpose::kTransition, policy, pair, depth), so a run is reproducible bit for bit
// whatever the thread count, and any single history can be replayed.
//
// Layout: Philox key = {seed, purpose << 32 | id0}; counter = {id1, id2, id3, block}. id0 must
// fit in 32 bits; id1..id3 use the full 64 bits. A stream yields 4 words per block and can
// produce 2^64 blocks.
//
// Draws are the same bits on every compiler and platform: integers come straight from Philox,
// uniforms from r123::u01fixedpt (exact integer-to-double conversion), normals from Marsaglia's
// polar method over portable_log and IEEE sqrt (std::normal_distribution is not portable).
#include <Random123/philox.h>
#include <Random123/uniform.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>

namespace ploss::rng {

// The stream contract's version: which draws a given key yields (the Philox layout above, the
// purposes below, and the samplers built on them, e.g. the normal sampler). A change that alters
// any draw gets a new number; checkpoints, summary.json and decision.json record it, and a
// checkpoint of another version is refused (docs/DECISIONS.md, "Stream contract versions").
inline constexpr int kStreamContractVersion = 1;

// What a stream is for. Distinct purposes give statistically independent streams for the same
// seed and ids. Values are part of the reproducibility contract: never renumber them.
enum class Purpose : std::uint32_t {
  kTest = 0,
  kPrior = 1,         // root belief particles
  kResample = 2,      // resampler offsets
  kTransition = 3,    // motion noise
  kObservation = 4,   // observation noise
  kTreeDraw = 5,      // states that generate tree observations (Fisher-Yates)
  kSubsample = 6,     // simplification subsets
  kReplicate = 7,     // simplified replicates
  kDecision = 8,      // decision subsets (the histories a decision evaluates with N particles)
  kUser = 1000,       // first value free for users' own models
};

struct StreamKey {
  std::uint64_t seed = 0;
  Purpose purpose = Purpose::kTest;
  std::array<std::uint64_t, 4> ids{};  // ids[0] < 2^32
};

class Stream {
 public:
  using Philox = r123::Philox4x64;

  // Throws ploss::Error when ids has more than 4 entries or ids[0] >= 2^32.
  Stream(std::uint64_t seed, Purpose purpose, std::initializer_list<std::uint64_t> ids = {});
  explicit Stream(const StreamKey& key);

  const StreamKey& key() const { return key_; }

  // Next 64 uniformly distributed bits.
  std::uint64_t next_u64() {
    if (pos_ == 4) refill();
    return block_[pos_++];
  }

  // Uniform on the open interval (0, 1), 53-bit equispaced: (k + 1/2) 2^-53.
  double uniform() { return r123::u01fixedpt<double>(next_u64()); }

  // Uniform on (lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  // Uniform integer in [0, n), unbiased (rejection). n must be > 0.
  std::uint64_t below(std::uint64_t n);

  // Standard normal N(0, 1). Marsaglia polar method; the second variate of a pair is cached.
  double normal();

  // count standard normals into out: the same values, in the same order, as count calls of
  // normal() (and the same cached second variate afterwards, and the same stream position).
  void normals(double* out, std::size_t count);

  // count words into out: the same values as count calls of next_u64(), leaving the stream where
  // they would (whole Philox blocks are computed several at a time).
  void next_u64s(std::uint64_t* out, std::size_t count);

  // Laplace(0, b) variate: density exp(-|x|/b) / (2b).
  double laplace(double b);

  // Number of Philox blocks consumed so far (for tests and diagnostics).
  std::uint64_t blocks_used() const { return ctr_.v[3]; }

 private:
  void refill();
  // Index of the next word next_u64() yields (4 per block, from 0).
  std::uint64_t word_position() const { return ctr_.v[3] * 4 + static_cast<std::uint64_t>(pos_) - 4; }
  // Moves the stream to word w: the state count calls of next_u64() from word 0 would leave.
  void seek_word(std::uint64_t w);

  StreamKey key_;
  Philox philox_;
  Philox::key_type pkey_;
  Philox::ctr_type ctr_;
  std::array<std::uint64_t, 4> block_{};
  int pos_ = 4;
  bool has_cached_normal_ = false;
  double cached_normal_ = 0.0;
};

}  // namespace ploss::rng
