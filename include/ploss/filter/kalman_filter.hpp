#pragma once
// psi_dt: the Kalman filter for linear-Gaussian models (motion x' = x + a + w, w ~ N(0, Q);
// sensor z = H x + v, v ~ N(0, R)). Exact for those models: the yardstick for the particle
// filter and the particle entropy.
#include "ploss/belief/gaussian_belief.hpp"
#include "ploss/core/types.hpp"
#include "ploss/models/linear_gaussian_motion.hpp"
#include "ploss/models/linear_gaussian_observation.hpp"

namespace ploss {

// Prediction: mean + a, P + Q.
GaussianBelief kalman_predict(const GaussianBelief& b, const Vector& a, const LinearGaussianMotion& motion);
// Update (Joseph form): K = P H^T S^-1, S = H P H^T + R; mean + K (z - H mean), (I - K H) P (I - K H)^T + K R K^T.
GaussianBelief kalman_update(const GaussianBelief& b, const Vector& z, const LinearGaussianObservation& obs);
// Predict then update.
GaussianBelief kalman_step(const GaussianBelief& b, const Vector& a, const Vector& z, const LinearGaussianMotion& motion,
                           const LinearGaussianObservation& obs);

}  // namespace ploss
