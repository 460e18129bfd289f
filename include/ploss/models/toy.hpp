#pragma once
// The toy example's models (paper section "Illustration via a Toy Example"): a robot diving into
// the sea, state x = altitude (metres, negative below the surface).
//
// Our documented choices, where the paper only says "not Gaussian":
// - belief: a two-component Gaussian mixture, toy_prior() (bimodal: the robot is either near
//   -2 m or near -5 m);
// - motion: x' = x + a + w with Laplace noise w ~ Laplace(0, b) (heavy-tailed, non-Gaussian),
//   LaplaceMotion below;
// - sensor: a direct Gaussian depth reading, LinearGaussianObservation::identity(1, r);
// - reward: the sample mean of the state (MeanStateReward), with the min/max bounds
//   (eq: toy_stochbounds_with_prob1) available as probability-one bounds.
#include "ploss/core/types.hpp"
#include "ploss/models/priors.hpp"
#include "ploss/rng/stream.hpp"

namespace ploss {

// x' = x + a + w, w_k iid Laplace(0, b) per coordinate. Invariant: b finite and > 0.
class LaplaceMotion {
 public:
  LaplaceMotion(int dim, double b);
  int state_dim() const { return dim_; }
  double scale() const { return b_; }
  Vector mean(const Vector& x, const Vector& a) const;  // x + a
  Vector sample(const Vector& x, const Vector& a, rng::Stream& s) const;
  // ln T = sum_k (-ln(2b) - |x'_k - x_k - a_k| / b).
  double log_pdf(const Vector& x_next, const Vector& x, const Vector& a) const;
  double max_log_pdf() const;  // -d ln(2b)

 private:
  int dim_;
  double b_;
};

// The toy example's root belief: 0.6 N(-2, 0.5^2) + 0.4 N(-5, 1^2).
GaussianMixturePrior toy_prior();

}  // namespace ploss
