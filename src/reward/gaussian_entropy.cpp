#include "ploss/reward/gaussian_entropy.hpp"

#include "ploss/core/types.hpp"

namespace ploss {

double gaussian_entropy(const GaussianBelief& b) {
  return 0.5 * b.dim() * (1.0 + kLog2Pi) + 0.5 * b.log_det_covariance();
}

}  // namespace ploss
