#pragma once
// Small vectors and matrices for states, actions and observations.
//
// States are small (d <= kMaxDim): Eigen's "dynamic size, bounded capacity" storage keeps them on
// the stack, so passing one particle to a model never allocates.
#include <Eigen/Core>
#include <cmath>
#include <cstddef>

namespace ploss {

inline constexpr int kMaxDim = 8;  // largest state / action / observation dimension supported

using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxDim, 1>;
using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxDim, kMaxDim>;

inline constexpr double kLog2Pi = 1.8378770664093454835606594728112;  // ln(2 pi)

// True when every coefficient is finite (no NaN, no inf).
template <class Derived>
bool all_finite(const Eigen::DenseBase<Derived>& v) {
  return v.allFinite();
}

}  // namespace ploss
