#pragma once
// Linear Gaussian motion x' = x + a + w, w ~ N(0, Q): the beacon scenarios' model (Q = w I).
//
// Invariants: Q is symmetric positive definite and finite; dim(a) = dim(x) = state_dim().
#include <optional>

#include "ploss/core/types.hpp"
#include "ploss/models/gaussian_util.hpp"
#include "ploss/rng/stream.hpp"

namespace ploss {

class LinearGaussianMotion {
 public:
  // Isotropic noise Q = variance I. Throws Error if dim < 1 or variance is not finite and > 0.
  LinearGaussianMotion(int dim, double variance);
  // Full covariance Q. Throws Error if Q is not symmetric positive definite.
  explicit LinearGaussianMotion(const Matrix& covariance);

  int state_dim() const { return dim_; }
  const Matrix& covariance() const { return cov_; }

  // E[x' | x, a] = x + a.
  Vector mean(const Vector& x, const Vector& a) const {
    check(x, a);
    return x + a;
  }
  // mean for every row of X (SoA) into M: the same bits (HasBatchedMean).
  void mean_n(const Eigen::MatrixXd& X, const Vector& a, Eigen::MatrixXd& M) const;
  // x + a + L n, n ~ N(0, I) drawn in coordinate order.
  Vector sample(const Vector& x, const Vector& a, rng::Stream& s) const;
  // sample for every row of X (SoA), in order, into Y: the same draws and bits (HasBatchedSample).
  void sample_n(const Eigen::MatrixXd& X, const Vector& a, rng::Stream& s, Eigen::MatrixXd& Y) const;
  // sample_n's normals: d per particle, in coordinate order (HasNormalNoise).
  int normals_per_particle() const { return dim_; }
  // sample_n with its normals given: z[i d + k] is particle i's k-th (HasNormalNoise).
  void sample_n_from(const Eigen::MatrixXd& X, const Vector& a, const double* z, Eigen::MatrixXd& Y) const;
  // ln N(x'; x + a, Q).
  double log_pdf(const Vector& x_next, const Vector& x, const Vector& a) const;
  // Set when Q = s2 I: enables the entropy kernel's fast path.
  std::optional<double> isotropic_variance() const { return iso_var_; }
  // sup ln T = -1/2 ln det(2 pi Q).
  double max_log_pdf() const { return max_log_pdf_; }

 private:
  void check(const Vector& x, const Vector& a) const;
  void check_n(const Eigen::MatrixXd& X, const Vector& a) const;

  int dim_;
  Matrix cov_;
  Matrix chol_;
  std::optional<double> iso_var_;
  double max_log_pdf_;
};

}  // namespace ploss
