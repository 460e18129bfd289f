// decision.guarantee = "objective" (two-level Monte Carlo over the particle count): the estimate
// with every history at N is the N evaluation itself; the statement holds over seeds on a small
// beacon world; the rule skips the base level where it cannot pay (a cheap reward); the rule is
// refused with a CVaR projection; one round of it (objective_round) certifies only what its
// interval shows: never from NaN, a zero spread or a one-history sample, and false certificates
// no more often than its risk share on hard populations; decide() refuses non-finite returns.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "ploss/config/config.hpp"
#include "ploss/config/scenarios.hpp"
#include "ploss/core/error.hpp"
#include "ploss/experiment/decision.hpp"
#include "ploss/bounds/return_bounds.hpp"
#include "ploss/rng/stream.hpp"

namespace {
using namespace ploss;

std::size_t ix_size(long long v) { return static_cast<std::size_t>(v); }

// configs/beacons_decide.toml, small: N = 150, 60 histories, levels 10 and 25.
RunConfig small_beacons(std::vector<std::string> more = {}) {
  std::vector<std::string> set = {"belief.particles=150", "tree.root_observations=60", "decision.levels=[10, 25]", "simplification.n=[25]",
                                  "simplification.repetitions=8"};
  set.insert(set.end(), more.begin(), more.end());
  return load_config(std::string(PLOSS_SOURCE_DIR) + "/configs/beacons_decide.toml", set);
}

Decision run(const RunConfig& c, std::uint64_t seed, double delta, int histories = 0) {
  DecisionParams p = c.decision;
  p.guarantee = DecisionGuarantee::kObjective;
  p.seed = seed;
  p.delta = delta;
  p.risk = 0.1;
  p.validate = true;
  p.objective_histories = histories;
  p.threads = 2;
  return decide(c.problem, c.candidates, p);
}
}  // namespace

// With every history evaluated with N particles there is nothing left to estimate: the objectives
// are the N evaluation's, bit for bit, and so is the choice.
TEST(DecisionObjective, EveryHistoryAtNIsTheNEvaluation) {
  const RunConfig c = small_beacons();
  const Decision d = run(c, 3, 0.0, 60);
  ASSERT_TRUE(d.validated);
  EXPECT_EQ(d.objectives, d.original_objectives);
  EXPECT_EQ(d.chosen, d.original_best);
  EXPECT_DOUBLE_EQ(d.realized_loss, 0.0);
  EXPECT_EQ(d.n, 150);
}

// Over 12 seeds at Delta = 0.5, risk = 0.1: the realized loss exceeds Delta at most as often as
// risk allows. With 12 independent runs the count of failures is Binomial(12, <= 0.1): P(>= 4) <=
// 0.026, so more than 3 failures would reject the rule at the 3 % level. Some decision must be
// certified below N, else the check is empty.
TEST(DecisionObjective, TheStatementHoldsOverSeeds) {
  const RunConfig c = small_beacons();
  int failures = 0, certified = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const Decision d = run(c, seed, 0.5);
    ASSERT_TRUE(d.validated);
    failures += d.realized_loss > 0.5;
    certified += d.guaranteed;
    EXPECT_EQ(d.guarantee_held, !d.guaranteed || d.realized_loss <= 0.5);
    // Every stage that ran records its time; the N stages their intervals.
    for (const auto& l : d.levels)
      if (!l.skipped && !l.lower.empty()) {
        ASSERT_EQ(l.lower.size(), c.candidates.size());
        for (std::size_t k = 0; k < l.lower.size(); ++k) EXPECT_LE(l.lower[k], l.upper[k]);
      }
  }
  EXPECT_LE(failures, 3);
  EXPECT_GT(certified, 0) << "no decision was certified below N: the check above is empty";
}

