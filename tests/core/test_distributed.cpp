// distributed_for and agree() against the Communicator contract, with K ranks simulated by K
// threads in one process (LocalGroup below), so that these run without MPI and under ASan; and
// CharacterizationRun / decide on K simulated ranks give every rank the single process's bits.
// (The real MPI transport is tested by tests/mpi/test_mpi.sh under mpirun.)
#include <algorithm>
#include <gtest/gtest.h>

#include <atomic>
#include <barrier>
#include <chrono>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <thread>

#include "ploss/core/communicator.hpp"
#include "ploss/core/distributed.hpp"
#include "ploss/experiment/characterization.hpp"
#include "ploss/experiment/decision.hpp"
#include "ploss/config/scenarios.hpp"

namespace {
using namespace ploss;

// K ranks as K threads: every collective is a write to the rank's slot between two barriers.
class LocalGroup {
 public:
  explicit LocalGroup(int k) : k_(k), barrier_(k), slots_(static_cast<std::size_t>(k)) {}
  class Rank final : public Communicator {
   public:
    Rank(LocalGroup& g, int r) : g_(g), r_(r) {}
    int rank() const override { return r_; }
    int size() const override { return g_.k_; }
    std::vector<std::string> all_gather(const std::string& mine) const override {
      g_.slots_[static_cast<std::size_t>(r_)] = mine;
      g_.barrier_.arrive_and_wait();
      auto all = g_.slots_;
      g_.barrier_.arrive_and_wait();
      return all;
    }
    void broadcast(std::string& bytes, int root) const override { bytes = all_gather(bytes)[static_cast<std::size_t>(root)]; }
    int all_reduce_max(int v) const override {
      int m = v;
      for (const auto& s : all_gather(std::to_string(v))) m = std::max(m, std::stoi(s));
      return m;
    }

   private:
    LocalGroup& g_;
    int r_;
  };
  // Runs fn(comm) on every rank, each on its own thread, and waits for all.
  void run(const std::function<void(const Communicator&)>& fn) {
    std::vector<std::thread> ts;
    for (int r = 0; r < k_; ++r)
      ts.emplace_back([this, r, &fn] {
        Rank comm(*this, r);
        fn(comm);
      });
    for (auto& t : ts) t.join();
  }

