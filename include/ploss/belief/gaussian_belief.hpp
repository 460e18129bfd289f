#pragma once
// Gaussian belief N(mean, covariance): the paper's deterministic-update case (psi_dt, a Kalman
// filter) and the yardstick that particle estimators must converge to.
// Invariant: covariance symmetric positive definite, same dimension as mean.
#include "ploss/core/types.hpp"

namespace ploss {

class GaussianBelief {
 public:
  // Throws Error if the covariance is not SPD or sizes differ.
  GaussianBelief(const Vector& mean, const Matrix& covariance);
  int dim() const { return static_cast<int>(mean_.size()); }
  const Vector& mean() const { return mean_; }
  const Matrix& covariance() const { return cov_; }
  // ln det(covariance), from the Cholesky factor: 2 sum_k ln L_kk.
  double log_det_covariance() const { return log_det_; }

 private:
  Vector mean_;
  Matrix cov_;
  double log_det_;
};

}  // namespace ploss
