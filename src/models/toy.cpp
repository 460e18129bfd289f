#include "ploss/models/toy.hpp"

#include <cmath>

#include "ploss/core/error.hpp"
#include "ploss/models/gaussian_util.hpp"

namespace ploss {

LaplaceMotion::LaplaceMotion(int dim, double b) : dim_(dim), b_(b) {
  detail::require(dim >= 1 && dim <= kMaxDim, "LaplaceMotion", "dimension out of range");
  detail::require_positive_finite(b, "LaplaceMotion", "scale b");
}

Vector LaplaceMotion::mean(const Vector& x, const Vector& a) const {
  detail::require_dim(x, dim_, "LaplaceMotion", "state");
  detail::require_dim(a, dim_, "LaplaceMotion", "action");
  return x + a;
}

Vector LaplaceMotion::sample(const Vector& x, const Vector& a, rng::Stream& s) const {
  Vector y = mean(x, a);
  for (int k = 0; k < dim_; ++k) y[k] += s.laplace(b_);
  return y;
}

double LaplaceMotion::log_pdf(const Vector& x_next, const Vector& x, const Vector& a) const {
  detail::require_dim(x_next, dim_, "LaplaceMotion", "next state");
  const Vector r = x_next - mean(x, a);
  return -dim_ * std::log(2.0 * b_) - r.cwiseAbs().sum() / b_;
}

double LaplaceMotion::max_log_pdf() const { return -dim_ * std::log(2.0 * b_); }

GaussianMixturePrior toy_prior() {
  Vector m1(1), m2(1);
  m1 << -2.0;
  m2 << -5.0;
  return GaussianMixturePrior({{0.6, m1, 0.5}, {0.4, m2, 1.0}});
}

}  // namespace ploss
