#pragma once
// Priors from which root beliefs are drawn (the StatePrior contract).
#include <vector>

#include "ploss/core/types.hpp"
#include "ploss/rng/stream.hpp"

namespace ploss {

// Uniform on the box [lo, hi] (the beacon scenarios: the unit square). Invariant: lo < hi.
class UniformBoxPrior {
 public:
  UniformBoxPrior(const Vector& lo, const Vector& hi);
  int dim() const { return static_cast<int>(lo_.size()); }
  const Vector& lo() const { return lo_; }
  const Vector& hi() const { return hi_; }
  Vector sample(rng::Stream& s) const;  // coordinate k: lo_k + (hi_k - lo_k) U(0, 1)

 private:
  Vector lo_, hi_;
};

// Gaussian N(mean, cov). Invariant: cov symmetric positive definite.
class GaussianPrior {
 public:
  GaussianPrior(const Vector& mean, const Matrix& cov);
  int dim() const { return static_cast<int>(mean_.size()); }
  const Vector& mean() const { return mean_; }
  const Matrix& covariance() const { return cov_; }
  Vector sample(rng::Stream& s) const;  // mean + L n

 private:
  Vector mean_;
  Matrix cov_, chol_;
};

// Mixture of isotropic Gaussians sum_c p_c N(mu_c, sd_c^2 I): a non-Gaussian belief (the toy
// example's). Invariants: p_c > 0 (normalised on construction), sd_c > 0, all mu_c one dimension.
class GaussianMixturePrior {
 public:
  struct Component {
    double weight;
    Vector mean;
    double sd;
  };
  explicit GaussianMixturePrior(std::vector<Component> components);
  int dim() const { return static_cast<int>(c_.front().mean.size()); }
  const std::vector<Component>& components() const { return c_; }
  // Picks a component with one uniform, then draws its normals.
  Vector sample(rng::Stream& s) const;
  // Mean of the mixture, sum_c p_c mu_c.
  Vector mean() const;

 private:
  std::vector<Component> c_;
};

}  // namespace ploss
