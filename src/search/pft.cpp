// PFT-DPW with full, bounded (SITH) or simplified rewards (search/pft.hpp; docs/DECISIONS.md,
// "planner.kind = pft").
#include "ploss/search/pft.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>

#include "ploss/bounds/entropy_analytic.hpp"
#include "ploss/bounds/entropy_local.hpp"
#include "ploss/core/error.hpp"
#include "ploss/filter/particle_filter.hpp"
#include "ploss/filter/resample.hpp"
#include "ploss/simplify/simplification.hpp"

namespace ploss {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// What a stream of the search draws: (seed, kPlanner, {what, iteration, depth}). An iteration
// makes at most one belief and one rollout, and visits each depth once, so no two draws share a key.
enum class Draw : std::uint64_t { kRoot = 0, kAction = 1, kChild = 2, kBelief = 3, kRollout = 4 };

rng::Stream stream_of(const PftParams& p, Draw what, int iteration, int depth) {
  return rng::Stream(p.seed, rng::Purpose::kPlanner,
                     {static_cast<std::uint64_t>(what), static_cast<std::uint64_t>(iteration),
                      static_cast<std::uint64_t>(depth)});
}

// An interval of the entropy's subset bounds is a handful of log-sum-exps away from the exact
// reward's own rounding: widen it so that "with probability one" survives the last bits.
double rounding(double v) { return 1e-9 * (1.0 + std::fabs(v)); }

// The local bounds may cost at most this share of the exact reward's C^2 kernel terms
// (local_bounds_cost); dearer ones (beliefs no wider than a few motion standard deviations, or a
// small C) go to the exact reward at once: they would save little even if never refined.
constexpr double kLocalShare = 0.9;

// Progressive widening: a new child while count <= k N^alpha (pow(0, 0) = 1).
bool widen(std::size_t count, long long visits, double k, double alpha) {
  return static_cast<double>(count) <= k * std::pow(static_cast<double>(visits), alpha);
}

// A belief-dependent reward's interval: [lo, hi] from n of the C particles; n == C: the reward
// itself (lo == hi, the bits full computes).
struct Reward {
  double lo = 0, hi = 0;
  int n = 0;
  int level = 0;  // intervals computed so far (keys the next subset)
};

struct BeliefNode {
  int depth = 0;
  int iteration = 0;  // the simulation that made it (keys its step's stream)
  int parent = -1;  // its action node (-1: the root)
  long long visits = 0;
  Reward reward;                  // r(parent's belief, a, z, this belief)
  double leaf_lo = 0, leaf_hi = 0;  // L: the leaf value (zero or the rollout's rewards)
  std::vector<int> actions;       // action nodes, in the order they were added
  std::vector<int> untried;       // a discrete set's actions not added yet
  FilterStep step;                // posterior: this belief (the propagated set is released)
  double t_lo = 0, t_hi = 0;      // T = N r + discount (L + sum_a S(a))
};

struct ActionNode {
  int parent = 0;  // its belief node
  Vector action;
  long long visits = 0;
  std::vector<int> children;  // belief nodes, in the order they were made
  double s_lo = 0, s_hi = 0;  // S = sum over the children of T
};

struct Score {
  double lo, hi;
};

// The index the exact rule (argmax, the first on ties) picks when the intervals settle it, else
// empty; `contenders` gets the best lower end and every index it does not beat. If the intervals
// hold the exact scores, a settled index is the exact argmax: for j > b, x_b >= lo_b >= hi_j >= x_j;
// for j < b, x_b >= lo_b > hi_j >= x_j.
std::optional<int> settled_argmax(const std::vector<Score>& s, std::vector<int>& contenders) {
  int best = 0;
  for (int i = 1; i < static_cast<int>(s.size()); ++i)
    if (s[static_cast<std::size_t>(i)].lo > s[static_cast<std::size_t>(best)].lo) best = i;
  contenders.assign(1, best);
  const double lo = s[static_cast<std::size_t>(best)].lo;
  for (int j = 0; j < static_cast<int>(s.size()); ++j) {
    if (j == best) continue;
    const double hi = s[static_cast<std::size_t>(j)].hi;
    const bool beaten = j > best ? lo >= hi : lo > hi;
    if (!beaten) contenders.push_back(j);
  }
  if (contenders.size() == 1) return best;
  return std::nullopt;
}

// The step b -> (a, z) -> b' of a new belief: the filter's resampling and propagation, then an
// observation drawn through one propagated particle (chosen by the propagated set's weights), then
// the weights. The draws depend on b, a and the stream only, never on a reward.
void generate_belief(FilterStep& out, const ParticleBelief& b, const Vector& a, const Problem& problem, rng::Stream& s) {
  out.action = a;
  out.report = UpdateReport{};
  detail::resample_for_step_into(b, problem.filter, s, out.report.resampled, out.prior);
  propagate_into(out.prior, a, problem.transition, s, out.posterior);
  const Eigen::VectorXd& w = out.prior.weights();
  const double u = s.uniform();
  int j = 0;
  for (double c = w[0]; j + 1 < w.size() && c < u; c += w[++j]) {
  }
  out.observation = problem.observation.sample(out.posterior.particle(j), s);
  detail::observe_and_weigh(out, out.observation, problem.observation, problem.filter);
}

class Search {
 public:
  Search(const Problem& problem, const PftParams& p, ParticleBelief root, const std::atomic<bool>* cancel)
      : problem_(problem), simplified_part_(problem.reward.simplified_part()), p_(p), C_(root.size()), cancel_(cancel) {
    if (p_.reward_mode == PftRewardMode::kBounds && p_.bounds == PftBounds::kSubset)
      log_mx_ = *problem_.transition.max_log_pdf();
    BeliefNode r;
    r.step.posterior = std::move(root);
    if (!p_.continuous())
      for (int i = 0; i < static_cast<int>(p_.actions.size()); ++i) r.untried.push_back(i);
    beliefs_.push_back(std::move(r));
    stats_.beliefs_per_depth.assign(static_cast<std::size_t>(p_.depth) + 1, 0);
    stats_.visits_per_depth.assign(static_cast<std::size_t>(p_.depth) + 1, 0);
    stats_.beliefs_per_depth[0] = 1;
  }

