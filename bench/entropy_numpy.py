#!/usr/bin/python3
"""Vectorised numpy reference of the Boers particle entropy (docs/METHOD.md), for timing against
ploss's kernel (docs/PERFORMANCE.md). Run with Debian's Python, which sees python3-numpy:

    ./build/default/bench/ploss_entropy_precision --dump /tmp/step1500.csv
    /usr/bin/python3 bench/entropy_numpy.py /tmp/step1500.csv [repeats]

The step file holds one scenario-1 filter step with N = 1500 (the set that was propagated, the
propagated particles, posterior weights, log-likelihoods, log evidence) and ploss's H for it. The
script recomputes H the same way ploss does, with every one of the N^2 kernel terms:

    H = - sum_j w'_j ln O(z | x'_j) - sum_j w'_j ln sum_i w_i N(x'_j; x_i + a, s2 I) + ln evidence

the inner sum as a max-shifted log-sum-exp over an N x N matrix (float64), in two forms: "in-place"
(one N x N array, in-place operations: the fair reference, quoted in docs/PERFORMANCE.md) and
"naive" (plain broadcasting with temporaries). It checks both against ploss's value and prints the
best time of `repeats` evaluations (numpy runs these element-wise operations on one thread).
"""
import sys
import time

import numpy as np


def load(path):
    with open(path) as f:
        f.readline()
        s2, a0, a1, log_evidence, h_ploss = (float(v) for v in f.readline().split(","))
        data = np.loadtxt(f, delimiter=",", skiprows=1)
    return s2, np.array([a0, a1]), log_evidence, h_ploss, data


def kernel_log_sums_naive(means, lw, y, s2):
    """ln sum_i w_i N(y_j; mu_i, s2 I) for every j: plain broadcasting, one temporary per step."""
    d = means.shape[1]
    d2 = np.zeros((y.shape[0], means.shape[0]))
    for k in range(d):
        diff = y[:, k, None] - means[None, :, k]
        d2 += diff * diff
    v = lw[None, :] - d2 / (2.0 * s2)  # v[j, i] = ln w_i - |y_j - mu_i|^2 / (2 s2), all N^2 terms
    m = v.max(axis=1)
    c0 = -0.5 * d * (np.log(2.0 * np.pi) + np.log(s2))
    return c0 + m + np.log(np.exp(v - m[:, None]).sum(axis=1))


def kernel_log_sums_inplace(means, lw, y, s2):
    """The same with in-place operations on one N x N array (the faster numpy form; the default)."""
    d = means.shape[1]
    v = np.subtract.outer(y[:, 0], means[:, 0])
    v *= v
    for k in range(1, d):
        t = np.subtract.outer(y[:, k], means[:, k])
        t *= t
        v += t
    v *= -0.5 / s2
    v += lw[None, :]
    m = v.max(axis=1)
    v -= m[:, None]
    np.exp(v, out=v)
    c0 = -0.5 * d * (np.log(2.0 * np.pi) + np.log(s2))
    return c0 + m + np.log(v.sum(axis=1))


def entropy(x, w, y, wp, loglik, a, s2, log_evidence, kernel_log_sums):
    """H for prior particles x (N x d) with weights w, posterior particles y with weights wp."""
    with np.errstate(divide="ignore"):
        lw = np.log(w)
    kernel = kernel_log_sums(x + a, lw, y, s2)  # ln sum_i w_i T(y_j | x_i, a)
    live = wp > 0
    observation = -np.sum(wp[live] * loglik[live])
    kernel_term = -np.sum(wp[live] * kernel[live])
    return observation + kernel_term + log_evidence


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    s2, a, log_evidence, h_ploss, data = load(sys.argv[1])
    x, w, y, wp, loglik = data[:, 0:2], data[:, 2], data[:, 3:5], data[:, 5], data[:, 6]
    n = x.shape[0]
    print(f"numpy {np.__version__}, N = {n}, ploss H = {h_ploss:.17g}")
    worst = 0.0
    for name, fn in (("in-place", kernel_log_sums_inplace), ("naive", kernel_log_sums_naive)):
        best = float("inf")
        h = None
        for _ in range(repeats):
            t0 = time.perf_counter()
            h = entropy(x, w, y, wp, loglik, a, s2, log_evidence, fn)
            best = min(best, time.perf_counter() - t0)
        rel = abs(h - h_ploss) / max(abs(h_ploss), 1e-300)
        worst = max(worst, rel)
        print(f"{name:>9}: best of {repeats}: {best * 1e3:7.2f} ms per entropy, "
              f"{n * n / best / 1e6:6.1f} M kernel evaluations/s, H = {h:.17g} (relative difference {rel:.1e})")
    if worst > 1e-10:
        sys.exit("numpy and ploss disagree")


if __name__ == "__main__":
    main()
