#include "ploss/models/linear_gaussian_observation.hpp"

#include <fmt/format.h>

#include "ploss/core/error.hpp"
#include "ploss/models/gaussian_util.hpp"

namespace ploss {

LinearGaussianObservation::LinearGaussianObservation(const Matrix& H, const Matrix& R) : H_(H), R_(R) {
  detail::require(H.rows() >= 1 && H.cols() >= 1 && H.allFinite(), "LinearGaussianObservation",
                  "H must be non-empty and finite");
  detail::require(R.rows() == H.rows(), "LinearGaussianObservation",
                  fmt::format("R must be {}x{} to match H, got {}x{}", H.rows(), H.rows(), R.rows(), R.cols()));
  chol_ = detail::cholesky_lower(R, "LinearGaussianObservation");
}

LinearGaussianObservation LinearGaussianObservation::identity(int dim, double variance) {
  detail::require(dim >= 1 && dim <= kMaxDim, "LinearGaussianObservation::identity", "dimension out of range");
  detail::require_positive_finite(variance, "LinearGaussianObservation::identity", "variance");
  return LinearGaussianObservation(Matrix::Identity(dim, dim), Matrix::Identity(dim, dim) * variance);
}

Vector LinearGaussianObservation::sample(const Vector& x, rng::Stream& s) const {
  detail::require_dim(x, state_dim(), "LinearGaussianObservation", "state");
  return H_ * x + chol_.triangularView<Eigen::Lower>() * detail::standard_normal(obs_dim(), s);
}

double LinearGaussianObservation::log_pdf(const Vector& z, const Vector& x) const {
  detail::require_dim(x, state_dim(), "LinearGaussianObservation", "state");
  detail::require_dim(z, obs_dim(), "LinearGaussianObservation", "observation");
  return detail::gaussian_log_pdf_chol(z - H_ * x, chol_);
}

int LinearGaussianObservation::log_pdf_n(const Vector& z, const Eigen::MatrixXd& X, double* out) const {
  detail::require_dim(z, obs_dim(), "LinearGaussianObservation", "observation");
  if (X.cols() != state_dim())
    throw Error(fmt::format("LinearGaussianObservation: states have dimension {}, expected {}", X.cols(), state_dim()));
  for (Eigen::Index j = 0; j < X.rows(); ++j) {
    const Vector x = X.row(j).transpose();
    out[j] = detail::gaussian_log_pdf_chol(z - H_ * x, chol_);
  }
  return 0;
}

double LinearGaussianObservation::max_log_pdf() const {
  return -chol_.diagonal().array().log().sum() - 0.5 * obs_dim() * kLog2Pi;
}

}  // namespace ploss
