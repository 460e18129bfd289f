#include "ploss/models/linear_gaussian_motion.hpp"

#include <cmath>
#include <fmt/format.h>
#include <vector>

#include "ploss/core/error.hpp"

namespace ploss {

LinearGaussianMotion::LinearGaussianMotion(int dim, double variance) : dim_(dim) {
  detail::require(dim >= 1 && dim <= kMaxDim, "LinearGaussianMotion",
                  fmt::format("dimension must be in [1, {}], got {}", kMaxDim, dim));
  detail::require_positive_finite(variance, "LinearGaussianMotion", "variance");
  cov_ = Matrix::Identity(dim, dim) * variance;
  chol_ = Matrix::Identity(dim, dim) * std::sqrt(variance);
  iso_var_ = variance;
  max_log_pdf_ = -0.5 * dim * (kLog2Pi + std::log(variance));
}

LinearGaussianMotion::LinearGaussianMotion(const Matrix& covariance)
    : dim_(static_cast<int>(covariance.rows())), cov_(covariance) {
  detail::require(dim_ >= 1 && dim_ <= kMaxDim, "LinearGaussianMotion",
                  fmt::format("dimension must be in [1, {}], got {}", kMaxDim, dim_));
  chol_ = detail::cholesky_lower(covariance, "LinearGaussianMotion");
  max_log_pdf_ = -chol_.diagonal().array().log().sum() - 0.5 * dim_ * kLog2Pi;
  // An exactly isotropic covariance gets the fast kernel too.
  const double s2 = cov_(0, 0);
  if ((cov_ - Matrix::Identity(dim_, dim_) * s2).cwiseAbs().maxCoeff() == 0.0) iso_var_ = s2;
}

void LinearGaussianMotion::check(const Vector& x, const Vector& a) const {
  detail::require_dim(x, dim_, "LinearGaussianMotion", "state");
  detail::require_dim(a, dim_, "LinearGaussianMotion", "action");
}

Vector LinearGaussianMotion::sample(const Vector& x, const Vector& a, rng::Stream& s) const {
  check(x, a);
  const Vector n = detail::standard_normal(dim_, s);
  if (iso_var_) return x + a + std::sqrt(*iso_var_) * n;
  return x + a + chol_.triangularView<Eigen::Lower>() * n;
}

void LinearGaussianMotion::check_n(const Eigen::MatrixXd& X, const Vector& a) const {
  detail::require_dim(a, dim_, "LinearGaussianMotion", "action");
  if (X.cols() != dim_)
    throw Error(fmt::format("LinearGaussianMotion: states have dimension {}, expected {}", X.cols(), dim_));
}

void LinearGaussianMotion::sample_n(const Eigen::MatrixXd& X, const Vector& a, rng::Stream& s,
                                    Eigen::MatrixXd& Y) const {
  check_n(X, a);  // before any draw
  // The normals of particle 0, 1, ... (coordinates in order), as n calls of sample draw them.
  thread_local std::vector<double> z;  // grow-only
  const std::size_t count = static_cast<std::size_t>(X.rows()) * static_cast<std::size_t>(dim_);
  if (z.size() < count) z.resize(count);
  s.normals(z.data(), count);
  sample_n_from(X, a, z.data(), Y);
}

void LinearGaussianMotion::sample_n_from(const Eigen::MatrixXd& X, const Vector& a, const double* z,
                                         Eigen::MatrixXd& Y) const {
  check_n(X, a);
  const Eigen::Index n = X.rows();
  Y.resize(n, dim_);
  if (iso_var_) {
    const double sd = std::sqrt(*iso_var_);
    for (int k = 0; k < dim_; ++k) {
      const double ak = a[k];
      const double* xk = X.col(k).data();
      double* yk = Y.col(k).data();
      for (Eigen::Index i = 0; i < n; ++i) yk[i] = (xk[i] + ak) + sd * z[static_cast<std::size_t>(i * dim_ + k)];
    }
    return;
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vector nz = Eigen::Map<const Vector>(z + i * dim_, dim_);
    const Vector x = X.row(i).transpose();
    const Vector y = x + a + chol_.triangularView<Eigen::Lower>() * nz;  // sample's expression: its bits
    Y.row(i) = y.transpose();
  }
}

void LinearGaussianMotion::mean_n(const Eigen::MatrixXd& X, const Vector& a, Eigen::MatrixXd& M) const {
  check_n(X, a);
  const Eigen::Index n = X.rows();
  M.resize(n, dim_);
  for (int k = 0; k < dim_; ++k) {  // x + a, coordinate by coordinate: mean's bits
    const double ak = a[k];
    const double* xk = X.col(k).data();
    double* mk = M.col(k).data();
    for (Eigen::Index i = 0; i < n; ++i) mk[i] = xk[i] + ak;
  }
}

double LinearGaussianMotion::log_pdf(const Vector& x_next, const Vector& x, const Vector& a) const {
  check(x, a);
  detail::require_dim(x_next, dim_, "LinearGaussianMotion", "next state");
  const Vector r = x_next - x - a;
  if (iso_var_) return detail::gaussian_log_pdf_iso(r, *iso_var_);
  return detail::gaussian_log_pdf_chol(r, chol_);
}

}  // namespace ploss