 private:
  int k_;
  std::barrier<> barrier_;
  std::vector<std::string> slots_;
};

TEST(Distributed, OwnedCountsPartitionTheItems) {
  for (long long count : {0LL, 1LL, 2LL, 7LL, 100LL})
    for (int size : {1, 2, 3, 5}) {
      long long sum = 0;
      for (int r = 0; r < size; ++r) sum += owned_count(count, r, size);
      EXPECT_EQ(sum, count) << count << " " << size;
    }
}

// Every rank gets every item's values in item order, each computed once, by its owner.
TEST(Distributed, EveryRankGetsEveryItemOnce) {
  for (int K : {1, 2, 3, 4}) {
    LocalGroup g(K);
    std::vector<std::atomic<int>> calls(23);
    std::vector<std::vector<double>> got(static_cast<std::size_t>(K));
    std::vector<WorkStats> stats(static_cast<std::size_t>(K));
    g.run([&](const Communicator& c) {
      const ExecutionContext ctx{.comm = &c, .threads = 1, .work = &stats[static_cast<std::size_t>(c.rank())]};
      got[static_cast<std::size_t>(c.rank())] = distributed_for(
          ctx, 23, 2,
          [&](long long item, double* out) {
            EXPECT_EQ(item % c.size(), c.rank());
            ++calls[static_cast<std::size_t>(item)];
            out[0] = static_cast<double>(item);
            out[1] = 1000.0 + static_cast<double>(c.rank());
          });
    });
    long long items = 0;
    for (int r = 0; r < K; ++r) {
      items += stats[static_cast<std::size_t>(r)].items;
      ASSERT_EQ(got[static_cast<std::size_t>(r)].size(), 46u);
      for (int i = 0; i < 23; ++i) {
        EXPECT_EQ(got[static_cast<std::size_t>(r)][2 * static_cast<std::size_t>(i)], i);
        EXPECT_EQ(got[static_cast<std::size_t>(r)][2 * static_cast<std::size_t>(i) + 1], 1000 + i % K);
      }
    }
    EXPECT_EQ(items, 23);
    for (auto& n : calls) EXPECT_EQ(n.load(), 1);
  }
}

// The same with a LoadBalance on every rank: every item once, every rank the same values.
TEST(Distributed, BalancedLoopsGiveEveryRankEveryItemOnce) {
  for (int K : {2, 3}) {
    LocalGroup g(K);
    std::vector<std::atomic<int>> calls(101);
    std::vector<std::vector<double>> got(static_cast<std::size_t>(K));
    std::vector<LoadBalance> balance(static_cast<std::size_t>(K));
    g.run([&](const Communicator& c) {
      for (int loop = 0; loop < 3; ++loop)  // the shares may change between loops
        got[static_cast<std::size_t>(c.rank())] = distributed_for(
            ExecutionContext{.comm = &c, .threads = 1, .balance = &balance[static_cast<std::size_t>(c.rank())]}, 101, 1,
            [&](long long item, double* out) {
              if (loop == 2) ++calls[static_cast<std::size_t>(item)];
              out[0] = static_cast<double>(item) * 3;
            });
    });
    for (int r = 0; r < K; ++r) {
      for (int i = 0; i < 101; ++i) EXPECT_EQ(got[static_cast<std::size_t>(r)][static_cast<std::size_t>(i)], 3 * i);
      EXPECT_EQ(balance[static_cast<std::size_t>(r)].shares(), balance[0].shares());  // the same bits everywhere
    }
    for (auto& n : calls) EXPECT_EQ(n.load(), 1);
  }
}

// owner() divides every range of items in proportion to the shares (low discrepancy): over
// 10,000 items and in every window of 100, a rank of share 1/4 owns 1/4 of them within 4 items.
TEST(Distributed, OwnersFollowTheSharesInEveryRange) {
  LoadBalance b;
  b.start({1.0, 3.0});
  EXPECT_DOUBLE_EQ(b.shares()[0], 0.25);
  int total = 0;
  for (long long w = 0; w < 100; ++w) {
    int in = 0;
    for (long long i = 100 * w; i < 100 * (w + 1); ++i) in += b.owner(i) == 0;
    EXPECT_NEAR(in, 25, 4) << "window " << w;
    total += in;
  }
  EXPECT_NEAR(total, 2500, 4);
}

// A rank four times slower gets a smaller share of the next loops (its measured speed).
TEST(Distributed, ASlowerRankGetsASmallerShare) {
  LocalGroup g(2);
  std::vector<LoadBalance> balance(2);
  std::vector<WorkStats> stats(2);
  g.run([&](const Communicator& c) {
    for (int loop = 0; loop < 3; ++loop)
      distributed_for(ExecutionContext{.comm = &c,
                                       .threads = 1,
                                       .balance = &balance[static_cast<std::size_t>(c.rank())],
                                       .work = &stats[static_cast<std::size_t>(c.rank())]},
                      40, 1, [&](long long, double* out) {
                        std::this_thread::sleep_for(std::chrono::milliseconds(c.rank() == 1 ? 8 : 2));
                        out[0] = 0;
                      });
  });
  // Equal at first; after two loops the share follows the speeds 4 : 1 (0.5 -> 0.65 -> 0.74).
  EXPECT_GT(balance[0].shares()[0], 0.65);
  EXPECT_GT(stats[0].items, stats[1].items);
}

// A failure on one rank reaches every rank as the same exception; no rank is left waiting.
TEST(Distributed, AFailureOnOneRankStopsEveryRankWithItsMessage) {
  LocalGroup g(3);
  std::vector<std::string> what(3);
  g.run([&](const Communicator& c) {
    try {
      distributed_for(ExecutionContext{.comm = &c, .threads = 1}, 9, 1, [&](long long item, double* out) {
        if (item == 4) throw Error("item 4 is bad");
        out[0] = 0;
      });
    } catch (const Error& e) {
      what[static_cast<std::size_t>(c.rank())] = e.what();
    }
  });
  for (const auto& w : what) EXPECT_EQ(w, "rank 1: item 4 is bad");  // item 4 belongs to rank 1
}

// With a phase name the context's progress sees that phase, a rising count and the total.
TEST(Distributed, ProgressReportsThePhaseToTheContext) {
  std::vector<long long> seen;
  ExecutionContext ctx;
  ctx.threads = 1;
  ctx.progress = [&](const std::string& phase, long long done, long long total) {
    EXPECT_EQ(phase, "phase x");
    EXPECT_EQ(total, 50);
    seen.push_back(done);
  };
  const auto v = distributed_for(ctx, 50, 1, [](long long item, double* out) { out[0] = static_cast<double>(item); },
                                 "phase x");
  ASSERT_EQ(v.size(), 50u);
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_EQ(seen.back(), 50);
  seen.clear();
  (void)distributed_for(ctx, 50, 1, [](long long, double* out) { out[0] = 0; });  // no phase: no report
  EXPECT_TRUE(seen.empty());
}

TEST(Distributed, ACancelOnOneRankCancelsEveryRank) {
  LocalGroup g(3);
  std::atomic<bool> flag{true};  // raised on rank 2 only
  std::atomic<int> cancelled{0};
  g.run([&](const Communicator& c) {
    try {
      distributed_for(ExecutionContext{.comm = &c, .threads = 1, .cancel = c.rank() == 2 ? &flag : nullptr}, 30, 1,
                      [](long long, double* out) { out[0] = 1; });
    } catch (const Cancelled&) {
      ++cancelled;
    }
  });
  EXPECT_EQ(cancelled.load(), 3);
}

TEST(Distributed, AgreedOnTheRootOnlyRunsThereAndReachesAll) {
  LocalGroup g(2);
  std::atomic<int> ran{0}, failed{0};
  g.run([&](const Communicator& c) {
    try {
      agreed(
          c,
          [&] {
            ++ran;
            throw std::runtime_error("disk full");
          },
          /*root_only=*/true);
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "disk full");
      ++failed;
    }
  });
  EXPECT_EQ(ran.load(), 1);
  EXPECT_EQ(failed.load(), 2);
}

