#pragma once
// Test and benchmark hooks of the entropy kernel (not installed: tests/ and bench/ include this
// header through the ploss_internal target). The kernel itself: ploss/reward/particle_entropy.hpp.
#include <Eigen/Core>

#include "core/simd_exp.hpp"

namespace ploss::detail {

// The scalar std::exp kernel that the SIMD one replaced (a reference for tests and benchmarks).
void isotropic_kernel_log_sums_reference(const Eigen::MatrixXd& means, const Eigen::VectorXd& log_w,
                                         const Eigen::MatrixXd& next, double s2, Eigen::VectorXd& out);
// Benchmark probe with the same SIMD Exp and dispatch: out_j = sum_i exp(-|x_j - y_i|^2 / (2 s2))
// for 2-D points (N x 2 SoA matrices); no max, no log, no weights.
void gaussian_kernel_probe(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y, double s2, Eigen::VectorXd& out);
// The kernel's exponential exp_nonpositive: core/simd_exp.hpp (the filter uses it too).

}  // namespace ploss::detail