// Where it is hard: configs/beacons_decide_tied.toml (two plans whose N-particle objectives nearly
// tie) at Delta = 0, with 80 histories, over 12 seeds. A false certificate (certified, and the
// realized loss above 0) has probability at most risk = 0.1 per seed, so more than 3 of 12 would
// reject the rule at the 3 % level (Binomial(12, 0.1): P(>= 4) <= 0.026). The 100-seed figure at
// 300 histories is in docs/RESULTS.md. Some seed must be certified, else the check is empty.
TEST(DecisionObjective, TheTiedWorldOverSeeds) {
  const RunConfig c = load_config(std::string(PLOSS_SOURCE_DIR) + "/configs/beacons_decide_tied.toml",
                                  {"tree.root_observations=80"});
  int false_certificates = 0, certified = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    DecisionParams p = c.decision;
    p.seed = seed;
    p.delta = 0.0;
    p.risk = 0.1;
    p.validate = true;
    p.threads = 2;
    const Decision d = decide(c.problem, c.candidates, p);
    false_certificates += d.guaranteed && d.realized_loss > 0.0;
    certified += d.guaranteed;
  }
  EXPECT_LE(false_certificates, 3);
  EXPECT_GT(certified, 0) << "no seed was certified below N: the check above is empty";
}

// The toy's mean_state reward costs O(N): the base level with m n-particle filters costs more than
// the N rewards it would save, so the rule says so and decides with N (the choice is N's).
TEST(DecisionObjective, SkipsTheBaseLevelWhereItCannotPay) {
  const RunConfig c = load_config(std::string(PLOSS_SOURCE_DIR) + "/configs/toy_decide.toml",
                                  {"tree.root_observations=100", "belief.particles=300"});
  const Decision d = run(c, 1, 0.1);
  ASSERT_FALSE(d.levels.empty());
  EXPECT_TRUE(d.levels.front().skipped);
  EXPECT_GT(d.levels.front().predicted_time_s, 0.0);
  EXPECT_FALSE(d.guaranteed);
  EXPECT_EQ(d.chosen, d.original_best);
}

