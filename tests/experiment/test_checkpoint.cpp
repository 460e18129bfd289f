// Checkpoints (experiment/checkpoint.hpp and CharacterizationRun's payload): a damaged, truncated,
// foreign, other-version or other-configuration checkpoint is refused with Error and leaves the
// run as it was; a payload forged with a valid checksum is still checked whole; a good checkpoint
// resumes to the bits of an uninterrupted run, with any thread count.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cstring>
#include <random>
#include <functional>
#include <string>

#include "ploss/core/error.hpp"
#include "ploss/experiment/characterization.hpp"
#include "ploss/experiment/checkpoint.hpp"
#include "ploss/config/scenarios.hpp"
#include "ploss/rng/stream.hpp"
#include "experiment/checkpoint_codec.hpp"

namespace {
using namespace ploss;

const std::string kFingerprint = "[run]\nseed = 3\n# a resolved configuration";

Scenario small(SimplificationOperator op, BoundKind kind) {
  Scenario s = beacon_scenario1();
  s.params.particles = 60;
  s.params.tree.root_observations = 5;
  s.params.tree.horizon = 4;
  s.params.simplification.op = op;
  s.params.simplification.n = {30, 15};
  s.params.simplification.repetitions = 4;
  s.params.bounds.kind = kind;
  s.params.seed = 3;
  s.params.threads = 1;
  return s;
}

// The checkpoints of a whole run: after the trees, then after each level.
std::vector<std::string> checkpoints(const Scenario& s, const std::string& fp = kFingerprint) {
  std::vector<std::string> sealed;
  CheckpointHooks hooks;
  hooks.fingerprint = fp;
  hooks.on_checkpoint = [&](const std::function<std::string()>& seal) { sealed.push_back(seal()); };
  (void)characterize(s.problem, s.pi, s.pi_prime, s.params, ExecutionContext{}, hooks);
  return sealed;
}

// Checks a checkpoint against the run of `s`; returns the error message, or "" when it was
// accepted. A refused (non-empty) checkpoint is refused by characterize() too, before any stage.
std::string load_error(const Scenario& s, const std::string& bytes, const std::string& fp = kFingerprint) {
  try {
    check_checkpoint(bytes, s.problem, s.pi, s.pi_prime, s.params, fp);
  } catch (const Error& e) {
    if (bytes.empty()) return e.what();  // for characterize(), an empty resume means afresh
    CheckpointHooks hooks;
    hooks.fingerprint = fp;
    hooks.resume = bytes;
    int ran = 0;
    hooks.on_checkpoint = [&](const std::function<std::string()>&) { ++ran; };
    EXPECT_THROW((void)characterize(s.problem, s.pi, s.pi_prime, s.params, ExecutionContext{}, hooks), Error);
    EXPECT_EQ(ran, 0) << "a refused checkpoint must stop the call before any stage";
    return e.what();
  }
  return "";
}

// The bytes of every level's samples.
std::string samples_bytes(const Characterization& c) {
  std::string out;
  for (const auto& lv : c.levels)
    out.append(reinterpret_cast<const char*>(lv.pairs.data()), lv.pairs.size() * sizeof(PairSample));
  return out;
}

// A checkpoint after the trees and the first level (the richest state a resume can see).
struct Fixture {
  Scenario s = small(SimplificationOperator::kA, BoundKind::kClt);
  std::string bytes;
  Fixture() {
    bytes = checkpoints(s).at(1);
  }
};

std::string reseal_with(std::string file, std::size_t at, std::uint32_t value) {
  std::memcpy(file.data() + at, &value, sizeof value);
  const std::uint64_t h = checkpoint_hash(std::string_view(file).substr(0, file.size() - kCheckpointTrailerBytes));
  std::memcpy(file.data() + file.size() - kCheckpointTrailerBytes, &h, sizeof h);
  return file;
}
}  // namespace

TEST(Checkpoint, FrameRoundTripsAndLaysOutItsHeader) {
  const std::string payload = "some payload bytes";
  const std::string file = seal_checkpoint(payload, kFingerprint);
  ASSERT_EQ(file.size(), kCheckpointHeaderBytes + payload.size() + kCheckpointTrailerBytes);
  EXPECT_EQ(file.substr(0, 8), "PLOSSCKP");
  std::uint32_t format = 0, stream = 0;
  std::memcpy(&format, file.data() + 8, 4);
  std::memcpy(&stream, file.data() + 12, 4);
  EXPECT_EQ(format, kCheckpointFormatVersion);
  EXPECT_EQ(stream, static_cast<std::uint32_t>(rng::kStreamContractVersion));
  EXPECT_EQ(open_checkpoint(file, kFingerprint), payload);
  EXPECT_EQ(seal_checkpoint("", kFingerprint).size(), kCheckpointHeaderBytes + kCheckpointTrailerBytes);
}

