// The stage keys of a decision's checkpoint (experiment/decision_stage.hpp): the names written by
// the rules read back to the same key and value count, and a name of no known kind, out of range
// or not as the writer spells it is refused, never skipped.
#include <gtest/gtest.h>

#include <string>

#include "experiment/decision_stage.hpp"
#include "ploss/core/error.hpp"

namespace {
using namespace ploss;
using detail::StageKey;
using detail::StageShape;

DecisionParams params() {
  DecisionParams p;
  p.particles = 100;
  p.levels = {10, 20, 40};
  p.tree.horizon = 2;
  p.tree.root_observations = 3;  // P = 3 histories, 1 + 3 + 3 = 7 nodes
  return p;
}

TEST(DecisionStage, NamesReadBackToTheirKeyAndSize) {
  const DecisionParams p = params();
  const StageShape shape{p, 4, 3};
  struct Case {
    std::string name;
    StageKey key;
    long long values;
  };
  const Case cases[] = {
      {"level 1", StageKey::of_level(1), 3 * 4 * 3},
      {"level 2 of 0 3", StageKey::of_level(2, {0, 3}), 3 * 4 * 3},
      {"level 0 means", StageKey::of_level_means(0), 4 * 3},
      {"original 0 2", StageKey::of_original({0, 2}), 4 * 4 + 2},  // 4 nodes on 2 histories, 4 trees
      {"original 1 of 2", StageKey::of_original({1}, {2}), 2 * 1 + 2},
      {"exact round 0 n = 10", StageKey::of_exact_round(0, 10), 2 * 4 * 7 + 2},
      {"exact round 2 n = 100 0:1 3:6", StageKey::of_exact_round(2, 100, {{0, 1}, {3, 6}}), 2 * 2 + 3},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    EXPECT_EQ(to_string(c.key), c.name);
    const StageKey got = StageKey::parse(c.name, shape);
    EXPECT_EQ(got, c.key);
    EXPECT_EQ(got.value_count(shape), c.values);
  }
  EXPECT_EQ(StageKey::of_level(1).label(p), "n = 20");
  EXPECT_EQ(StageKey::of_original({1}, {2}).label(p), "N = 100 on 1 histories");
}

TEST(DecisionStage, RefusesUnknownMalformedAndOutOfRangeNames) {
  const DecisionParams p = params();
  const StageShape shape{p, 4, 3};
  for (const char* name : {"", "trees", "level", "level 3", "level -1", "level 01", "level 1 ", "level 1 of",
                           "level 1 of 0 1 2 3", "level 1 of 2 1", "level 0 means 1", "original", "original 3",
                           "original 1 1", "original 0 of", "original 0 of 4", "original  0", "exact round 0 n = 1",
                           "exact round 0 n = 101", "exact round 1 n = 20", "exact round 1 n = 20 0:0",
                           "exact round 1 n = 20 0:7", "exact round 1 n = 20 1:2 0:3", "exact round 0 n = 10 0:1"}) {
    SCOPED_TRACE(name);
    try {
      (void)StageKey::parse(name, shape);
      ADD_FAILURE() << "accepted";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("checkpoint: ", 0), 0u) << e.what();
    }
  }
}

}  // namespace