// A CVaR is not a mean: the multilevel telescoping sum does not carry over, so the rule refuses it
// with the key and the allowed values.
TEST(DecisionObjective, RefusesACvarProjection) {
  EXPECT_THROW(small_beacons({"decision.projection=\"cvar\""}), Error);
  try {
    small_beacons({"decision.projection=\"cvar\""});
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("decision.guarantee"), std::string::npos) << what;
    EXPECT_NE(what.find("paper, elimination, objective, exact"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(small_beacons({"decision.projection=\"cvar\"", "decision.guarantee=\"paper\""}));
}

// ---- The rule at one round (objective_round): what it may and may not certify. ----

// Student's exact quantile against closed forms and tables: nu = 1 is Cauchy, t = cot(pi q); nu =
// 2 has t = (1 - 2q) / sqrt(2 q (1 - q)); the others are tabulated values (to the table's digits).
// The Cornish-Fisher series the rule used before gave 10.5 at (q, nu) = (0.0125, 1) and 0.14 too
// little at (1e-4, 10): too narrow, so too many certificates.
TEST(StudentT, UpperQuantileIsExact) {
  const double pi = 3.14159265358979323846;
  for (double q : {0.25, 0.05, 0.0125, 1e-3, 1e-6}) {
    EXPECT_NEAR(student_t_upper_quantile(q, 1), 1.0 / std::tan(pi * q), 1e-9 / q) << q;
    EXPECT_NEAR(student_t_upper_quantile(q, 2), (1 - 2 * q) / std::sqrt(2 * q * (1 - q)), 1e-9 / std::sqrt(q)) << q;
  }
  EXPECT_NEAR(student_t_upper_quantile(0.0125, 1), 25.4517, 1e-4);
  EXPECT_NEAR(student_t_upper_quantile(0.025, 10), 2.228139, 1e-6);
  EXPECT_NEAR(student_t_upper_quantile(0.05, 29), 1.699127, 1e-6);
  EXPECT_NEAR(student_t_upper_quantile(1e-4, 10), 5.693820, 1e-5);
  EXPECT_NEAR(student_t_upper_quantile(0.005, 120), 2.617421, 1e-6);
  // Above the normal quantile, and down to it as nu grows.
  for (double nu : {1.0, 5.0, 30.0, 1e3}) EXPECT_GT(student_t_upper_quantile(0.01, nu), normal_upper_quantile(0.01));
  EXPECT_NEAR(student_t_upper_quantile(0.01, 1e7), normal_upper_quantile(0.01), 1e-5);
  EXPECT_THROW(student_t_upper_quantile(0.0, 5), Error);
  EXPECT_THROW(student_t_upper_quantile(0.1, 0), Error);
  EXPECT_THROW(student_t_upper_quantile(std::nan(""), 5), Error);
}

// Two histories (S = 2): the bound is the formula, worked by hand. J_0 = 0 + 0.2, J_1 = -1 + 0.2;
// the paired corrections Y_1 - Y_0 = (-0.1, 0.1): sd sqrt(0.02), fpc sqrt(1/2 - 1/100), t at q =
// 0.05 with one degree of freedom.
TEST(ObjectiveRound, TwoHistoriesIsTheFormula) {
  const std::vector<double> base = {0.0, -1.0};
  const std::vector<std::vector<double>> y = {{0.1, 0.3}, {0.0, 0.4}};
  const double t = student_t_upper_quantile(0.05, 1), ucb = -1.0 + t * std::sqrt(0.02) * std::sqrt(0.5 - 0.01);
  ASSERT_LT(ucb, 0.0);
  const ObjectiveRound r = objective_round(base, y, 100, 0.0, 0.05);
  EXPECT_EQ(r.level.chosen, 0);
  EXPECT_TRUE(r.level.accepted);
  EXPECT_DOUBLE_EQ(r.level.objective[0], 0.2);
  EXPECT_DOUBLE_EQ(r.level.objective[1], -0.8);
  EXPECT_EQ(r.level.in_play, std::vector<int>{0});
  EXPECT_DOUBLE_EQ(r.level.beta_union, 0.05);
  // The same data with the bound just above Delta: no certificate. Delta = 0 needs ucb <= 0.
  const std::vector<double> close = {0.0, -1.0 - ucb + 1e-9};
  const ObjectiveRound tight = objective_round(close, y, 100, 0.0, 0.05);
  EXPECT_FALSE(tight.level.accepted);
  EXPECT_EQ(tight.level.in_play, (std::vector<int>{0, 1}));
  EXPECT_TRUE(objective_round(close, y, 100, 2e-9, 0.05).level.accepted);
}

// One history, no population left over, ragged rows, or a share outside (0, 1): refused.
TEST(ObjectiveRound, RefusesWhatCannotBeAnInterval) {
  const std::vector<double> base = {0.0, -1.0};
  EXPECT_THROW(objective_round(base, {{0.1}, {0.0}}, 100, 0.0, 0.05), Error);           // S = 1
  EXPECT_THROW(objective_round(base, {{0.1, 0.2}, {0.0, 0.1}}, 1, 0.0, 0.05), Error);   // S > P
  EXPECT_THROW(objective_round(base, {{0.1, 0.2}, {0.0}}, 100, 0.0, 0.05), Error);      // ragged
  EXPECT_THROW(objective_round(std::vector<double>{0.0}, {{0.1, 0.2}}, 100, 0.0, 0.05), Error);  // K = 1
  EXPECT_THROW(objective_round(base, {{0.1, 0.2}, {0.0, 0.1}}, 100, 0.0, 0.0), Error);  // share
}

// A NaN or an infinity anywhere is an error, never a certificate: with NaN, `ucb > delta` is
// false, which is how a NaN standard deviation once certified every decision.
TEST(ObjectiveRound, NonFiniteValuesAreErrorsNotCertificates) {
  const double nan = std::nan(""), inf = INFINITY;
  const std::vector<std::vector<double>> y = {{0.1, 0.3, 0.2}, {0.0, 0.4, 0.1}};
  for (double bad : {nan, inf, -inf}) {
    EXPECT_THROW(objective_round(std::vector<double>{0.0, bad}, y, 100, 0.0, 0.05), Error) << bad;
    auto z = y;
    z[1][2] = bad;
    EXPECT_THROW(objective_round(std::vector<double>{0.0, -1.0}, z, 100, 0.0, 0.05), Error) << bad;
  }
  EXPECT_THROW(objective_round(std::vector<double>{0.0, -1.0}, y, 100, nan, 0.05), Error);
}

// Paired corrections that all agree (sd = 0) say nothing about their spread: however far below
// Delta the estimate, no certificate from a part of the histories, and the candidate stays in
// play. With every history (S = P) the estimate is exact and certifies. All candidates equal is
// the same case.
TEST(ObjectiveRound, ZeroSpreadCertifiesNothingBelowEveryHistory) {
  const std::vector<std::vector<double>> y = {{0.5, 0.2, 0.9}, {1.5, 1.2, 1.9}};  // Y_1 - Y_0 = 1 each
  const ObjectiveRound r = objective_round(std::vector<double>{0.0, -10.0}, y, 50, 1.0, 0.05);
  EXPECT_EQ(r.level.chosen, 0);
  EXPECT_FALSE(r.level.accepted);
  EXPECT_EQ(r.level.in_play, (std::vector<int>{0, 1}));
  EXPECT_TRUE(objective_round(std::vector<double>{0.0, -10.0}, y, 3, 1.0, 0.05).level.accepted);
  const std::vector<std::vector<double>> same(3, {0.1, -0.4, 0.3});
  const ObjectiveRound eq = objective_round(std::vector<double>{2.0, 2.0, 2.0}, same, 40, 0.5, 0.05);
  EXPECT_EQ(eq.level.chosen, 0);  // lowest index on ties
  EXPECT_FALSE(eq.level.accepted);
}

// The rule's error rate where it is hard, on synthetic populations whose truth is known: two
// candidates whose P-history objectives differ by 0.02 sd at Delta = 0 (so certifying the worse
// one is false, and happens with probability close to the round's share), with paired corrections
// normal, skewed either way (centred lognormal with sigma = 0.6 and 1, gamma = 2.3 and 6.2, and
// their mirrors) and heavy-tailed (t with 3 degrees of freedom), samples of S = 30 of P = 600. The
// plain t bound fails the right-skewed lognormals (13.6 % at sigma = 1); the skew correction and
// Cochran's gate of the rule bring them within the share (docs/DECISIONS.md "Skew"). Over T = 4000 fixed-seed trials each
// the false-certificate frequency must stay below share + 3 binomial sd (share = 0.05: 0.0605), a
// bound a correct rule fails with probability about 0.001 per law.
TEST(ObjectiveRound, FalseCertificatesStayWithinTheRiskOnHardPopulations) {
  const int P = 600, S = 30, T = 4000;
  const double share = 0.05, delta = 0.0, gap = 0.02;
  rng::Stream draws(2024, rng::Purpose::kTest, {99});
  const double sigmas[] = {0.0, 0.6, 0.6, 1.0, 1.0};
  for (int law = 0; law < 6; ++law) {
    // Population: Y_1 - Y_0 per history (the paired correction), centred and scaled to sd 1.
    std::vector<double> d(ix_size(P));
    for (auto& v : d) {
      const double z = draws.normal();
      if (law == 0) {
        v = z;
      } else if (law <= 4) {
        v = (law % 2 == 1 ? 1 : -1) * std::exp(sigmas[law] * z);
      } else {
        double c = 0;
        for (int j = 0; j < 3; ++j) c += std::pow(draws.normal(), 2);
        v = z / std::sqrt(c / 3);
      }
    }
    double m = 0, ss = 0;
    for (double v : d) m += v / P;
    for (double v : d) ss += (v - m) * (v - m);
    for (auto& v : d) v = (v - m) / std::sqrt(ss / (P - 1));
    // J_0 = 0 + mean_P(Y_0) = 0, J_1 = gap + mean_P(d) = gap: choosing 0 loses gap > Delta.
    const std::vector<double> base = {0.0, gap};
    int false_certs = 0;
    std::vector<int> order(ix_size(P));
    for (int trial = 0; trial < T; ++trial) {
      std::iota(order.begin(), order.end(), 0);
      for (int i = 0; i < S; ++i)
        std::swap(order[ix_size(i)], order[ix_size(i + static_cast<long long>(draws.below(ix_size(P - i))))]);
      std::vector<std::vector<double>> y(2, std::vector<double>(ix_size(S), 0.0));
      for (int s = 0; s < S; ++s) y[1][ix_size(s)] = d[ix_size(order[ix_size(s)])];
      const ObjectiveRound r = objective_round(base, y, P, delta, share);
      false_certs += r.level.accepted && r.level.chosen == 0;
    }
    const double bound = share + 3 * std::sqrt(share * (1 - share) / T);
    std::printf("law %d: %d false certificates in %d (%.4f; bound %.4f)\n", law, false_certs, T,
                static_cast<double>(false_certs) / T, bound);
    EXPECT_LE(static_cast<double>(false_certs) / T, bound) << "law " << law;
  }
}

// The candidates a round shows worse (`dominated`, which leave the later rounds): only those whose
// bound D_kc + t' se is below 0, never the chosen one, never a zero-spread comparison; and the
// Bonferroni count `comparisons` sets q = share / comparisons (a round over the candidates still
// in play of a larger set keeps the set's K - 1).
TEST(ObjectiveRound, DominatedAreTheCandidatesBoundBelowTheBest) {
  const std::vector<double> base = {0.0, -5.0, -0.05};
  // Y_1 - Y_0 = (-0.1, 0.1, -0.1, 0.1) (no skew); Y_2 - Y_0 = (0.1, -0.2, 0.1, 0.1).
  const std::vector<std::vector<double>> y = {{0.1, 0.3, 0.2, 0.0}, {0.0, 0.4, 0.1, 0.1}, {0.2, 0.1, 0.3, 0.1}};
  const ObjectiveRound r = objective_round(base, y, 100, 0.0, 0.05);
  EXPECT_EQ(r.level.chosen, 0);
  EXPECT_EQ(r.dominated, std::vector<int>{1});  // J_1 is far below; J_2 within the noise
  EXPECT_FALSE(r.level.accepted);
  EXPECT_DOUBLE_EQ(r.level.beta[1], 0.025);
  const ObjectiveRound wide = objective_round(base, y, 100, 0.0, 0.05, 10);
  EXPECT_DOUBLE_EQ(wide.level.beta[1], 0.005);
  EXPECT_DOUBLE_EQ(wide.level.beta_union, 0.01);
  EXPECT_THROW(objective_round(base, y, 100, 0.0, 0.05, 1), Error);  // fewer than K - 1
  const std::vector<std::vector<double>> flat = {{0.5, 0.2, 0.9}, {1.5, 1.2, 1.9}};  // zero spread
  EXPECT_TRUE(objective_round(std::vector<double>{0.0, -10.0}, flat, 50, 0.0, 0.05).dominated.empty());
}

// Why a candidate may leave (docs/DECISIONS.md, "Candidates that leave"): the best b leaves only
// when its bound against the round's c misses D_bc >= 0, with probability <= q per comparison. On
// synthetic populations of K = 8 candidates (P = 600, S = 30) where b leads the runner-up by 0.02
// sd of their paired corrections and the six others trail by 0.3 to 1.5 sd, over T = 4000
// fixed-seed trials, b is dominated in a fraction at most share + 3 binomial sd (share = 0.05:
// 0.0605), while the clearly worse are dominated in most trials (what makes the later rounds
// cheaper).
TEST(ObjectiveRound, TheBestLeavesWithinTheRiskAndTheWorseLeaveOften) {
  const int P = 600, S = 30, T = 4000, K = 8;
  const double share = 0.05;
  rng::Stream draws(2025, rng::Purpose::kTest, {7});
  // Y_k per history: a shared part (common random numbers) plus each candidate's own, sd 1.
  std::vector<std::vector<double>> pop(ix_size(K), std::vector<double>(ix_size(P)));
  for (int i = 0; i < P; ++i) {
    const double common = draws.normal();
    for (int k = 0; k < K; ++k) pop[ix_size(k)][ix_size(i)] = common + std::sqrt(0.5) * draws.normal();
  }
  std::vector<double> mean_y(ix_size(K), 0.0);
  for (int k = 0; k < K; ++k)
    for (double v : pop[ix_size(k)]) mean_y[ix_size(k)] += v / P;
  // The base means put J_b = J_1 + 0.02, the others 0.3 .. 1.5 below J_b: J_k = base_k + mean_y_k.
  const double lag[K] = {0.0, 0.02, 0.3, 0.5, 0.7, 0.9, 1.2, 1.5};
  std::vector<double> base(ix_size(K));
  for (int k = 0; k < K; ++k) base[ix_size(k)] = -lag[k] - mean_y[ix_size(k)];
  int best_dropped = 0;
  long long worse_dropped = 0;
  std::vector<int> order(ix_size(P));
  for (int trial = 0; trial < T; ++trial) {
    std::iota(order.begin(), order.end(), 0);
    for (int i = 0; i < S; ++i)
      std::swap(order[ix_size(i)], order[ix_size(i + static_cast<long long>(draws.below(ix_size(P - i))))]);
    std::vector<std::vector<double>> y(ix_size(K), std::vector<double>(ix_size(S)));
    for (int k = 0; k < K; ++k)
      for (int s = 0; s < S; ++s) y[ix_size(k)][ix_size(s)] = pop[ix_size(k)][ix_size(order[ix_size(s)])];
    const ObjectiveRound r = objective_round(base, y, P, 0.0, share);
    best_dropped += std::find(r.dominated.begin(), r.dominated.end(), 0) != r.dominated.end();
    for (int k : r.dominated) worse_dropped += k >= 2;
  }
  const double bound = share + 3 * std::sqrt(share * (1 - share) / T);
  EXPECT_LE(static_cast<double>(best_dropped) / T, bound);
  EXPECT_GT(static_cast<double>(worse_dropped) / (6.0 * T), 0.5);
}

// ---- decide() at the edges. ----

// A reward that yields NaN stops the decision with an Error that names the candidate and the
// history, on the N-particle path (objective, which goes to N with a cheap custom reward) and on
// the simplified one (paper, at n = 10): a non-finite value is never compared.
TEST(DecisionObjective, NonFiniteReturnsAreErrorsNamingTheCandidate) {
  RunConfig c = small_beacons();
  c.problem.reward = RewardSpec::custom_reward([](const FilterStep& s) {
    return s.posterior.size() == 150 ? std::nan("") : s.posterior.mean()(0);
  });
  try {
    run(c, 1, 0.5);
    ADD_FAILURE() << "a NaN return was decided on";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("candidate '"), std::string::npos) << what;
    EXPECT_NE(what.find("history"), std::string::npos) << what;
    EXPECT_NE(what.find("nan"), std::string::npos) << what;
  }
  c.problem.reward = RewardSpec::custom_reward([](const FilterStep& s) {
    return s.posterior.size() < 150 ? INFINITY : s.posterior.mean()(0);
  });
  DecisionParams p = c.decision;
  p.guarantee = DecisionGuarantee::kPaper;
  p.threads = 2;
  try {
    decide(c.problem, c.candidates, p);
    ADD_FAILURE() << "an infinite simplified return was decided on";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("at n = 10"), std::string::npos) << what;
    EXPECT_NE(what.find("inf"), std::string::npos) << what;
  }
}

