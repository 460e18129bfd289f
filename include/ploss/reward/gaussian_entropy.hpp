#pragma once
// Closed-form differential entropy of a Gaussian belief: H = 1/2 ln det(2 pi e P).
#include "ploss/belief/gaussian_belief.hpp"

namespace ploss {

// H(N(mu, P)) = d/2 (1 + ln 2 pi) + 1/2 ln det P.
double gaussian_entropy(const GaussianBelief& b);

// rho = -H on the Kalman posterior (the deterministic psi_dt case).
struct GaussianEntropyReward {
  double operator()(const GaussianBelief& posterior) const { return -gaussian_entropy(posterior); }
};

}  // namespace ploss
