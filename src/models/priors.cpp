#include "ploss/models/priors.hpp"

#include <fmt/format.h>

#include "ploss/core/error.hpp"
#include "ploss/models/gaussian_util.hpp"

namespace ploss {

UniformBoxPrior::UniformBoxPrior(const Vector& lo, const Vector& hi) : lo_(lo), hi_(hi) {
  detail::require(lo.size() >= 1 && lo.size() == hi.size(), "UniformBoxPrior",
                  "lo and hi must be non-empty and of the same dimension");
  detail::require(lo.allFinite() && hi.allFinite() && (lo.array() < hi.array()).all(), "UniformBoxPrior",
                  "bounds must be finite with lo < hi in every coordinate");
}

Vector UniformBoxPrior::sample(rng::Stream& s) const {
  Vector x(dim());
  for (int k = 0; k < dim(); ++k) x[k] = s.uniform(lo_[k], hi_[k]);
  return x;
}

GaussianPrior::GaussianPrior(const Vector& mean, const Matrix& cov) : mean_(mean), cov_(cov) {
  detail::require(mean.size() >= 1 && mean.allFinite(), "GaussianPrior", "mean must be non-empty and finite");
  detail::require(cov.rows() == mean.size(), "GaussianPrior", "covariance size must match the mean");
  chol_ = detail::cholesky_lower(cov, "GaussianPrior");
}

Vector GaussianPrior::sample(rng::Stream& s) const {
  return mean_ + chol_.triangularView<Eigen::Lower>() * detail::standard_normal(dim(), s);
}

GaussianMixturePrior::GaussianMixturePrior(std::vector<Component> components) : c_(std::move(components)) {
  detail::require(!c_.empty(), "GaussianMixturePrior", "at least one component is required");
  double total = 0.0;
  for (std::size_t i = 0; i < c_.size(); ++i) {
    const auto& c = c_[i];
    detail::require(c.mean.size() == c_.front().mean.size() && c.mean.size() >= 1 && c.mean.allFinite(),
                    "GaussianMixturePrior", fmt::format("component {}: mean must be finite, same dimension", i));
    detail::require_positive_finite(c.weight, "GaussianMixturePrior", "component weight");
    detail::require_positive_finite(c.sd, "GaussianMixturePrior", "component sd");
    total += c.weight;
  }
  for (auto& c : c_) c.weight /= total;
}

Vector GaussianMixturePrior::sample(rng::Stream& s) const {
  const double u = s.uniform();
  std::size_t i = 0;
  double cum = c_[0].weight;
  while (u > cum && i + 1 < c_.size()) cum += c_[++i].weight;
  return c_[i].mean + c_[i].sd * detail::standard_normal(dim(), s);
}

Vector GaussianMixturePrior::mean() const {
  Vector m = Vector::Zero(dim());
  for (const auto& c : c_) m += c.weight * c.mean;
  return m;
}

}  // namespace ploss