  PftResult run() {
    const auto t0 = Clock::now();
    for (int it = 0;; ++it) {
      if (it > 0 && p_.iterations > 0 && it >= p_.iterations) break;
      if (it > 0 && p_.time_limit_s > 0 && seconds_since(t0) >= p_.time_limit_s) {
        stats_.time_limited = true;
        break;
      }
      if (cancel_ && cancel_->load(std::memory_order_relaxed)) throw Cancelled();
      simulate(it);
      stats_.iterations = it + 1;
    }
    PftResult out;
    const BeliefNode& root = beliefs_[0];
    for (int a : root.actions) {
      const ActionNode& an = actions_[static_cast<std::size_t>(a)];
      PftChild c;
      c.action = an.action;
      c.visits = static_cast<int>(an.visits);
      c.observations = static_cast<int>(an.children.size());
      out.children.push_back(c);
    }
    out.chosen = choose(0, /*exploration=*/0.0);
    for (std::size_t k = 0; k < root.actions.size(); ++k) {
      const ActionNode& an = actions_[static_cast<std::size_t>(root.actions[k])];
      PftChild& c = out.children[k];
      c.lower = an.s_lo / static_cast<double>(an.visits);
      c.upper = an.s_hi / static_cast<double>(an.visits);
      c.value = c.lower == c.upper ? c.lower : 0.5 * (c.lower + c.upper);
    }
    out.action = out.children[static_cast<std::size_t>(out.chosen)].action;
    stats_.beliefs = static_cast<long long>(beliefs_.size()) - 1;
    stats_.time_s = seconds_since(t0);
    out.stats = stats_;
    return out;
  }

