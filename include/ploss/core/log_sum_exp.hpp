#pragma once
// Log-domain sums: the library's defence against underflow of products of likelihoods.
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <span>

namespace ploss {

// ln sum_i exp(v_i), computed as m + ln sum_i exp(v_i - m), m = max_i v_i. Exact identity;
// -inf for an empty span or when every v_i is -inf; NaN if any v_i is NaN or +inf.
inline double log_sum_exp(std::span<const double> v) {
  double m = -std::numeric_limits<double>::infinity();
  for (double x : v) m = x > m ? x : m;
  for (double x : v)
    if (std::isnan(x)) return x;
  if (m == -std::numeric_limits<double>::infinity()) return m;
  if (m == std::numeric_limits<double>::infinity()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0.0;
  for (double x : v) s += std::exp(x - m);
  return m + std::log(s);
}

inline double log_sum_exp(const Eigen::VectorXd& v) { return log_sum_exp(std::span<const double>(v.data(), v.size())); }

}  // namespace ploss
