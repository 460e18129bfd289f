// The single-precision kernel's error on H, on scenario 1's beliefs (docs/PERFORMANCE.md).
//   ./build/default/bench/ploss_entropy_precision [histories]      error table
//   ./build/default/bench/ploss_entropy_precision --dump FILE        one N = 1500 step as CSV,
//                                                                    for bench/entropy_numpy.py
//   ./build/default/bench/ploss_entropy_precision --check            every compiled SIMD target
//       against the scalar reference kernel, particles far from every mean included (the
//       kernel's two-pass fallback); exit status 1 on a mismatch
// For each history (pi and pi', a simulated true state path and its observations), the N = 1500
// filter runs along the 12 steps, and so do filters with n = 175 and n = 25 particles from the
// simplified root; at every step H is evaluated with KernelPrecision::kDouble and kFloat.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <type_traits>
#include <fstream>
#include <string>
#include <vector>

#include <hwy/targets.h>

#include <ploss/ploss.hpp>

#include "reward/kernel_hooks.hpp"  // the reference kernel, the probe, exp_nonpositive (not installed)

namespace {
using namespace ploss;

struct Stats {
  long long steps = 0;
  double max_abs = 0, sum_abs = 0, sum_h = 0, max_return = 0;
  void add(double h64, double h32) {
    const double e = std::fabs(h32 - h64);
    ++steps;
    sum_abs += e;
    if (e > max_abs) max_abs = e;
    sum_h += std::fabs(h64);
  }
};

int dump(const char* path) {
  const Scenario sc = beacon_scenario1();
  const Problem& pr = sc.problem;
  rng::Stream ps(1, rng::Purpose::kPrior);
  const auto b = ParticleBelief::sample(pr.prior, 1500, ps);
  Vector a(2), z(2);
  a << 1, 0;
  z << 1.5, 0.5;
  rng::Stream s(1, rng::Purpose::kTransition);
  const FilterStep st = particle_filter_step(b, a, z, pr.transition, pr.observation, s, pr.filter);
  std::ofstream out(path);
  out.precision(17);
  // Line 1: s2, a0, a1, log_evidence, H (double kernel); then one row per particle.
  out << "s2,a0,a1,log_evidence,H\n"
      << *pr.transition.isotropic_variance() << ',' << a[0] << ',' << a[1] << ',' << st.log_evidence << ','
      << particle_entropy(st, pr.transition) << '\n';
  out << "x0,x1,w,y0,y1,wp,loglik\n";
  for (int i = 0; i < st.prior.size(); ++i)
    out << st.prior.particles()(i, 0) << ',' << st.prior.particles()(i, 1) << ',' << st.prior.weight(i) << ','
        << st.posterior.particles()(i, 0) << ',' << st.posterior.particles()(i, 1) << ',' << st.posterior.weight(i)
        << ',' << st.log_likelihood[i] << '\n';
  std::printf("wrote %s (N = 1500, H = %.17g, kernel target %s)\n", path, particle_entropy(st, pr.transition),
              detail::kernel_simd_target());
  return out ? 0 : 1;
}

// Each SIMD target this CPU supports against the scalar std::exp kernel, relative 1e-12 on every
// out_j; the FMA targets (AVX2, AVX-512) must agree bit for bit.
int check() {
  rng::Stream s(5, rng::Purpose::kTest);
  int failures = 0;
  for (int n : {1, 7, 25, 300, 1500})
    for (int d : {1, 2, 3, 5}) {
      Eigen::MatrixXd means(n, d), next(n, d);
      Eigen::VectorXd w(n);
      for (int i = 0; i < n; ++i) {
        for (int k = 0; k < d; ++k) {
          means(i, k) = s.uniform();
          // Every 5th particle 20 or 40 away, every 7th 100 away: one-pass sums underflow there.
          next(i, k) = s.uniform() + (i % 5 == 0 ? 20.0 * (i % 3) : 0.0) + (i % 7 == 0 ? 100.0 : 0.0);
        }
        w[i] = (s.uniform() < 0.1 && i > 0) ? 0.0 : s.uniform();
      }
      w /= w.sum();
      const Eigen::VectorXd lw = w.array().log().matrix();
      Eigen::VectorXd ref, out, fma_bits;
      detail::isotropic_kernel_log_sums_reference(means, lw, next, 0.1, ref);
      for (std::int64_t t : hwy::SupportedAndGeneratedTargets()) {
        hwy::SetSupportedTargetsForTest(t);
        detail::isotropic_kernel_log_sums(means, lw, next, 0.1, out);
        double worst = 0;
        for (int j = 0; j < n; ++j) worst = std::max(worst, std::fabs(out[j] - ref[j]) / std::fabs(ref[j]));
        const bool fma = t == HWY_AVX2 || t == HWY_AVX3 || t == HWY_AVX3_DL;
        bool same = true;
        if (fma && fma_bits.size() == 0) fma_bits = out;
        else if (fma) same = fma_bits == out;
        const bool ok = worst <= 1e-12 && same;
        failures += !ok;
        std::printf("%s n=%4d d=%d target=%-6s max rel error %.2e%s\n", ok ? "ok  " : "FAIL", n, d,
                    hwy::TargetName(t), worst, fma ? (same ? " (FMA bits equal)" : " (FMA bits DIFFER)") : "");
      }
      hwy::SetSupportedTargetsForTest(0);
    }
  // The kernel's exponential against std::exp: at most 1 ulp on [-708, 0] (double) and
  // [-87, 0] (float), 0 below and at -inf.
  std::vector<double> x(1 << 20), y(x.size());
  std::vector<float> xf(x.size()), yf(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double u = s.uniform();
    x[i] = i % 3 == 0 ? -u : (i % 3 == 1 ? -30 * u : -708 * u);
    xf[i] = static_cast<float>(x[i] / 8.2);
  }
  x[0] = 0.0;
  x[1] = -708.0;
  x[2] = -std::numeric_limits<double>::infinity();
  x[3] = -709.0;
  xf[2] = -std::numeric_limits<float>::infinity();
  auto ulps = [](auto a, auto b) {
    using U = std::conditional_t<sizeof(a) == 8, std::int64_t, std::int32_t>;
    U ia, ib;
    std::memcpy(&ia, &a, sizeof a);
    std::memcpy(&ib, &b, sizeof b);
    return std::llabs(static_cast<long long>(ia) - static_cast<long long>(ib));
  };
  for (std::int64_t t : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(t);
    detail::exp_nonpositive(x.data(), y.data(), static_cast<int>(x.size()));
    detail::exp_nonpositive(xf.data(), yf.data(), static_cast<int>(xf.size()));
    long long worst = 0, worst_f = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      worst = std::max(worst, ulps(y[i], x[i] >= -708.0 ? std::exp(x[i]) : 0.0));
      worst_f = std::max(worst_f, ulps(yf[i], xf[i] >= -87.0f ? std::exp(xf[i]) : 0.0f));
    }
    const bool ok = worst <= 1 && worst_f <= 1;
    failures += !ok;
    std::printf("%s exp_nonpositive target=%-6s max error %lld ulp (double), %lld ulp (float)\n", ok ? "ok  " : "FAIL",
                hwy::TargetName(t), worst, worst_f);
  }
  hwy::SetSupportedTargetsForTest(0);
  std::printf("%s\n", failures ? "check FAILED" : "check passed");
  return failures ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 3 && std::strcmp(argv[1], "--dump") == 0) return dump(argv[2]);
  if (argc >= 2 && std::strcmp(argv[1], "--check") == 0) return check();
  const int histories = argc >= 2 ? std::atoi(argv[1]) : 20;
  const Scenario sc = beacon_scenario1();
  const Problem& pr = sc.problem;
  rng::Stream ps(1, rng::Purpose::kPrior);
  const auto root = ParticleBelief::sample(pr.prior, 1500, ps);
  const std::vector<int> sizes = {1500, 175, 25};
  std::vector<Stats> stats(sizes.size());
  for (int h = 0; h < histories; ++h) {
    for (int p = 0; p < 2; ++p) {
      const Policy& pol = p == 0 ? sc.pi : sc.pi_prime;
      rng::Stream ts(1, rng::Purpose::kTreeDraw, {static_cast<std::uint64_t>(p), static_cast<std::uint64_t>(h)});
      Vector x = pr.prior.sample(ts);
      std::vector<Vector> actions, observations;
      for (int l = 0; l < 12; ++l) {
        actions.push_back(pol.action(root, l));
        x = pr.transition.sample(x, actions.back(), ts);
        observations.push_back(pr.observation.sample(x, ts));
      }
      for (std::size_t k = 0; k < sizes.size(); ++k) {
        ParticleBelief b = sizes[k] == 1500 ? root : simplified_root(root, sizes[k], 1);
        rng::Stream fs(1, rng::Purpose::kReplicate,
                       {static_cast<std::uint64_t>(p), static_cast<std::uint64_t>(h), static_cast<std::uint64_t>(k)});
        double g64 = 0, g32 = 0;
        for (int l = 0; l < 12; ++l) {
          const FilterStep st = particle_filter_step(b, actions[static_cast<std::size_t>(l)],
                                                     observations[static_cast<std::size_t>(l)], pr.transition,
                                                     pr.observation, fs, pr.filter);
          const double h64 = particle_entropy(st, pr.transition, KernelPrecision::kDouble);
          const double h32 = particle_entropy(st, pr.transition, KernelPrecision::kFloat);
          stats[k].add(h64, h32);
          g64 -= h64;
          g32 -= h32;
          b = st.posterior;
        }
        stats[k].max_return = std::max(stats[k].max_return, std::fabs(g32 - g64));
      }
    }
  }
  std::printf("single- vs double-precision kernel, scenario 1, %d histories x 2 policies x 12 steps (target %s)\n",
              histories, detail::kernel_simd_target());
  std::printf("| particles | steps | max abs error of H | mean abs error of H | mean abs H | max abs error of a return (12 steps) |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|\n");
  for (std::size_t k = 0; k < sizes.size(); ++k)
    std::printf("| %d | %lld | %.2e | %.2e | %.3f | %.2e |\n", sizes[k], stats[k].steps, stats[k].max_abs,
                stats[k].sum_abs / static_cast<double>(stats[k].steps), stats[k].sum_h / static_cast<double>(stats[k].steps),
                stats[k].max_return);
  return 0;
}