 private:
  // One simulation from the root: down by UCB and widening to a new belief or the depth limit,
  // then the visit counts and the values along the path.
  void simulate(int it) {
    int b = 0;
    while (beliefs_[static_cast<std::size_t>(b)].depth < p_.depth) {
      const int a = select_action(b, it);
      ActionNode& an = actions_[static_cast<std::size_t>(a)];
      const int depth = beliefs_[static_cast<std::size_t>(b)].depth + 1;
      if (widen(an.children.size(), an.visits, p_.k_observation, p_.alpha_observation)) {
        b = new_belief(a, it);
        break;
      }
      rng::Stream s = stream_of(p_, Draw::kChild, it, depth);
      b = an.children[static_cast<std::size_t>(s.below(an.children.size()))];
    }
    for (int v = b; v >= 0;) {
      BeliefNode& node = beliefs_[static_cast<std::size_t>(v)];
      ++node.visits;
      ++stats_.visits_per_depth[static_cast<std::size_t>(node.depth)];
      if (node.parent < 0) break;
      ActionNode& an = actions_[static_cast<std::size_t>(node.parent)];
      ++an.visits;
      v = an.parent;
    }
    update_values(b);
  }

  // Action progressive widening at b, then UCB1 over b's actions.
  int select_action(int b, int it) {
    BeliefNode& node = beliefs_[static_cast<std::size_t>(b)];
    const bool more = p_.continuous() || !node.untried.empty();
    if (more && widen(node.actions.size(), node.visits, p_.k_action, p_.alpha_action)) {
      rng::Stream s = stream_of(p_, Draw::kAction, it, node.depth);
      ActionNode an;
      an.parent = b;
      if (p_.continuous()) {
        an.action = sample_box(s);
      } else {
        const auto k = static_cast<std::ptrdiff_t>(s.below(node.untried.size()));
        an.action = p_.actions[static_cast<std::size_t>(node.untried[static_cast<std::size_t>(k)])];
        node.untried.erase(node.untried.begin() + k);
      }
      node.actions.push_back(static_cast<int>(actions_.size()));
      actions_.push_back(std::move(an));
    }
    return node.actions[static_cast<std::size_t>(choose(b, p_.exploration))];
  }

  Vector sample_box(rng::Stream& s) const {
    Vector a(p_.action_low.size());
    for (Eigen::Index k = 0; k < a.size(); ++k) a[k] = s.uniform(p_.action_low[k], p_.action_high[k]);
    return a;
  }

  // argmax over b's actions of Q + c sqrt(ln N(b) / N(b, a)) (an action never tried first), the
  // first on ties; with intervals, refined until they settle it (the exact rule's choice).
  int choose(int b, double c) {
    const BeliefNode& node = beliefs_[static_cast<std::size_t>(b)];
    const double log_n = std::log(static_cast<double>(node.visits));
    std::vector<Score> s(node.actions.size());
    std::vector<int> contenders;
    for (;;) {
      for (std::size_t k = 0; k < s.size(); ++k) {
        const ActionNode& an = actions_[static_cast<std::size_t>(node.actions[k])];
        if (an.visits == 0) {
          s[k] = {kInf, kInf};
          continue;
        }
        const double n = static_cast<double>(an.visits);
        const double bonus = c > 0 ? c * std::sqrt(log_n / n) : 0.0;
        s[k] = {an.s_lo / n + bonus, an.s_hi / n + bonus};
      }
      if (const auto w = settled_argmax(s, contenders)) return *w;
      if (!refine_widest(node, contenders)) return contenders.front();  // all exact (a NaN score)
    }
  }

