#pragma once
// Gaussian helpers shared by the models: Cholesky factors with validation and log densities.
#include <string>

#include "ploss/core/types.hpp"
#include "ploss/rng/stream.hpp"

namespace ploss::detail {

// Lower Cholesky factor L of a symmetric positive definite covariance, L L^T = cov.
// Throws Error naming `where` if cov is not square, not finite, not symmetric or not SPD.
Matrix cholesky_lower(const Matrix& cov, const char* where);

// ln N(r; 0, L L^T) = -1/2 |L^-1 r|^2 - sum_k ln L_kk - d/2 ln 2 pi.
double gaussian_log_pdf_chol(const Vector& r, const Matrix& L);

// ln N(r; 0, s2 I) = -|r|^2 / (2 s2) - d/2 ln(2 pi s2).
inline double gaussian_log_pdf_iso(const Vector& r, double s2) {
  return -0.5 * r.squaredNorm() / s2 - 0.5 * static_cast<double>(r.size()) * (kLog2Pi + std::log(s2));
}

// d standard normals, drawn in coordinate order from s.
inline Vector standard_normal(int d, rng::Stream& s) {
  Vector n(d);
  for (int k = 0; k < d; ++k) n[k] = s.normal();
  return n;
}

void require_dim(const Vector& v, int d, const char* where, const char* what);
void require_positive_finite(double v, const char* where, const char* what);

}  // namespace ploss::detail
