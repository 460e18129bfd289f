// Local (cutoff) bounds on the particle entropy (bounds/entropy_local.hpp; docs/DECISIONS.md,
// "planner.kind = pft").
#include "ploss/bounds/entropy_local.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <utility>
#include <vector>

#include "core/parallel.hpp"
#include "ploss/core/types.hpp"
#include "ploss/reward/particle_entropy.hpp"

namespace ploss::detail {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kParallelTerms = 1 << 16;  // the kernel's own threshold for threads
constexpr int kShells = 2;                  // tail shells beyond r sigma, each kShellWidth sigma wide
constexpr double kShellWidth = 0.5;
constexpr int kLanes = 8;  // the scan's partial sums (one AVX-512 vector of doubles)

// ln(e^a + e^b), exact for -inf arguments.
double log_add(double a, double b) {
  const double m = a > b ? a : b;
  if (m == -kInf) return -kInf;
  const double lo = a > b ? b : a;
  return m + std::log1p(std::exp(lo - m));
}

// The column of X with the largest spread other than `skip` (the first on ties).
int widest_column(const Eigen::MatrixXd& X, int skip) {
  int best = -1;
  double best_v = -1;
  for (Eigen::Index k = 0; k < X.cols(); ++k) {
    if (k == skip) continue;
    const double v = X.col(k).maxCoeff() - X.col(k).minCoeff();
    if (v > best_v) {
      best_v = v;
      best = static_cast<int>(k);
    }
  }
  return best;
}

// One block of propagated particles: positions [p0, p1) of their order, its bounding box, its
// window (`count` positions of the ordered means, from `first` in `gathered`), and the weight
// outside the window by shell: w_shell[k] holds means farther than rho_k = (r + k kShellWidth)
// sigma from the box and not farther than rho_{k+1} (k = kShells: every mean beyond rho_K).
struct Block {
  int p0 = 0, p1 = 0;
  double lo[kMaxDim] = {}, hi[kMaxDim] = {};
  long long first = 0;
  int count = 0;
  double w_shell[kShells + 1] = {};
};

// Cells of width h along one coordinate from o: cell(v) = floor((v - o) / h) clamped to [0, n),
// nondecreasing in v (IEEE subtraction and multiplication by a positive constant are monotone).
struct Grid {
  double o = 0, inv_h = 0;
  int n = 1;
  Grid(double lo, double hi, double h, int max_cells) : o(lo) {
    const double extent = hi - lo;
    if (!(extent > 0) || !(h < kInf)) return;
    h = std::max(h, extent / max_cells);
    inv_h = 1.0 / h;
    n = static_cast<int>(std::min<double>(max_cells, std::floor(extent * inv_h) + 1));
  }
  int cell(double v) const {
    const double t = (v - o) * inv_h;
    if (!(t > 0)) return 0;  // also -inf and n == 1
    return t >= n ? n - 1 : static_cast<int>(t);
  }
};

// The calling thread's grow-only scratch (the search calls the bounds from one thread).
struct Workspace {
  std::vector<int> pj, gathered, tmp, start, fill, sorted, mean_start, fpos, fstart;
  std::vector<double> fbefore, fm, fw, fe2;
  std::vector<std::pair<int, int>> strips;  // each strip's blocks [first, last)
  std::vector<double> ws, lws, before;
  std::vector<Block> blocks;
  Eigen::MatrixXd ms, xs;
  Eigen::VectorXd ln_low, ln_up;
};
Workspace& workspace() {
  thread_local Workspace w;
  return w;
}

// idx[from, to) ordered by g.cell(key(i)), stably (a counting sort: a function of the values
// alone); ws.start[c] is then the position of cell c's first (ws.start[g.n] = to).
template <class F>
void sort_by_cell(Workspace& ws, std::vector<int>& idx, int from, int to, const Grid& g, F&& key) {
  ws.start.assign(static_cast<std::size_t>(g.n) + 1, 0);
  ws.tmp.resize(static_cast<std::size_t>(to - from));
  for (int p = from; p < to; ++p) {
    const int c = g.cell(key(idx[static_cast<std::size_t>(p)]));
    ws.tmp[static_cast<std::size_t>(p - from)] = c;
    ++ws.start[static_cast<std::size_t>(c) + 1];
  }
  ws.start[0] = from;
  for (int c = 0; c < g.n; ++c) ws.start[static_cast<std::size_t>(c) + 1] += ws.start[static_cast<std::size_t>(c)];
  ws.fill.assign(ws.start.begin(), ws.start.end() - 1);
  ws.sorted.resize(static_cast<std::size_t>(to - from));
  for (int p = from; p < to; ++p) {
    const auto c = static_cast<std::size_t>(ws.tmp[static_cast<std::size_t>(p - from)]);
    ws.sorted[static_cast<std::size_t>(ws.fill[c]++ - from)] = idx[static_cast<std::size_t>(p)];
  }
  std::copy(ws.sorted.begin(), ws.sorted.end(), idx.begin() + from);
}
}  // namespace