  // Refines the reward with the widest weighted interval in the subtrees of b's contending
  // actions (its weight: its coefficient N(u) discount^(d(u) - d(b) - 1) / N(b, a) in Q(b, a)).
  // False when every reward there is exact.
  bool refine_widest(const BeliefNode& b, const std::vector<int>& contenders) {
    int widest = -1;
    double widest_w = -1;
    std::vector<std::pair<int, double>> todo;  // (belief, discount^(depth below b's children))
    for (int k : contenders) {
      const ActionNode& an = actions_[static_cast<std::size_t>(b.actions[static_cast<std::size_t>(k)])];
      if (an.visits == 0) continue;
      const double inv_n = 1.0 / static_cast<double>(an.visits);
      todo.clear();
      for (int u : an.children) todo.emplace_back(u, inv_n);
      while (!todo.empty()) {
        const auto [u, g] = todo.back();
        todo.pop_back();
        const BeliefNode& node = beliefs_[static_cast<std::size_t>(u)];
        if (node.reward.n < C_) {
          const double w = g * static_cast<double>(node.visits) * (node.reward.hi - node.reward.lo);
          if (w > widest_w || (w == widest_w && u < widest)) {
            widest_w = w;
            widest = u;
          }
        }
        for (int a2 : node.actions)
          for (int v : actions_[static_cast<std::size_t>(a2)].children) todo.emplace_back(v, g * p_.discount);
      }
    }
    if (widest < 0) return false;
    refine(widest);
    update_values(widest);
    return true;
  }

  // Belief u's exact reward. A ladder of subsets (2n, 4n, ...) would rarely pay: UCB keeps its
  // scores within a bonus step of each other, so an interval that cannot settle a choice at n
  // seldom settles it at 2n either (on configs/beacons_pft.toml every one of 299 refinements to
  // 2n = 50 of C = 200 went on to C: docs/PERFORMANCE.md), and a bound at m costs 2m/C of the
  // exact reward.
  // The step is made again from its parent and its stream (the same draws, the same bits) rather
  // than kept: keeping every interval's propagated set cost more (memory first touched) than the
  // few refinements' filter steps.
  void refine(int u) {
    BeliefNode& node = beliefs_[static_cast<std::size_t>(u)];
    ++stats_.refinements;
    const ActionNode& an = actions_[static_cast<std::size_t>(node.parent)];
    rng::Stream s = stream_of(p_, Draw::kBelief, node.iteration, node.depth);
    generate_belief(scratch_, beliefs_[static_cast<std::size_t>(an.parent)].step.posterior, an.action, problem_, s);
    node.reward = bounded_reward(scratch_, u, C_, node.reward);
  }

  // A new belief under action node a: its step, its reward in the mode's form, its leaf value.
  int new_belief(int a, int it) {
    const int b = actions_[static_cast<std::size_t>(a)].parent;
    BeliefNode node;
    node.parent = a;
    node.depth = beliefs_[static_cast<std::size_t>(b)].depth + 1;
    node.iteration = it;
    const int u = static_cast<int>(beliefs_.size());
    rng::Stream s = stream_of(p_, Draw::kBelief, it, node.depth);
    generate_belief(node.step, beliefs_[static_cast<std::size_t>(b)].step.posterior,
                    actions_[static_cast<std::size_t>(a)].action, problem_, s);
    node.reward = first_reward(node.step, u);
    release_prior(node);
    if (!p_.continuous())
      for (int i = 0; i < static_cast<int>(p_.actions.size()); ++i) node.untried.push_back(i);
    if (p_.leaf == PftLeaf::kRollout) node.leaf_lo = node.leaf_hi = rollout(node.step.posterior, u, node.depth, it);
    ++stats_.beliefs_per_depth[static_cast<std::size_t>(node.depth)];
    beliefs_.push_back(std::move(node));
    actions_[static_cast<std::size_t>(a)].children.push_back(u);
    return u;
  }

  // Children need a belief's posterior only: its propagated set goes once its first reward is in.
  static void release_prior(BeliefNode& node) {
    node.step.prior = ParticleBelief();
    node.step.log_likelihood.resize(0);
  }

  // A rollout with uniformly drawn actions from depth d to the depth limit: the discounted sum
  // of its rewards (exact, or on n particles in simplified mode). In bounds mode they are exact:
  // keeping every rollout step for later refinement would take (depth - d) x 7C doubles a leaf.
  double rollout(const ParticleBelief& from, int leaf, int d, int it) {
    double value = 0, g = 1;
    FilterStep steps[2];
    const ParticleBelief* b = &from;
    for (int k = 0; d + k < p_.depth; ++k) {
      rng::Stream s = stream_of(p_, Draw::kRollout, it, d + k + 1);
      const Vector a = p_.continuous() ? sample_box(s) : p_.actions[static_cast<std::size_t>(s.below(p_.actions.size()))];
      FilterStep& step = steps[k % 2];
      generate_belief(step, *b, a, problem_, s);
      const double r =
          p_.reward_mode == PftRewardMode::kSimplified ? simplified_reward(step, leaf, 1 + k) : exact_reward(step);
      value += g * r;
      g *= p_.discount;
      b = &step.posterior;
    }
    return value;
  }

