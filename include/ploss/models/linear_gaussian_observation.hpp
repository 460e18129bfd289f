#pragma once
// Linear Gaussian observation z = H x + v, v ~ N(0, R): the Kalman yardstick's sensor.
//
// Invariants: H is obs_dim x state_dim, finite; R is obs_dim x obs_dim, symmetric positive
// definite.
#include "ploss/core/types.hpp"
#include "ploss/rng/stream.hpp"

namespace ploss {

class LinearGaussianObservation {
 public:
  // Throws Error on inconsistent sizes, non-finite H or a non-SPD R.
  LinearGaussianObservation(const Matrix& H, const Matrix& R);
  // Direct, isotropic sensor: H = I (dim x dim), R = variance I.
  static LinearGaussianObservation identity(int dim, double variance);

  int state_dim() const { return static_cast<int>(H_.cols()); }
  int obs_dim() const { return static_cast<int>(H_.rows()); }
  const Matrix& H() const { return H_; }
  const Matrix& R() const { return R_; }

  // z = H x + L n, n ~ N(0, I), L L^T = R.
  Vector sample(const Vector& x, rng::Stream& s) const;
  // ln N(z; H x, R).
  double log_pdf(const Vector& z, const Vector& x) const;
  // out[j] = log_pdf(z, X.row(j)) for the particles of X (SoA), the same bits, in one call
  // (HasBatchedLogPdf; no variance floor: returns 0).
  int log_pdf_n(const Vector& z, const Eigen::MatrixXd& X, double* out) const;
  // sup ln O = -1/2 ln det(2 pi R).
  double max_log_pdf() const;

 private:
  Matrix H_, R_, chol_;
};

}  // namespace ploss
