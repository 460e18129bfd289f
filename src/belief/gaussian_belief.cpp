#include "ploss/belief/gaussian_belief.hpp"

#include "ploss/core/error.hpp"
#include "ploss/models/gaussian_util.hpp"

namespace ploss {

GaussianBelief::GaussianBelief(const Vector& mean, const Matrix& covariance) : mean_(mean), cov_(covariance) {
  detail::require(mean.size() >= 1 && mean.allFinite(), "GaussianBelief", "mean must be non-empty and finite");
  detail::require(covariance.rows() == mean.size(), "GaussianBelief", "covariance size must match the mean");
  const Matrix L = detail::cholesky_lower(covariance, "GaussianBelief");
  log_det_ = 2.0 * L.diagonal().array().log().sum();
}

}  // namespace ploss