  Reward first_reward(const FilterStep& step, int u) {
    Reward r;
    switch (p_.reward_mode) {
      case PftRewardMode::kFull:
        r.lo = r.hi = exact_reward(step);
        r.n = C_;
        return r;
      case PftRewardMode::kSimplified:
        r.lo = r.hi = simplified_reward(step, u, 0);
        r.n = C_;  // final: never refined
        return r;
      case PftRewardMode::kBounds:
        if (p_.bounds == PftBounds::kLocal) return local_reward(step);
        r.lo = -kInf;
        r.hi = kInf;
        return bounded_reward(step, u, 2 * p_.subset >= C_ ? C_ : p_.subset, r);
    }
    return r;
  }

  double exact_reward(const FilterStep& step) {
    const auto t0 = Clock::now();
    const double r = problem_.reward(step, problem_.transition);
    stats_.reward_s += seconds_since(t0);
    ++stats_.exact_rewards;
    stats_.kernel_terms += entropy_terms(C_, C_);
    return r;
  }

  // The reward on the n particles of subsample_indices(C, n, seed, 0, node, replicate): replicate
  // 0 for a tree belief, 1 + k for step k of the rollout from that leaf.
  double simplified_reward(const FilterStep& step, int node, int replicate) {
    if (p_.subset >= C_) return exact_reward(step);
    const auto t0 = Clock::now();
    const std::vector<int> idx = subsample_indices(C_, p_.subset, p_.seed, 0, node, replicate);
    // A reward that splits keeps its state terms on the C particles (RewardSpec::splits).
    const double r = problem_.reward.splits()
                         ? problem_.reward.state_part(step, problem_.transition) +
                               simplified_part_(subsample_step(step, idx), problem_.transition)
                         : problem_.reward(subsample_step(step, idx), problem_.transition);
    stats_.reward_s += seconds_since(t0);
    ++stats_.subset_rewards;
    stats_.kernel_terms += entropy_terms(p_.subset, p_.subset);
    return r;
  }

  // rho = -H in [-H_up, -H_low] from n particles (entropy_kernel_bounds), intersected with the
  // interval it had; n == C: the exact reward.
  Reward bounded_reward(const FilterStep& step, int u, int n, Reward prev) {
    Reward r = prev;
    r.n = n;
    ++r.level;
    if (n >= C_) {
      r.lo = r.hi = exact_reward(step);
      r.n = C_;
      return r;
    }
    const auto t0 = Clock::now();
    const std::vector<int> idx = subsample_indices(C_, n, p_.seed, 0, u, r.level);
    const EntropyBounds h = entropy_kernel_bounds(step, idx, problem_.transition, log_mx_);
    stats_.reward_s += seconds_since(t0);
    ++stats_.subset_rewards;
    stats_.kernel_terms += 2LL * n * C_;
    r.lo = std::max(prev.lo, -h.upper - rounding(h.upper));
    r.hi = std::min(prev.hi, -h.lower + rounding(h.lower));
    return r;
  }

  // rho = -H in [-H_up, -H_low] from the cutoff windows (entropy_local_bounds), widened for
  // rounding; the exact reward at once where they would cost more than kLocalShare of it.
  Reward local_reward(const FilterStep& step) {
    Reward r;
    r.level = 1;
    const auto t0 = Clock::now();
    const double max_cost = kLocalShare * static_cast<double>(C_) * C_;
    const LocalEntropyBounds h = entropy_local_bounds(step, problem_.transition, p_.bounds_cutoff, max_cost);
    stats_.reward_s += seconds_since(t0);
    if (!h.evaluated) {
      ++stats_.local_exact;
      r.lo = r.hi = exact_reward(step);
      r.n = C_;
      return r;
    }
    ++stats_.subset_rewards;
    stats_.kernel_terms += h.kernel_terms;
    r.lo = -h.bounds.upper - rounding(h.bounds.upper);
    r.hi = -h.bounds.lower + rounding(h.bounds.lower);
    return r;  // r.n = 0 < C: an interval
  }

