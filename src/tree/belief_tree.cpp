#include "ploss/tree/belief_tree.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <limits>

#include <cmath>
#include <numeric>

#include "ploss/core/error.hpp"
#include "core/parallel.hpp"
#include "ploss/filter/resample.hpp"

namespace ploss {

void TreeParams::validate() const {
  detail::require(horizon >= 1, "tree.horizon", fmt::format("must be >= 1, got {}", horizon));
  detail::require(root_observations >= 1, "tree.root_observations",
                  fmt::format("must be >= 1, got {}", root_observations));
  detail::require(std::isfinite(dwindle) && dwindle > 0, "tree.dwindle",
                  fmt::format("must be finite and > 0, got {}", dwindle));
  detail::require(beliefs_per_observation >= 1, "tree.beliefs_per_observation",
                  fmt::format("must be >= 1, got {}", beliefs_per_observation));
}

int observations_at_depth(const TreeParams& p, int l) {
  detail::require(l >= 1, "observations_at_depth", "depth must be >= 1");
  if (l == 1) return p.root_observations;
  const double v = std::floor(p.root_observations / ((l - 1) * p.dwindle));
  if (!(v < static_cast<double>(std::numeric_limits<int>::max()))) return std::numeric_limits<int>::max();
  return v < 1 ? 1 : static_cast<int>(v);
}

long long beliefs_at_depth(const TreeParams& p, int l) {
  // Node indices are ints: a tree with more beliefs than that is refused, before any overflow.
  constexpr long long kLimit = std::numeric_limits<int>::max();
  long long count = 1;
  for (int k = 1; k <= l; ++k) {
    const long long fan = static_cast<long long>(observations_at_depth(p, k)) * p.beliefs_per_observation;
    detail::require(fan <= kLimit && count <= kLimit / fan, "tree",
                    fmt::format("more than {} beliefs at depth {}: reduce tree.root_observations, "
                                "tree.beliefs_per_observation or tree.horizon, or raise tree.dwindle", kLimit, k));
    count *= fan;
  }
  return count;
}

std::vector<int> BeliefTree::path(int leaf_index) const {
  detail::require(leaf_index >= 0 && leaf_index < leaf_count(), "BeliefTree::path", "leaf index out of range");
  std::vector<int> p(static_cast<std::size_t>(depth()));
  int node = leaf(leaf_index);
  for (int l = depth(); l >= 1; --l) {
    p[static_cast<std::size_t>(l - 1)] = node;
    node = nodes[static_cast<std::size_t>(node)].parent;
  }
  return p;
}

double BeliefTree::original_return(int leaf_index) const {
  double g = 0.0;
  for (int node : path(leaf_index)) g += nodes[static_cast<std::size_t>(node)].reward;
  return g;
}

std::vector<int> draw_without_replacement(int n, int k, rng::Stream& s) {
  detail::require(k >= 0 && k <= n, "draw_without_replacement",
                  fmt::format("cannot draw {} distinct items from {}", k, n));
  std::vector<int> perm(static_cast<std::size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  for (int t = 0; t < k; ++t) {
    const int j = t + static_cast<int>(s.below(static_cast<std::uint64_t>(n - t)));
    std::swap(perm[static_cast<std::size_t>(t)], perm[static_cast<std::size_t>(j)]);
  }
  perm.resize(static_cast<std::size_t>(k));
  return perm;
}

void draw_without_replacement_into(int n, int k, rng::Stream& s, std::vector<int>& out) {
  if (!(k >= 0 && k <= n))
    detail::require(false, "draw_without_replacement", fmt::format("cannot draw {} distinct items from {}", k, n));
  // perm is the identity on [0, perm.size()) between calls; only its first n entries are used.
  thread_local std::vector<int> perm;
  thread_local std::vector<int> swapped;  // j of swap t, to undo the swaps
  if (perm.size() < static_cast<std::size_t>(n)) {
    const std::size_t old = perm.size();
    perm.resize(static_cast<std::size_t>(n));
    std::iota(perm.begin() + static_cast<std::ptrdiff_t>(old), perm.end(), static_cast<int>(old));
  }
  swapped.resize(static_cast<std::size_t>(k));
  out.resize(static_cast<std::size_t>(k));
  for (int t = 0; t < k; ++t) {  // draw_without_replacement's swaps, in its order
    const int j = t + static_cast<int>(s.below(static_cast<std::uint64_t>(n - t)));
    std::swap(perm[static_cast<std::size_t>(t)], perm[static_cast<std::size_t>(j)]);
    swapped[static_cast<std::size_t>(t)] = j;
  }
  std::copy_n(perm.begin(), k, out.begin());
  for (int t = k - 1; t >= 0; --t)  // back to the identity
    std::swap(perm[static_cast<std::size_t>(t)], perm[static_cast<std::size_t>(swapped[static_cast<std::size_t>(t)])]);
}

namespace {

struct Generated {
  Vector state;  // x' that produced z
  Vector z;
  int index;
};

// The n_z observations of one parent belief (docs/METHOD.md, "The extended belief tree"):
// resample, draw without replacement, propagate with the action, observe.
std::vector<Generated> generate_observations(const Problem& problem, const ParticleBelief& b, const Vector& a, int k,
                                             rng::Stream& s) {
  const int n = b.size();
  const auto resampled = low_variance_resample(std::span<const double>(b.weights().data(), n), n, s);
  const auto chosen = draw_without_replacement(n, k, s);
  std::vector<Generated> out;
  out.reserve(static_cast<std::size_t>(k));
  for (int c : chosen) {
    const Vector x = b.particle(resampled[static_cast<std::size_t>(c)]);
    Vector xn = problem.transition.sample(x, a, s);
    Vector z = problem.observation.sample(xn, s);
    out.push_back({std::move(xn), std::move(z), c});
  }
  return out;
}

}  // namespace

std::vector<char> nodes_on_histories(const TreeParams& params, const std::vector<int>& leaves) {
  const auto at = [](long long v) { return static_cast<std::size_t>(v); };
  const int L = params.horizon;
  std::vector<long long> offset(at(L) + 2, 0);
  for (int l = 0; l <= L; ++l) offset[at(l) + 1] = offset[at(l)] + beliefs_at_depth(params, l);
  std::vector<char> mask(at(offset.back()), 0);
  const long long P = beliefs_at_depth(params, L);
  for (int leaf : leaves) {
    detail::require(leaf >= 0 && leaf < P, "nodes_on_histories", fmt::format("history {} is not in [0, {})", leaf, P));
    // Every belief of depth l has the same number of descendants at depth L, in one block.
    for (int l = 0; l <= L; ++l) mask[at(offset[at(l)] + leaf / (P / beliefs_at_depth(params, l)))] = 1;
  }
  return mask;
}

std::vector<BeliefTree> build_coupled_forest(const Problem& problem, const std::vector<Policy>& policy_list,
                                             const ParticleBelief& root, const TreeParams& params, std::uint64_t seed,
                                             const TreeLevelVisitor& visit, int threads,
                                             const std::vector<char>* only) {
  params.validate();
  problem.validate();
  const int L = params.horizon;
  detail::require(!policy_list.empty(), "build_coupled_forest", "needs at least one policy");
  const int K = static_cast<int>(policy_list.size());
  std::vector<const Policy*> policies;
  for (const auto& pol : policy_list) policies.push_back(&pol);
  for (int p = 0; p < K; ++p) {
    const Policy& pol = *policies[static_cast<std::size_t>(p)];
    detail::require(
        pol.action_dim() == root.dim(), "build_coupled_trees",
        fmt::format("policy '{}' has action dimension {}, the state has {}", pol.name(), pol.action_dim(), root.dim()));
    detail::require(pol.horizon() == 0 || pol.horizon() >= L, "build_coupled_trees",
                    fmt::format("policy '{}' has {} actions, the horizon is {}", pol.name(), pol.horizon(), L));
  }
  for (int l = 1; l <= L; ++l) {
    detail::require(observations_at_depth(params, l) <= root.size(), "build_coupled_trees",
                    fmt::format("n_z({}) = {} exceeds the {} particles it is drawn from without replacement", l,
                                observations_at_depth(params, l), root.size()));
  }
  long long total = 0;
  for (int l = 0; l <= L; ++l) total += beliefs_at_depth(params, l);
  detail::require(total <= std::numeric_limits<int>::max(), "tree", "more beliefs in the tree than node indices");
  std::vector<BeliefTree> trees(static_cast<std::size_t>(K));
  for (auto& t : trees) {
    t.level_offset.assign(1, 0);
    for (int l = 0; l <= L; ++l)
      t.level_offset.push_back(t.level_offset.back() + static_cast<int>(beliefs_at_depth(params, l)));
    t.nodes.resize(static_cast<std::size_t>(t.level_offset.back()));
  }
  // The filter steps of the level just built, per tree: their posteriors are the next level's parents.
  //
  // Memory: these steps are what a build holds (N particles in the input set and in the
  // posterior, N weights each, N log-likelihoods: 7 N doubles per belief at d = 2). Where every parent
  // has one child (fan = 1: every depth >= 2 of the paper's trees) the child's step is computed in place
  // over its parent's: particle_filter_step_into reads the input belief b = step.posterior before it
  // writes the step and reuses its storage, so these levels hold one set of steps and allocate nothing.
  // Otherwise the children go to a new vector and each parent's step is released as soon as its children
  // are made. Either way the same computation as particle_filter_step, the same bits.
  std::vector<std::vector<FilterStep>> steps(static_cast<std::size_t>(K));
  const bool splits = problem.reward.splits();

  for (int l = 0; l < L; ++l) {
    const int nz = observations_at_depth(params, l + 1);
    const int nb = params.beliefs_per_observation;
    const int fan = nz * nb;
    const int parents = static_cast<int>(beliefs_at_depth(params, l));
    const bool in_place = l > 0 && fan == 1;
    for (int p = 0; p < K; ++p) {
      std::vector<FilterStep>& cur = steps[static_cast<std::size_t>(p)];  // the parents' steps (l > 0)
      std::vector<FilterStep> fresh;
      if (!in_place) fresh.resize(static_cast<std::size_t>(parents) * fan);
      std::vector<FilterStep>& out = in_place ? cur : fresh;
      BeliefTree& tree = trees[static_cast<std::size_t>(p)];
      const Policy& pol = *policies[static_cast<std::size_t>(p)];
      const std::uint64_t tree_key = l == 0 ? 2 : static_cast<std::uint64_t>(p);
      detail::parallel_for(parents, threads, [&](long long qq) {
        const int q = static_cast<int>(qq);
        const int parent = tree.level_offset[static_cast<std::size_t>(l)] + q;
        FilterStep* parent_step = l == 0 ? nullptr : &cur[static_cast<std::size_t>(q)];
        if (only && !(*only)[static_cast<std::size_t>(parent)]) {  // not on a wanted history
          if (parent_step) *parent_step = FilterStep{};  // (already empty: its parent was not built either)
          return;
        }
        const ParticleBelief& b = l == 0 ? root : parent_step->posterior;
        const Vector a = pol.action(b, l);
        rng::Stream gs(seed, rng::Purpose::kTreeDraw,
                       {tree_key, static_cast<std::uint64_t>(l), static_cast<std::uint64_t>(l == 0 ? 0 : parent)});
        const auto obs = generate_observations(problem, b, a, nz, gs);
        for (int o = 0; o < nz; ++o) {
          for (int r = 0; r < nb; ++r) {
            const int pos = q * fan + o * nb + r;
            const int node = tree.level_offset[static_cast<std::size_t>(l + 1)] + pos;
            FilterStep& st = out[static_cast<std::size_t>(pos)];  // in place: st is *parent_step, b its posterior
            if (only && !(*only)[static_cast<std::size_t>(node)]) {
              st = FilterStep{};  // empty, as the visitor's contract says
              continue;
            }
            rng::Stream fs(
                seed, rng::Purpose::kTransition,
                {static_cast<std::uint64_t>(p), static_cast<std::uint64_t>(l + 1), static_cast<std::uint64_t>(node)});
            const auto& g = obs[static_cast<std::size_t>(o)];
            particle_filter_step_into(st, b, a, g.z, problem.transition, problem.observation, fs, problem.filter);
            TreeNode& tn = tree.nodes[static_cast<std::size_t>(node)];
            tn.parent = parent;
            tn.depth = l + 1;
            tn.observation_index = o;
            tn.posterior_index = r;
            tn.action = a;
            tn.observation = g.z;
            tn.generating_state = g.state;
            tn.generating_index = g.index;
            tn.report = st.report;
            if (splits) tn.state_reward = problem.reward.state_part(st, problem.transition);  // O(N)
          }
        }
        if (!in_place && parent_step) *parent_step = FilterStep{};  // its children are made: release it
      });
      if (!in_place) cur = std::move(fresh);
    }
    if (visit) {
      TreeLevel level;
      level.depth = l + 1;
      level.steps.resize(static_cast<std::size_t>(K));
      level.offset.resize(static_cast<std::size_t>(K));
      level.trees.resize(static_cast<std::size_t>(K));
      for (int p = 0; p < K; ++p) {
        level.steps[static_cast<std::size_t>(p)] = &steps[static_cast<std::size_t>(p)];
        level.offset[static_cast<std::size_t>(p)] =
            trees[static_cast<std::size_t>(p)].level_offset[static_cast<std::size_t>(l + 1)];
        level.trees[static_cast<std::size_t>(p)] = &trees[static_cast<std::size_t>(p)];
      }
      visit(level);
    }
  }
  steps.clear();  // the last level's steps: nothing reads them after the visitor
  return trees;
}

void check_tree_shape(const BeliefTree& tree, const TreeParams& params, int action_dim, int obs_dim, int state_dim,
                      int particles, const std::string& what) {
  auto fail = [&](const std::string& why) { throw Error(fmt::format("{}: {}", what, why)); };
  const int L = params.horizon;
  std::vector<int> offset{0};
  for (int l = 0; l <= L; ++l) offset.push_back(offset.back() + static_cast<int>(beliefs_at_depth(params, l)));
  if (tree.level_offset != offset) fail("the tree's level offsets differ from its parameters' shape");
  if (tree.nodes.size() != static_cast<std::size_t>(offset.back()))
    fail(fmt::format("the tree has {} nodes, its shape has {}", tree.nodes.size(), offset.back()));
  const auto dims_are = [](const TreeNode& nd, int a, int z, int x) {
    return nd.action.size() == a && nd.observation.size() == z && nd.generating_state.size() == x;
  };
  const TreeNode& root = tree.nodes.front();
  if (root.parent != -1 || root.depth != 0 || root.generating_index != -1 || !dims_are(root, 0, 0, 0))
    fail("the root node is malformed");
  for (int l = 1; l <= L; ++l) {
    const int nb = params.beliefs_per_observation;
    const int fan = observations_at_depth(params, l) * nb;
    for (int node = offset[static_cast<std::size_t>(l)]; node < offset[static_cast<std::size_t>(l) + 1]; ++node) {
      const TreeNode& nd = tree.nodes[static_cast<std::size_t>(node)];
      const int pos = node - offset[static_cast<std::size_t>(l)];
      if (nd.depth != l || nd.parent != offset[static_cast<std::size_t>(l) - 1] + pos / fan ||
          nd.observation_index != (pos % fan) / nb || nd.posterior_index != pos % nb)
        fail(fmt::format("node {} is not where the tree's shape puts it", node));
      if (!dims_are(nd, action_dim, obs_dim, state_dim))
        fail(fmt::format("node {} has vectors of the wrong dimension", node));
      if (nd.generating_index < 0 || nd.generating_index >= particles || nd.report.variance_floor_hits < 0 ||
          nd.report.variance_floor_hits > particles)
        fail(fmt::format("node {} has an index out of range", node));
    }
  }
}

std::array<BeliefTree, 2> build_coupled_trees(const Problem& problem, const Policy& pi, const Policy& pi_prime,
                                              const ParticleBelief& root, const TreeParams& params, std::uint64_t seed,
                                              const TreeLevelVisitor& visit, int threads) {
  auto forest = build_coupled_forest(problem, {pi, pi_prime}, root, params, seed, visit, threads);
  return {std::move(forest[0]), std::move(forest[1])};
}

}  // namespace ploss