// One history cannot give a standard deviation: refused, naming the key. Two are allowed, with a
// warning that the CLT is strained, and whatever is certified still holds in validation.
TEST(DecisionObjective, SmallFirstSamplesAreRefusedOrWarned) {
  const RunConfig c = small_beacons();
  try {
    run(c, 1, 0.1, 1);
    ADD_FAILURE() << "objective_histories = 1 was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("decision.objective_histories"), std::string::npos) << e.what();
  }
  const Decision d = run(c, 1, 0.1, 2);
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_NE(d.warnings[0].find("below 30"), std::string::npos) << d.warnings[0];
  EXPECT_TRUE(d.guarantee_held) << d.statement << " realized loss " << d.realized_loss;
  EXPECT_TRUE(run(c, 1, 0.1, 30).warnings.empty());
}

// The statement names the procedure's level, 1 - risk, and beta_union is what all its possible
// rounds spend together: risk (1 - 2^-R), R the rounds below every history (30, 60 of P = 60: R = 1).
TEST(DecisionObjective, TheStatementSaysTheProceduresLevel) {
  const RunConfig c = small_beacons();
  const Decision d = run(c, 2, 2.0);
  ASSERT_TRUE(d.guaranteed) << d.statement;
  EXPECT_NE(d.statement.find("probability at least 1 - risk = 0.9"), std::string::npos) << d.statement;
  EXPECT_DOUBLE_EQ(d.beta_union, 0.1 * (1 - 0.5));
}