  long long entropy_terms(int n_in, int n_out) const {
    return problem_.reward.kind == RewardSpec::Kind::kEntropy ? static_cast<long long>(n_in) * n_out : n_out;
  }

  // T and S from belief u up to the root: the same formula, in the same order, in every mode.
  void update_values(int u) {
    for (int v = u; v >= 0;) {
      BeliefNode& node = beliefs_[static_cast<std::size_t>(v)];
      double lo = node.leaf_lo, hi = node.leaf_hi;
      for (int a : node.actions) {
        lo += actions_[static_cast<std::size_t>(a)].s_lo;
        hi += actions_[static_cast<std::size_t>(a)].s_hi;
      }
      const double n = static_cast<double>(node.visits);
      node.t_lo = n * node.reward.lo + p_.discount * lo;
      node.t_hi = n * node.reward.hi + p_.discount * hi;
      if (node.parent < 0) break;
      ActionNode& an = actions_[static_cast<std::size_t>(node.parent)];
      an.s_lo = an.s_hi = 0;
      for (int c : an.children) {
        an.s_lo += beliefs_[static_cast<std::size_t>(c)].t_lo;
        an.s_hi += beliefs_[static_cast<std::size_t>(c)].t_hi;
      }
      v = an.parent;
    }
  }

  const Problem& problem_;
  const RewardSpec simplified_part_;  // the reward's entropy terms alone where it splits
  const PftParams& p_;
  const int C_;
  const std::atomic<bool>* cancel_;
  double log_mx_ = 0;
  std::deque<BeliefNode> beliefs_;  // stable references while nodes are added
  std::deque<ActionNode> actions_;
  PftStats stats_;
  FilterStep scratch_;  // a refined belief's step, made again
};

// Restores the calling thread's OpenMP thread count on scope exit (the ICV is per thread).
class ThreadCount {
 public:
  explicit ThreadCount(int threads) : saved_(omp_get_max_threads()) {
    if (threads > 0) omp_set_num_threads(threads);
  }
  ~ThreadCount() { omp_set_num_threads(saved_); }
  ThreadCount(const ThreadCount&) = delete;
  ThreadCount& operator=(const ThreadCount&) = delete;

 private:
  int saved_;
};

void check_finite_vector(const Vector& v, const char* key, int dim) {
  detail::require(v.size() == dim, key,
                  fmt::format("has {} coordinates; the model's actions have {}", v.size(), dim));
  for (Eigen::Index k = 0; k < v.size(); ++k)
    detail::require(std::isfinite(v[k]), key, fmt::format("coordinate {} is {}; must be finite", k, v[k]));
}

}  // namespace

