#include "ploss/models/beacon_observation.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "ploss/core/error.hpp"
#include "ploss/models/gaussian_util.hpp"
#include "beacon_simd.hpp"
#include "ploss/rng/portable_math.hpp"

namespace ploss {

BeaconObservation::BeaconObservation(BeaconObservationParams params) : p_(std::move(params)) {
  detail::require(!p_.beacons.empty(), "BeaconObservation", "at least one beacon is required");
  dim_ = static_cast<int>(p_.beacons.front().size());
  detail::require(dim_ >= 1, "BeaconObservation", "beacons must have dimension >= 1");
  for (std::size_t b = 0; b < p_.beacons.size(); ++b) {
    detail::require(p_.beacons[b].size() == dim_ && p_.beacons[b].allFinite(), "BeaconObservation",
                    fmt::format("beacon {} must be finite and of dimension {}", b, dim_));
  }
  detail::require_positive_finite(p_.w, "BeaconObservation", "w");
  detail::require_positive_finite(p_.var_floor, "BeaconObservation", "var_floor");
  const std::size_t nb = p_.beacons.size();
  beacons_soa_.resize(nb * static_cast<std::size_t>(dim_));
  for (std::size_t b = 0; b < nb; ++b)
    for (int k = 0; k < dim_; ++k) beacons_soa_[static_cast<std::size_t>(k) * nb + b] = p_.beacons[b][k];
}

BeaconObservation::Nearest BeaconObservation::nearest_beacon(const Vector& x) const {
  detail::require_dim(x, dim_, "BeaconObservation", "state");
  Nearest best{0, std::numeric_limits<double>::infinity()};
  for (std::size_t b = 0; b < p_.beacons.size(); ++b) {
    const double d2 = (x - p_.beacons[b]).squaredNorm();
    if (d2 < best.d2) best = {static_cast<int>(b), d2};
  }
  return best;
}

// ln N(r; 0, v I) with portable_log, in the order of beacon_log_pdf_n (the batched form's bits).
double BeaconObservation::iso_log_pdf(const Vector& r, double v) const {
  return -0.5 * r.squaredNorm() / v - 0.5 * static_cast<double>(dim_) * (kLog2Pi + rng::portable_log(v));
}

// The law's variance at squared distance d2, before the floor.
double BeaconObservation::law_variance(double d2) const {
  return p_.law == BeaconNoise::kCapped ? p_.w * std::min(1.0, d2) : p_.w * d2;
}

double BeaconObservation::variance(const Vector& x) const {
  return std::max(p_.var_floor, law_variance(nearest_beacon(x).d2));
}

bool BeaconObservation::at_variance_floor(const Vector& x) const {
  return law_variance(nearest_beacon(x).d2) <= p_.var_floor;
}

double BeaconObservation::log_pdf_floored(const Vector& z, const Vector& x, bool& floored) const {
  detail::require_dim(z, dim_, "BeaconObservation", "observation");
  const double v = law_variance(nearest_beacon(x).d2);  // checks x's dimension before z - x is formed
  floored = v <= p_.var_floor;
  return iso_log_pdf(z - x, std::max(p_.var_floor, v));  // = log_pdf(z, x), bit for bit
}

Vector BeaconObservation::sample(const Vector& x, rng::Stream& s) const {
  const double sd = std::sqrt(variance(x));
  return x + sd * detail::standard_normal(dim_, s);
}

double BeaconObservation::log_pdf(const Vector& z, const Vector& x) const {
  detail::require_dim(z, dim_, "BeaconObservation", "observation");
  const double v = variance(x);  // checks x's dimension before z - x is formed
  return iso_log_pdf(z - x, v);
}

int BeaconObservation::log_pdf_n(const Vector& z, const Eigen::MatrixXd& X, double* out) const {
  detail::require_dim(z, dim_, "BeaconObservation", "observation");
  if (X.cols() != dim_)
    throw Error(fmt::format("BeaconObservation: states have dimension {}, expected {}", X.cols(), dim_));
  detail::BeaconLogPdfArgs a;
  a.x = X.data();
  a.ld = X.outerStride();
  a.n = static_cast<int>(X.rows());
  a.d = dim_;
  a.beacons = beacons_soa_.data();
  a.nb = static_cast<int>(p_.beacons.size());
  a.z = z.data();
  a.w = p_.w;
  a.capped = p_.law == BeaconNoise::kCapped;
  a.var_floor = p_.var_floor;
  a.out = out;
  return detail::beacon_log_pdf_n(a);
}

double BeaconObservation::max_log_pdf() const { return -0.5 * dim_ * (kLog2Pi + std::log(p_.var_floor)); }

}  // namespace ploss
