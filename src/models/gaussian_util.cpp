#include "ploss/models/gaussian_util.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <fmt/format.h>

#include "ploss/core/error.hpp"

namespace ploss::detail {

Matrix cholesky_lower(const Matrix& cov, const char* where) {
  require(cov.rows() == cov.cols() && cov.rows() >= 1, where,
          fmt::format("covariance must be square and non-empty, got {}x{}", cov.rows(), cov.cols()));
  require(cov.allFinite(), where, "covariance has non-finite entries");
  require((cov - cov.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * (1.0 + cov.cwiseAbs().maxCoeff()),
          where, "covariance is not symmetric");
  Eigen::LLT<Matrix> llt(cov);
  require(llt.info() == Eigen::Success && (llt.matrixL().toDenseMatrix().diagonal().array() > 0).all(),
          where, "covariance is not positive definite");
  return llt.matrixL();
}

double gaussian_log_pdf_chol(const Vector& r, const Matrix& L) {
  const Vector y = L.triangularView<Eigen::Lower>().solve(r);
  return -0.5 * y.squaredNorm() - L.diagonal().array().log().sum() -
         0.5 * static_cast<double>(r.size()) * kLog2Pi;
}

void require_dim(const Vector& v, int d, const char* where, const char* what) {
  if (v.size() != d) throw Error(fmt::format("{}: {} has dimension {}, expected {}", where, what, v.size(), d));
}

void require_positive_finite(double v, const char* where, const char* what) {
  if (!(std::isfinite(v) && v > 0.0)) throw Error(fmt::format("{}: {} must be finite and > 0, got {}", where, what, v));
}

}  // namespace ploss::detail