// Three copies of one plan at Delta = 0: their N-particle objectives differ by sampling noise
// alone, so a certificate "within 0 of the best" is a claim about noise. Over 8 seeds, whatever is
// certified holds (a failure has probability <= risk each; more than 2 of 8 at risk 0.1 has
// probability 0.04).
TEST(DecisionObjective, EqualCandidatesAtDeltaZero) {
  RunConfig c = small_beacons();
  const Policy one = c.candidates.front();
  c.candidates = {one, one, one};
  int failures = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const Decision d = run(c, seed, 0.0);
    failures += !d.guarantee_held;
  }
  EXPECT_LE(failures, 2);
}

// Every round fails but some candidates left as worse: the in-play candidates alone get N
// particles on every history. Their objectives are then the N evaluation's, bit for bit, the
// choice is the argmax of J^N among them, and the decision is certified at Delta = 0 (the best
// never leaves on the rounds' event G, docs/DECISIONS.md). configs/beacons_episode.toml at a small
// size (N = 200, 100 histories, four candidates) and Delta = 0.1 (tight, so that rounds fail), over
// seeds: some seed must take this path, else the check is empty.
TEST(DecisionObjective, RoundsThatFailAfterCandidatesLeftEvaluateThoseInPlay) {
  const RunConfig c = load_config(std::string(PLOSS_SOURCE_DIR) + "/configs/beacons_episode.toml",
                                  {"belief.particles=200", "tree.root_observations=100"});
  int in_play_at_n = 0, lost = 0;
  for (std::uint64_t seed = 1; seed <= 16; ++seed) {
    DecisionParams p = c.decision;
    p.seed = seed;
    p.delta = 0.1;
    p.validate = true;
    p.threads = 2;
    const Decision d = decide(c.problem, c.candidates, p);
    ASSERT_TRUE(d.validated);
    const LevelDecision& last = d.levels.back();
    if (last.n != 200 || last.in_play.empty()) continue;  // certified in a round, or every candidate at N
    ++in_play_at_n;
    EXPECT_TRUE(d.guaranteed) << "seed " << seed;
    ASSERT_LT(last.in_play.size(), c.candidates.size());
    int best = last.in_play.front();
    for (int k : last.in_play) {
      EXPECT_EQ(d.objectives[ix_size(k)], d.original_objectives[ix_size(k)]) << "seed " << seed << ", candidate " << k;
      if (d.original_objectives[ix_size(k)] > d.original_objectives[ix_size(best)]) best = k;
    }
    EXPECT_EQ(d.chosen, best) << "seed " << seed;
    lost += d.realized_loss > 0;
  }
  std::printf("in-play completions: %d of 16 seeds, %d with a loss\n", in_play_at_n, lost);
  EXPECT_GT(in_play_at_n, 0) << "no seed took the in-play path: the check above is empty";
  // A loss means a better candidate left: on G never, so at most risk = 0.1 of the seeds that took
  // the path (Binomial(16, 0.1): P(>= 5) <= 0.017).
  EXPECT_LE(lost, 4);
}
