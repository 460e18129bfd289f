#pragma once
// The low-variance (systematic) resampler (Thrun, Burgard, Fox: Probabilistic Robotics, table
// 4.4): one uniform offset r ~ U(0, 1/M), then the M equally spaced points r + m/M pick indices
// through the cumulative weights. Particle i is copied floor(M w_i) or ceil(M w_i) times.
#include <span>
#include <vector>

#include "ploss/rng/stream.hpp"

namespace ploss {

// Indices of M draws from `weights` (normalised, non-negative). Consumes one uniform from s.
// Throws Error if weights is empty or m < 1. Output is non-decreasing.
std::vector<int> low_variance_resample(std::span<const double> weights, int m, rng::Stream& s);
// The same M = out.size() draws into out (no allocation): the same uniform, the same indices.
void low_variance_resample_into(std::span<const double> weights, rng::Stream& s, std::span<int> out);

namespace detail {
// The resampler's indices for the offset r in (0, 1 / M), M = out.size() >= 1, weights non-empty
// (low_variance_resample_into draws r = U / M and calls it; exposed for the tests' ties).
void low_variance_indices(std::span<const double> weights, double r, std::span<int> out);
// The same indices from a histogram of the counts, for any weights (low_variance_indices's
// fallback when the running sums decrease; exposed for the tests).
void low_variance_indices_histogram(std::span<const double> weights, double r, std::span<int> out);
}  // namespace detail

}  // namespace ploss
