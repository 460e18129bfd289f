#include "ploss/models/linear_gaussian_motion.hpp"

#include <cmath>
#include <fmt/format.h>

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

double LinearGaussianMotion::log_pdf(const Vector& x_next, const Vector& x, const Vector& a) const {
  check(x, a);
  detail::require_dim(x_next, dim_, "LinearGaussianMotion", "next state");
  const Vector r = x_next - x - a;
  if (iso_var_) return detail::gaussian_log_pdf_iso(r, *iso_var_);
  return detail::gaussian_log_pdf_chol(r, chol_);
}

}  // namespace ploss