TEST(Checkpoint, EveryOneOfHundredRandomBitFlipsIsRefused) {
  const Fixture f;
  std::mt19937_64 gen(20261215);  // fixed seed: the same 100 positions every run
  std::uniform_int_distribution<std::size_t> pos(0, f.bytes.size() * 8 - 1);
  for (int t = 0; t < 100; ++t) {
    std::string damaged = f.bytes;
    const std::size_t bit = pos(gen);
    damaged[bit / 8] = static_cast<char>(damaged[bit / 8] ^ (1 << (bit % 8)));
    const std::string err = load_error(f.s, damaged);
    EXPECT_NE(err, "") << "bit " << bit << " of " << f.bytes.size() * 8 << " was flipped and the checkpoint accepted";
    EXPECT_EQ(err.rfind("checkpoint: ", 0), 0u) << err;
  }
}

TEST(Checkpoint, TruncationAtEverySixteenthIsRefused) {
  const Fixture f;
  for (int k = 0; k < 16; ++k) {
    const std::size_t keep = f.bytes.size() * static_cast<std::size_t>(k) / 16;
    EXPECT_NE(load_error(f.s, f.bytes.substr(0, keep)), "") << "truncated to " << keep << " of " << f.bytes.size();
  }
  EXPECT_NE(load_error(f.s, f.bytes.substr(0, f.bytes.size() - 1)), "");
  EXPECT_NE(load_error(f.s, f.bytes + "x"), "") << "trailing bytes";
}

TEST(Checkpoint, ForeignOldAndOtherVersionFilesAreRefusedByName) {
  const Fixture f;
  EXPECT_NE(load_error(f.s, "").find("empty"), std::string::npos);
  EXPECT_NE(load_error(f.s, "[scenario]\nkind = \"toy\"\n# a config, not a checkpoint").find("not a ploss checkpoint"),
            std::string::npos);
  std::string old = f.bytes;
  std::memcpy(old.data(), "PLOSSCK2", 8);
  EXPECT_NE(load_error(f.s, old).find("format version 2"), std::string::npos) << load_error(f.s, old);
  // Valid checksums, other versions: refused by what differs.
  EXPECT_NE(load_error(f.s, reseal_with(f.bytes, 8, kCheckpointFormatVersion + 1)).find("format version"),
            std::string::npos);
  const auto other_stream = static_cast<std::uint32_t>(rng::kStreamContractVersion + 1);
  EXPECT_NE(load_error(f.s, reseal_with(f.bytes, 12, other_stream)).find("stream-contract version"), std::string::npos);
}

// Formats 3 and 4 had the products and the tree nodes in other layouts: such files are refused by
// their version, never read.
TEST(Checkpoint, FormatThreeAndFourCheckpointsAreRefusedByTheirVersion) {
  const Fixture f;
  ASSERT_EQ(kCheckpointFormatVersion, 5u);
  for (std::uint32_t v : {3u, 4u}) {
    const std::string e = load_error(f.s, reseal_with(f.bytes, 8, v));
    EXPECT_NE(e.find(fmt::format("format version {}; this build reads version 5", v)), std::string::npos) << e;
  }
}

// The one products codec of both payloads: every field of ForestProducts round-trips bit for bit,
// and a table of another shape than the pass makes is refused.
TEST(Checkpoint, TheProductsCodecRoundTripsEveryField) {
  ForestPassParams pass;
  pass.levels = {10, 20};
  pass.repetitions = 3;
  pass.op = SimplificationOperator::kB;
  pass.bounds.kind = BoundKind::kEntropyAnalytic;
  pass.plan = BeliefPlan::per_belief_sizes({{0, 5}, {0, 5}});
  const std::size_t trees = 2, nodes = 2;
  ForestProducts fp;
  double v = 0.5;
  auto table = [&](std::size_t rows, std::size_t cols) {
    std::vector<std::vector<double>> t(rows, std::vector<double>(cols));
    for (auto& row : t)
      for (auto& x : row) x = (v += 1.25);
    return t;
  };
  for (std::size_t p = 0; p < trees; ++p) {
    fp.rep_b.push_back(table(2, nodes * 3));
    fp.step_lo.push_back(table(2, nodes));
    fp.step_hi.push_back(table(2, nodes));
  }
  fp.belief_lo = table(trees, nodes);
  fp.belief_hi = table(trees, nodes);
  fp.time_tree_s = 1.5;
  fp.time_original_s = 2.5;
  fp.time_simplified_s = {0.25, 0.5};
  fp.time_bounds_s = {0.75, 1.0};
  fp.time_bounds_shared_s = 3.5;
  fp.estimate_per_belief_s = -1;
  fp.time_belief_bounds_s = 4.5;
  detail::Writer w;
  detail::write_products(w, fp);
  detail::Reader r{w.o};
  const ForestProducts back = detail::read_products(r, trees, nodes, pass);
  EXPECT_EQ(r.at, w.o.size());
  EXPECT_EQ(back.rep_b, fp.rep_b);
  EXPECT_EQ(back.step_lo, fp.step_lo);
  EXPECT_EQ(back.step_hi, fp.step_hi);
  EXPECT_EQ(back.belief_lo, fp.belief_lo);
  EXPECT_EQ(back.belief_hi, fp.belief_hi);
  EXPECT_EQ(back.time_tree_s, fp.time_tree_s);
  EXPECT_EQ(back.time_original_s, fp.time_original_s);
  EXPECT_EQ(back.time_simplified_s, fp.time_simplified_s);
  EXPECT_EQ(back.time_bounds_s, fp.time_bounds_s);
  EXPECT_EQ(back.time_bounds_shared_s, fp.time_bounds_shared_s);
  EXPECT_EQ(back.estimate_per_belief_s, fp.estimate_per_belief_s);
  EXPECT_EQ(back.time_belief_bounds_s, fp.time_belief_bounds_s);
  // Another pass's shapes: minmax has one row of step bounds, not one per level.
  ForestPassParams minmax = pass;
  minmax.bounds.kind = BoundKind::kMinMax;
  detail::Reader again{w.o};
  EXPECT_THROW(detail::read_products(again, trees, nodes, minmax), Error);
}