bool same_pairs(const Characterization& a, const Characterization& b) {
  if (a.levels.size() != b.levels.size()) return false;
  for (std::size_t k = 0; k < a.levels.size(); ++k) {
    const auto& x = a.levels[k].pairs;
    const auto& y = b.levels[k].pairs;
    if (x.size() != y.size() || std::memcmp(x.data(), y.data(), x.size() * sizeof(PairSample)) != 0) return false;
  }
  return true;
}

// Scenario s run by K simulated ranks: every rank's result.
std::vector<Characterization> on_ranks(const Scenario& s, int K) {
  std::vector<Characterization> got(static_cast<std::size_t>(K));
  LocalGroup g(K);
  g.run([&](const Communicator& c) {
    CharacterizationRun run(s.problem, s.pi, s.pi_prime, s.params);
    run.set_communicator(&c);
    run.run_all();
    got[static_cast<std::size_t>(c.rank())] = run.result();
  });
  return got;
}

// The bits of a run do not depend on the number of ranks: (a) and (b), every bound kind.
TEST(Distributed, CharacterizationOnThreeRanksIsTheSingleProcessBitForBit) {
  for (auto [op, kind] : {std::pair{SimplificationOperator::kA, BoundKind::kClt},
                          std::pair{SimplificationOperator::kB, BoundKind::kMinMax}}) {
    Scenario s = toy_scenario();
    s.params.particles = 120;
    s.params.tree.root_observations = 20;
    s.params.simplification.op = op;
    s.params.simplification.n = {40, 20};
    s.params.simplification.repetitions = 5;
    s.params.bounds.kind = kind;
    s.params.threads = 1;
    const Characterization one = characterize(s.problem, s.pi, s.pi_prime, s.params);
    for (const auto& c : on_ranks(s, 3)) EXPECT_TRUE(same_pairs(one, c));
  }
}

TEST(Distributed, EntropyRewardsOnTwoRanksAreTheSingleProcessBitForBit) {
  Scenario s = beacon_scenario1();
  s.params.particles = 150;
  s.params.tree.root_observations = 10;
  s.params.simplification.n = {30, 15};
  s.params.simplification.repetitions = 4;
  s.params.threads = 1;
  const Characterization one = characterize(s.problem, s.pi, s.pi_prime, s.params);
  for (const auto& c : on_ranks(s, 2)) EXPECT_TRUE(same_pairs(one, c));
}

// decide on 3 ranks: every rank the single process's decision, bit for bit.
TEST(Distributed, DecideOnThreeRanksIsTheSingleProcessDecision) {
  Scenario s = toy_scenario();
  std::vector<Policy> candidates;
  for (double a : {-1.0, -0.95, -0.9}) {
    Vector v(1);
    v << a;
    candidates.push_back(Policy::open_loop(std::vector<Vector>(3, v), "dive" + std::to_string(a)));
  }
  DecisionParams p;
  p.particles = 150;
  p.tree = s.params.tree;
  p.tree.root_observations = 30;
  p.levels = {20, 60};
  p.repetitions = 6;
  p.validate = true;
  p.threads = 1;
  const Decision one = decide(s.problem, candidates, p);
  std::vector<Decision> got(3);
  LocalGroup g(3);
  g.run([&](const Communicator& c) { got[static_cast<std::size_t>(c.rank())] = decide(s.problem, candidates, p, {}, nullptr, &c); });
  for (const auto& d : got) {
    EXPECT_EQ(d.chosen, one.chosen);
    EXPECT_EQ(d.n, one.n);
    EXPECT_EQ(d.objectives, one.objectives);  // exact: the same doubles
    EXPECT_EQ(d.original_objectives, one.original_objectives);
    EXPECT_EQ(d.beta_union, one.beta_union);
    ASSERT_EQ(d.levels.size(), one.levels.size());
    for (std::size_t k = 0; k < d.levels.size(); ++k) EXPECT_EQ(d.levels[k].beta, one.levels[k].beta);
  }
}

}  // namespace
