#pragma once
// decision.guarantee = "elimination" (racing) and the cost-aware ladder of "paper": the pure
// parts (the unit of the tests). docs/DECISIONS.md "decision.guarantee = elimination" derives the
// statement:
//   on a fraction at most risk of the histories, the chosen plan c* loses more than Delta against
//   some alternative: #{i : max_k (g_k,i - g_c*,i) > Delta} / P <= risk (N-particle returns g).
// A level drops k when it certifies, with k's share of the risk, that the level's best c loses to
// k by at most delta_ck on the other histories: D_ck = (g_k - g_c)+ <= Dbar_ck = (u_k - l_c)+
// wherever both bounds hold, so P(D_ck > delta) <= beta(P(Dbar_ck > delta)) (the theorem "Upper and
// Lower bounds" with the one-sided loss). Per history, (g_k - g_c*)+ <= (g_k - g_c)+ + (g_c - g_c*)+
// along every chain of eliminations k -> c -> ... -> c*, so the margins along any chain must sum to
// at most Delta: acc[a] is the largest sum along the chains that end at a (still in play).
#include <span>
#include <vector>

#include "ploss/experiment/decision.hpp"

namespace ploss {

// The smallest delta >= 0 with beta_bound(P(Dbar > delta), alpha) <= share, or -1 when even a
// delta above every sample does not do (share below 2 alpha - alpha^2). Dbar non-empty.
double certified_margin(std::span<const double> dbar, double share, double alpha);

// One level of the race.
struct EliminationStep {
  LevelDecision level;          // chosen: the best in play; objective, pbloss_tdf (P(Dbar_ck > delta_k)),
                                // beta (beta_ck at delta_k, for the dropped only), beta_union (their sum),
                                // in_play (after this level), accepted (one left)
  std::vector<int> eliminated;  // dropped at this level (by level.chosen)
  std::vector<double> margin;   // delta_ck used for each candidate dropped (0 elsewhere)
  std::vector<double> acc;      // acc after this level
};

// The race's rule at one level: c = the best of in_play by phi (lowest index on ties); each other
// k of in_play is dropped when delta_k = budget - acc[k] >= 0 gives beta_ck(delta_k) <= share, and
// then acc[c] = max(acc[c], budget) (every chain into k now ends at c with budget at most). The
// samples of candidates out of play are not read.
EliminationStep eliminate_level(const LevelSamples& s, const std::vector<int>& in_play, std::vector<double> acc,
                                double budget, double share, double alpha, Projection phi, double cvar_level);

// The race's last stage, with N particles on the contested candidates: g[k][i] (N-particle returns;
// rows of candidates not in S are not read), c = the best of S by phi. Returns the exact fraction of
// histories on which some a of S \ {c} beats c by more than Delta - acc[a] (the chains through a
// then sum to at most Delta); sets *chosen to c.
double final_union(const std::vector<std::vector<double>>& g, const std::vector<int>& S, const std::vector<double>& acc,
                   double delta, Projection phi, double cvar_level, int* chosen);

// paper: the samples as they would be at a level with `factor` times the particles, predicted
// (CLT bounds: each half-width scaled by 1 / sqrt(factor) around the sample; the returns kept). A
// cost heuristic for stopping the ladder early; it never enters a guarantee.
LevelSamples narrowed(const LevelSamples& s, double factor);

}  // namespace ploss