TEST(Checkpoint, ACheckpointOfAnotherConfigurationIsRefused) {
  const Fixture f;
  EXPECT_NE(load_error(f.s, f.bytes, kFingerprint + " ").find("another configuration"), std::string::npos);
  // Same fingerprint string, other parameters (e.g. a caller that forgot to include a key in it).
  Scenario other = f.s;
  other.params.tree.root_observations = 6;
  EXPECT_NE(load_error(other, f.bytes), "");
  Scenario other_n = f.s;
  other_n.params.simplification.n = {25, 15};  // the finished level 0 had n = 30
  EXPECT_NE(load_error(other_n, f.bytes).find("n differs"), std::string::npos);
  Scenario other_b = f.s;
  other_b.params.simplification.op = SimplificationOperator::kB;
  EXPECT_NE(load_error(other_b, f.bytes), "");
}

// A payload forged with a valid checksum (what the fuzzer tries at scale): the payload reader's
// own checks still refuse a tree of another shape or sizes that do not fit.
TEST(Checkpoint, AResealedPayloadIsStillCheckedWhole) {
  const Fixture f;
  const std::string payload(open_checkpoint(f.bytes, kFingerprint));
  // Offset of the first tree's level-offset count: after the fingerprint string and the built flag.
  const std::size_t at = 8 + kFingerprint.size() + 1;
  std::uint64_t count = 0;
  std::memcpy(&count, payload.data() + at, 8);
  ASSERT_EQ(count, static_cast<std::uint64_t>(f.s.params.tree.horizon + 2));
  int refused = 0;
  for (std::uint64_t bogus : {count - 1, count + 1, std::uint64_t{1} << 60}) {
    std::string p = payload;
    std::memcpy(p.data() + at, &bogus, 8);
    refused += load_error(f.s, seal_checkpoint(p, kFingerprint)) != "";
  }
  EXPECT_EQ(refused, 3);
  // The root's parent (the first node's first field, after the offsets and the node count).
  std::string p = payload;
  const std::size_t root_parent = at + 8 + count * 4 + 8;
  const std::int32_t minus_two = -2;
  std::memcpy(p.data() + root_parent, &minus_two, 4);
  EXPECT_NE(load_error(f.s, seal_checkpoint(p, kFingerprint)).find("root"), std::string::npos);
  EXPECT_NE(load_error(f.s, seal_checkpoint(payload + "extra", kFingerprint)).find("after the last level"),
            std::string::npos);
}

TEST(Checkpoint, AGoodCheckpointResumesToTheSameBitsWithOneAndTwoThreads) {
  for (auto op : {SimplificationOperator::kA, SimplificationOperator::kB}) {
    for (auto kind : {BoundKind::kClt, BoundKind::kEntropyAnalytic}) {
      const Scenario s = small(op, kind);
      const Characterization whole = characterize(s.problem, s.pi, s.pi_prime, s.params);
      const std::string want = samples_bytes(whole);
      const std::vector<std::string> sealed = checkpoints(s);
      ASSERT_EQ(sealed.size(), 1 + s.params.simplification.n.size());
      for (int stage = 0; stage < 2; ++stage) {  // after the trees, after the first level
        const std::string& bytes = sealed[static_cast<std::size_t>(stage)];
        for (int threads : {1, 2}) {
          CheckpointHooks hooks;
          hooks.fingerprint = kFingerprint;
          hooks.resume = bytes;
          int more = 0;  // the stages the resumed call computes itself
          hooks.on_checkpoint = [&](const std::function<std::string()>&) { ++more; };
          ExecutionContext ctx;
          ctx.threads = threads;
          const Characterization resumed = characterize(s.problem, s.pi, s.pi_prime, s.params, ctx, hooks);
          EXPECT_EQ(more, static_cast<int>(s.params.simplification.n.size()) - stage);
          EXPECT_EQ(samples_bytes(resumed), want)
              << "op " << static_cast<int>(op) << " bounds " << static_cast<int>(kind) << " stage " << stage
              << " threads " << threads;
        }
      }
    }
  }
}
