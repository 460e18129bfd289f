#include "ploss/filter/kalman_filter.hpp"

#include <Eigen/Cholesky>

#include "ploss/core/error.hpp"
#include "ploss/models/gaussian_util.hpp"

namespace ploss {

GaussianBelief kalman_predict(const GaussianBelief& b, const Vector& a, const LinearGaussianMotion& motion) {
  detail::require(b.dim() == motion.state_dim(), "kalman_predict", "belief and motion dimensions differ");
  detail::require_dim(a, b.dim(), "kalman_predict", "action");
  return GaussianBelief(b.mean() + a, b.covariance() + motion.covariance());
}

GaussianBelief kalman_update(const GaussianBelief& b, const Vector& z, const LinearGaussianObservation& obs) {
  detail::require(b.dim() == obs.state_dim(), "kalman_update", "belief and sensor dimensions differ");
  detail::require_dim(z, obs.obs_dim(), "kalman_update", "observation");
  const Matrix& H = obs.H();
  const Matrix& P = b.covariance();
  const Matrix S = H * P * H.transpose() + obs.R();
  const Matrix K = S.llt().solve(H * P).transpose();  // P H^T S^-1, S symmetric
  const Matrix IKH = Matrix::Identity(b.dim(), b.dim()) - K * H;
  Matrix P_new = IKH * P * IKH.transpose() + K * obs.R() * K.transpose();
  P_new = 0.5 * (P_new + P_new.transpose());
  return GaussianBelief(b.mean() + K * (z - H * b.mean()), P_new);
}

GaussianBelief kalman_step(const GaussianBelief& b, const Vector& a, const Vector& z, const LinearGaussianMotion& motion,
                           const LinearGaussianObservation& obs) {
  return kalman_update(kalman_predict(b, a, motion), z, obs);
}

}  // namespace ploss