void PftParams::validate(int action_dim) const {
  using detail::require;
  require(iterations >= 0, "planner.iterations", fmt::format("is {}; must be >= 0 (0: the time limit alone)", iterations));
  require(std::isfinite(time_limit_s) && time_limit_s >= 0, "planner.time_limit_s",
          fmt::format("is {}; must be finite and >= 0 (0: no limit)", time_limit_s));
  require(iterations > 0 || time_limit_s > 0, "planner.iterations",
          "is 0 and planner.time_limit_s is 0: give an iteration count, a time limit or both");
  require(depth >= 1 && depth <= 100000, "planner.depth", fmt::format("is {}; must be in [1, 100000]", depth));
  require(discount > 0 && discount <= 1, "planner.discount", fmt::format("is {}; must be in (0, 1]", discount));
  require(std::isfinite(exploration) && exploration >= 0, "planner.exploration",
          fmt::format("is {}; must be finite and >= 0", exploration));
  require(std::isfinite(k_action) && k_action > 0, "planner.k_action", fmt::format("is {}; must be finite and > 0", k_action));
  require(alpha_action >= 0 && alpha_action < 1, "planner.alpha_action", fmt::format("is {}; must be in [0, 1)", alpha_action));
  require(std::isfinite(k_observation) && k_observation > 0, "planner.k_observation",
          fmt::format("is {}; must be finite and > 0", k_observation));
  require(alpha_observation >= 0 && alpha_observation < 1, "planner.alpha_observation",
          fmt::format("is {}; must be in [0, 1)", alpha_observation));
  require(particles >= 2, "planner.particles", fmt::format("is {}; must be >= 2", particles));
  require(subset >= 1 && subset <= particles, "planner.subset",
          fmt::format("is {}; must be in [1, planner.particles = {}]", subset, particles));
  require(bounds_cutoff > 0 && bounds_cutoff <= 100, "planner.bounds_cutoff",
          fmt::format("is {}; must be in (0, 100] (motion standard deviations)", bounds_cutoff));
  const bool box = action_low.size() > 0 || action_high.size() > 0;
  require(!(box && !actions.empty()), "planner.actions",
          "is given with planner.action_low / action_high: give a discrete set or a box, not both");
  if (!actions.empty()) {
    for (const auto& a : actions) check_finite_vector(a, "planner.actions", action_dim);
    return;
  }
  require(box, "planner.actions",
          "no action space: give planner.actions (a discrete set) or planner.action_low and planner.action_high (a box)");
  check_finite_vector(action_low, "planner.action_low", action_dim);
  check_finite_vector(action_high, "planner.action_high", action_dim);
  for (Eigen::Index k = 0; k < action_low.size(); ++k)
    require(action_low[k] <= action_high[k], "planner.action_high",
            fmt::format("coordinate {} is {}, below planner.action_low's {}", k, action_high[k], action_low[k]));
}

void check_pft_fits(const Problem& problem, const PftParams& p) {
  if (p.reward_mode != PftRewardMode::kBounds) return;
  detail::require(problem.reward.kind == RewardSpec::Kind::kEntropy, "planner.reward_mode",
                  fmt::format("'bounds' needs scenario.reward = \"entropy\" (the subset bounds are the entropy's); "
                              "the reward is '{}': use full or simplified",
                              problem.reward.name()));
  detail::require(problem.reward.precision == KernelPrecision::kDouble, "planner.reward_mode",
                  "'bounds' needs scenario.reward_precision = \"double\" (the float kernel's error exceeds the "
                  "intervals' rounding margin)");
  if (p.bounds == PftBounds::kLocal) {
    detail::require(local_bounds_apply(problem.transition), "planner.bounds",
                    "'local' needs an isotropic Gaussian transition (the cutoff is in its standard deviations); "
                    "this transition is not one: use planner.bounds = \"subset\"");
    return;
  }
  detail::require(problem.transition.max_log_pdf().has_value(), "planner.reward_mode",
                  "'bounds' with planner.bounds = \"subset\" needs a transition model with max_log_pdf() (the sup "
                  "of its density bounds the kernel)");
}

PftResult pft_search(const Problem& problem, const ParticleBelief& root, const PftParams& p, int threads,
                     const std::atomic<bool>* cancel) {
  const int dim = problem.prior.dim();
  p.validate(dim);
  check_pft_fits(problem, p);
  detail::require(root.dim() == dim, "planner",
                  fmt::format("the root belief has dimension {}; the problem's states have {}", root.dim(), dim));
  ParticleBelief start = root;
  if (root.size() != p.particles) {
    rng::Stream s = stream_of(p, Draw::kRoot, 0, 0);
    const std::vector<int> idx =
        low_variance_resample(std::span<const double>(root.weights().data(), static_cast<std::size_t>(root.size())),
                              p.particles, s);
    ParticleBelief::Particles x(p.particles, dim);
    for (int i = 0; i < p.particles; ++i) x.row(i) = root.particles().row(idx[static_cast<std::size_t>(i)]);
    start = ParticleBelief(std::move(x));
  }
  ThreadCount scope(threads);
  return Search(problem, p, std::move(start), cancel).run();
}

}  // namespace ploss