LocalEntropyBounds local_entropy_bounds(const FilterStep& step, const Eigen::MatrixXd& means, double s2,
                                        double cutoff, double max_cost) {
  constexpr const char* kWhere = "entropy_local_bounds";
  const int N = step.prior.size(), d = step.prior.dim();
  require(N >= 1, kWhere, "the step has no prior particles");
  require(step.posterior.size() == N && step.log_likelihood.size() == N && step.posterior.dim() == d, kWhere,
          fmt::format("the step's sizes differ: {} prior, {} posterior particles, {} log-likelihoods", N,
                      step.posterior.size(), step.log_likelihood.size()));
  require(means.rows() == N && means.cols() == d, kWhere,
          fmt::format("means are {} x {}; the step's particles are {} x {}", means.rows(), means.cols(), N, d));
  require(d >= 1 && d <= kMaxDim, kWhere, fmt::format("dimension {} is out of range [1, {}]", d, kMaxDim));
  require(std::isfinite(s2) && s2 > 0, kWhere, fmt::format("the motion variance is {}; must be finite and > 0", s2));
  require(cutoff > 0, kWhere, fmt::format("the cutoff is {}; must be > 0 (+inf: no cutoff)", cutoff));
  LocalEntropyBounds out;
  const Eigen::MatrixXd& X = step.posterior.particles();
  if (!means.allFinite() || !X.allFinite()) return out;  // no order to search: the caller computes H
  Workspace& ws = workspace();
  const auto n = static_cast<std::size_t>(N);

  const double sigma = std::sqrt(s2);
  double rho[kShells + 1];  // the shells' inner radii (r + k kShellWidth) sigma; inf with no cutoff
  for (int k = 0; k <= kShells; ++k) rho[k] = (cutoff + k * kShellWidth) * sigma;
  const double half = rho[0];
  // The spread alone: means spread evenly over their ranges would put prod_c min(1, 2 r sigma /
  // range_c) of the N^2 terms in the windows (which are wider); costing more than max_cost so,
  // nothing is built.
  double share = 1;
  for (int c = 0; c < d; ++c) {
    const double range = means.col(c).maxCoeff() - means.col(c).minCoeff();
    if (range > 0) share *= std::min(1.0, 2 * half / range);
  }
  if (local_bounds_cost(static_cast<long long>(share * N * static_cast<double>(N)), N) > max_cost) return out;
  const int c1 = widest_column(means, -1);
  const int c2 = d > 1 ? widest_column(X, c1) : -1;

  // The means by cells of kShellWidth sigma along c1 (at most 2N cells), their weights and log
  // weights in that order; mean_start[c]: the first of cell c.
  const Grid g1(means.col(c1).minCoeff(), means.col(c1).maxCoeff(), kShellWidth * sigma, 2 * N);
  ws.pj.resize(n);
  std::iota(ws.pj.begin(), ws.pj.end(), 0);
  sort_by_cell(ws, ws.pj, 0, N, g1, [&](int i) { return means(i, c1); });
  ws.mean_start = ws.start;
  const int* mean_start = ws.mean_start.data();
  const Eigen::VectorXd& w = step.prior.weights();
  ws.ms.resize(N, d);
  ws.ws.resize(n);
  ws.lws.resize(n);
  for (int p = 0; p < N; ++p) {
    const int i = ws.pj[static_cast<std::size_t>(p)];
    for (int c = 0; c < d; ++c) ws.ms(p, c) = means(i, c);
    ws.ws[static_cast<std::size_t>(p)] = w[i];
  }
  log_weights_into(Eigen::Map<const Eigen::VectorXd>(ws.ws.data(), N), ws.lws.data());
  const Eigen::MatrixXd& ms = ws.ms;
  const double* wt = ws.ws.data();
  ws.before.assign(n + 1, 0.0);  // before[p]: the weight of the sorted means [0, p)
  for (int p = 0; p < N; ++p) ws.before[static_cast<std::size_t>(p) + 1] = ws.before[static_cast<std::size_t>(p)] + wt[p];
  const double* before = ws.before.data();
  // The weight of [from, to), at least: the differences of the running sums, plus their rounding
  // (each running sum is within N eps of its value); exactly 0 for an empty range.
  const double sum_slack = 2.0 * (N + 1) * kEps * before[N];
  const auto weight_of = [&](int from, int to) {
    return to > from ? std::max(0.0, before[to] - before[from]) + sum_slack : 0.0;
  };

  // The propagated particles by the same cells along c1, cut into strips of about sqrt(N B)
  // particles, each ordered by cells along cc (about two particles a cell), cut into blocks.
  const int cc = c2 >= 0 ? c2 : c1;  // the blocks' second coordinate (c1 itself in 1-D)
  std::iota(ws.pj.begin(), ws.pj.end(), 0);
  sort_by_cell(ws, ws.pj, 0, N, g1, [&](int j) { return X(j, c1); });
  const int n_blocks = (N + kLocalBlock - 1) / kLocalBlock;
  const int n_strips = std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(n_blocks)))));
  const int strip_len = (n_blocks + n_strips - 1) / n_strips * kLocalBlock;
  ws.blocks.clear();
  ws.strips.clear();
  for (int s0 = 0; s0 < N; s0 += strip_len) {
    const int s1 = std::min(N, s0 + strip_len);
    double lo2 = kInf, hi2 = -kInf;
    for (int p = s0; p < s1; ++p) {
      lo2 = std::min(lo2, X(ws.pj[static_cast<std::size_t>(p)], cc));
      hi2 = std::max(hi2, X(ws.pj[static_cast<std::size_t>(p)], cc));
    }
    sort_by_cell(ws, ws.pj, s0, s1, Grid(lo2, hi2, 0.0, std::max(1, (s1 - s0) / 2)), [&](int j) { return X(j, cc); });
    ws.strips.push_back({static_cast<int>(ws.blocks.size()), 0});
    for (int p0 = s0; p0 < s1; p0 += kLocalBlock) {
      Block b;
      b.p0 = p0;
      b.p1 = std::min(s1, p0 + kLocalBlock);
      ws.blocks.push_back(b);
    }
    ws.strips.back().second = static_cast<int>(ws.blocks.size());
  }
  ws.xs.resize(N, d);
  for (int p = 0; p < N; ++p)
    for (int c = 0; c < d; ++c) ws.xs(p, c) = X(ws.pj[static_cast<std::size_t>(p)], c);
  const Eigen::MatrixXd& xs = ws.xs;
  for (Block& b : ws.blocks) {
    for (int c = 0; c < d; ++c) {
      b.lo[c] = kInf;
      b.hi[c] = -kInf;
      for (int p = b.p0; p < b.p1; ++p) {
        b.lo[c] = std::min(b.lo[c], xs(p, c));
        b.hi[c] = std::max(b.hi[c], xs(p, c));
      }
    }
  }

  // Each block's window: the means in its bounding box widened by r sigma; the others binned by
  // shell. Per strip, F = the means whose c1 cells can lie within rho_K of the strip's c1 range
  // (the rest are beyond rho_K from each of its blocks), ordered by cells along cc; per block, the
  // run of F whose cc cells can lie within rho_K of its box (the rest of F is beyond rho_K), each
  // mean of the run tested in every coordinate. A cell below cell(lo - rho) holds values below
  // lo - rho, one above cell(hi + rho) values above hi + rho (cell is nondecreasing).
  constexpr int K = kShells;
  double rho2[K + 1];
  for (int k = 0; k <= K; ++k) rho2[k] = rho[k] * rho[k];
  const Grid g2(ms.col(cc).minCoeff(), ms.col(cc).maxCoeff(), kShellWidth * sigma, 2 * N);
  const double* m0 = ms.data();
  const auto ld = static_cast<std::ptrdiff_t>(N);
  ws.gathered.clear();
  for (const auto& [b0, b1] : ws.strips) {
    double slo = kInf, shi = -kInf;
    for (int k = b0; k < b1; ++k) {
      slo = std::min(slo, ws.blocks[static_cast<std::size_t>(k)].lo[c1]);
      shi = std::max(shi, ws.blocks[static_cast<std::size_t>(k)].hi[c1]);
    }
    const int L = mean_start[g1.cell(slo - rho[K])], R = mean_start[g1.cell(shi + rho[K]) + 1];
    const double w_far = weight_of(0, L) + weight_of(R, N);
    const int nf = R - L;
    ws.fpos.resize(static_cast<std::size_t>(nf));
    std::iota(ws.fpos.begin(), ws.fpos.end(), L);
    sort_by_cell(ws, ws.fpos, 0, nf, g2, [&](int p) { return ms(p, cc); });
    ws.fstart = ws.start;
    ws.fbefore.assign(static_cast<std::size_t>(nf) + 1, 0.0);  // running weights of F, as `before`
    for (int q = 0; q < nf; ++q)
      ws.fbefore[static_cast<std::size_t>(q) + 1] = ws.fbefore[static_cast<std::size_t>(q)] + wt[ws.fpos[static_cast<std::size_t>(q)]];
    const double f_slack = 2.0 * (nf + 1) * kEps * ws.fbefore[static_cast<std::size_t>(nf)];
    // F's means and weights in F's order, contiguous (the runs below are scanned in SIMD lanes),
    // padded to a multiple of kLanes with weight 0 at +inf.
    const int nf_pad = (nf + kLanes - 1) / kLanes * kLanes;
    ws.fm.resize(static_cast<std::size_t>(nf_pad) * static_cast<std::size_t>(d));
    ws.fw.resize(static_cast<std::size_t>(nf_pad));
    ws.fe2.resize(static_cast<std::size_t>(nf_pad));
    for (int q = 0; q < nf_pad; ++q) {
      const int p = q < nf ? ws.fpos[static_cast<std::size_t>(q)] : -1;
      for (int c = 0; c < d; ++c) ws.fm[static_cast<std::size_t>(c) * nf_pad + q] = p >= 0 ? m0[c * ld + p] : kInf;
      ws.fw[static_cast<std::size_t>(q)] = p >= 0 ? wt[p] : 0.0;
    }
    const auto f_weight = [&](int from, int to) {
      return to > from ? std::max(0.0, ws.fbefore[static_cast<std::size_t>(to)] - ws.fbefore[static_cast<std::size_t>(from)]) + f_slack
                       : 0.0;
    };
    for (int k = b0; k < b1; ++k) {
      Block& b = ws.blocks[static_cast<std::size_t>(k)];
      const int a = ws.fstart[static_cast<std::size_t>(g2.cell(b.lo[cc] - rho[K]))];
      const int e = ws.fstart[static_cast<std::size_t>(g2.cell(b.hi[cc] + rho[K])) + 1];
      b.w_shell[K] = w_far + f_weight(0, a) + f_weight(e, nf);
      b.first = static_cast<long long>(ws.gathered.size());
      ws.gathered.resize(ws.gathered.size() + static_cast<std::size_t>(e - a));
      int* gathered = ws.gathered.data();
      long long at = b.first;
      // beyond[s]: the run's weight farther than rho_s from the box, in kLanes partial sums (a
      // fixed order: the same bits on every machine with these lanes), without branches.
      double lanes[K + 1][kLanes] = {};
      const int a0 = a / kLanes * kLanes;  // whole vectors: the ones outside [a, e) are masked out
      for (int q0 = a0; q0 < e; q0 += kLanes) {
        double e2[kLanes] = {};  // the squared distance to the box: every particle of the block is farther
        for (int c = 0; c < d; ++c) {
          const double* col = ws.fm.data() + static_cast<std::size_t>(c) * nf_pad + q0;
          for (int l = 0; l < kLanes; ++l) {
            const double g = std::max(0.0, std::max(b.lo[c] - col[l], col[l] - b.hi[c]));
            e2[l] += g * g;
          }
        }
        for (int l = 0; l < kLanes; ++l) {
          const int q = q0 + l;
          const double wq = q >= a && q < e ? ws.fw[static_cast<std::size_t>(q)] : 0.0;
          ws.fe2[static_cast<std::size_t>(q)] = e2[l];
          for (int s2i = 0; s2i <= K; ++s2i) lanes[s2i][l] += e2[l] > rho2[s2i] ? wq : 0.0;
        }
      }
      double beyond[K + 1] = {};
      for (int s2i = 0; s2i <= K; ++s2i)
        for (int l = 0; l < kLanes; ++l) beyond[s2i] += lanes[s2i][l];
      for (int q = a; q < e; ++q) {  // the window, in F's order, without branches
        gathered[at] = ws.fpos[static_cast<std::size_t>(q)];
        at += static_cast<int>(!(ws.fe2[static_cast<std::size_t>(q)] > rho2[0]));
      }
      // Shell s's weight: beyond[s] - beyond[s + 1], at least (with its rounding).
      for (int s = 0; s <= K; ++s) {
        const double next = s < K ? beyond[s + 1] : 0.0;
        if (beyond[s] > 0) b.w_shell[s] += std::max(0.0, beyond[s] - next) + 4 * (e - a) * kEps * beyond[s];
      }
      b.count = static_cast<int>(at - b.first);
      ws.gathered.resize(static_cast<std::size_t>(at));
      out.kernel_terms += static_cast<long long>(b.count) * (b.p1 - b.p0);
    }
  }
  if (local_bounds_cost(out.kernel_terms, N) > max_cost) return out;

  // Per block: the window's kernel sums (lower bounds on ln S_j), then the shells' tail (upper).
  const double ln_k0 = -0.5 * d * (kLog2Pi + std::log(s2));  // ln (2 pi s2)^(-d/2)
  ws.ln_low.resize(N);
  ws.ln_up.resize(N);
  const auto run_block = [&](long long bk) {
    const Block& b = ws.blocks[static_cast<std::size_t>(bk)];
    const int n_out = b.p1 - b.p0;
    thread_local std::vector<double> wm, wl, sums;  // grow-only: the window's means (column-major), log weights
    const auto cnt = static_cast<std::size_t>(b.count);
    double* m_buf = grow(wm, std::max<std::size_t>(1, cnt * static_cast<std::size_t>(d)));
    double* l_buf = grow(wl, std::max<std::size_t>(1, cnt));
    double* out_buf = grow(sums, static_cast<std::size_t>(n_out));
    for (int q = 0; q < b.count; ++q) {
      const int p = ws.gathered[static_cast<std::size_t>(b.first + q)];
      for (int c = 0; c < d; ++c) m_buf[static_cast<std::size_t>(c) * cnt + static_cast<std::size_t>(q)] = ms(p, c);
      l_buf[q] = ws.lws[static_cast<std::size_t>(p)];
    }
    if (b.count > 0) {
      isotropic_kernel_log_sums(KernelView{m_buf, b.count, l_buf, b.count, d, xs.data() + b.p0, xs.rows(), n_out, s2,
                                           out_buf},
                                KernelPrecision::kDouble);
    } else {
      std::fill(out_buf, out_buf + n_out, -kInf);
    }
    double scale = rho[kShells];  // the rounding of the box's faces and the shells' radii, as a distance
    for (int c = 0; c < d; ++c) scale += std::fabs(b.lo[c]) + std::fabs(b.hi[c]);
    const double slack = 8 * kEps * scale;
    // ln T = ln sum_k W_k k0 e^{-rho_k^2 / (2 s2)} over the shells (their radii less the rounding).
    double tail = -kInf;
    for (int k = 0; k <= kShells; ++k) {
      if (!(b.w_shell[k] > 0)) continue;
      const double dist = std::max(0.0, rho[k] - slack);
      tail = log_add(tail, std::log(b.w_shell[k]) - 0.5 * dist * dist / s2);
    }
    const double r0 = std::max(0.0, half - slack);
    for (int q = 0; q < n_out; ++q) {
      const int j = ws.pj[static_cast<std::size_t>(b.p0 + q)];
      ws.ln_low[j] = out_buf[q];
      if (tail == -kInf) {
        ws.ln_up[j] = out_buf[q];
        continue;
      }
      double m = kInf;  // x'_j's distance to the nearest face of the block's box
      for (int c = 0; c < d; ++c) m = std::min({m, xs(b.p0 + q, c) - b.lo[c], b.hi[c] - xs(b.p0 + q, c)});
      m = std::max(0.0, m);
      // Every mean of shell k is farther than rho_k + m: (rho_k + m)^2 >= rho_k^2 + 2 r0 m + m^2;
      // then ln(S + T) <= ln S + T / S (ln(1 + x) <= x): one exponential where T << S.
      const double ln_t = ln_k0 + tail - (2 * r0 * m + m * m) / (2 * s2), x = ln_t - out_buf[q];
      ws.ln_up[j] = x < -2 ? out_buf[q] + std::exp(x) : log_add(out_buf[q], ln_t);
    }
  };
  const bool parallel = static_cast<double>(out.kernel_terms) >= kParallelTerms && omp_get_level() == 0 &&
                        omp_get_max_threads() > 1;
  if (parallel) {
    parallel_for(static_cast<long long>(ws.blocks.size()), 0, run_block);
  } else {
    for (long long k = 0; k < static_cast<long long>(ws.blocks.size()); ++k) run_block(k);
  }
  out.bounds = entropy_from_log_sum_bounds(step, ws.ln_low, ws.ln_up);
  out.evaluated = true;
  return out;
}

}  // namespace ploss::detail
