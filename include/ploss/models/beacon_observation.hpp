#pragma once
// Beacon observation model of the paper's navigation scenarios (section sec: sim):
// z ~ N(x, v(x) I), x* the beacon nearest to x, d2 = |x - x*|^2, and
//   capped    (scenario 1): v(x) = max(floor, w min(1, d2)),
//   quadratic (scenario 2): v(x) = max(floor, w d2).
// The floor keeps v > 0 at a beacon (d2 = 0), where the paper's v would vanish and the density
// would be a Dirac; its default is 1e-4 (scenario.obs_var_floor, docs/CONFIG.md).
//
// Invariants: at least one beacon, all of dimension state_dim(); w and floor finite and > 0.
// Ties between equally near beacons go to the lowest index.
#include <vector>

#include "ploss/core/names.hpp"
#include "ploss/core/types.hpp"
#include "ploss/rng/stream.hpp"

namespace ploss {

enum class BeaconNoise { kCapped, kQuadratic };

// scenario.noise's names.
inline constexpr NameTable<BeaconNoise, 2> kBeaconNoiseNames{
    {{BeaconNoise::kCapped, "capped"}, {BeaconNoise::kQuadratic, "quadratic"}}};
inline std::string to_string(BeaconNoise n) { return std::string(name_of(kBeaconNoiseNames, n)); }

struct BeaconObservationParams {
  std::vector<Vector> beacons;              // positions, all the same dimension; required
  double w = 0.1;                           // noise scale (the paper's w)
  BeaconNoise law = BeaconNoise::kCapped;   // scenario 1: capped; scenario 2: quadratic
  double var_floor = 1e-4;                  // lower clamp of v(x)
};

class BeaconObservation {
 public:
  struct Nearest {
    int index;  // which beacon
    double d2;  // squared distance to it
  };

  // Throws Error if there are no beacons, their dimensions differ, or w / floor are not > 0.
  explicit BeaconObservation(BeaconObservationParams params);

  int state_dim() const { return dim_; }
  int obs_dim() const { return dim_; }
  const BeaconObservationParams& params() const { return p_; }

  // The beacon nearest to x (lowest index on ties) and its squared distance.
  Nearest nearest_beacon(const Vector& x) const;
  // v(x): the noise variance per coordinate at state x, floor applied.
  double variance(const Vector& x) const;
  // z = x + sqrt(v(x)) n, n ~ N(0, I).
  Vector sample(const Vector& x, rng::Stream& s) const;
  // ln N(z; x, v(x) I) (ln v by rng::portable_log, within 2 ulp of std::log).
  double log_pdf(const Vector& z, const Vector& x) const;
  // True when v(x) is clamped to var_floor (the law's value is below it).
  bool at_variance_floor(const Vector& x) const;
  // log_pdf(z, x), and floored = at_variance_floor(x), from one nearest-beacon search.
  double log_pdf_floored(const Vector& z, const Vector& x, bool& floored) const;
  // sup ln O = -d/2 ln(2 pi floor) (v(x) >= floor).
  double max_log_pdf() const;
  // out[j] = log_pdf(z, X.row(j)) for the particles of X (n x d, SoA), bit for bit for d <= 3
  // (to 1e-12 relative above: Eigen may sum longer squared norms in another order); returns how
  // many are at the variance floor. Computed in SIMD lanes (HasBatchedLogPdf). Both forms take
  // ln v with rng::portable_log, whose SIMD form has its bits on every target.
  int log_pdf_n(const Vector& z, const Eigen::MatrixXd& X, double* out) const;

 private:
  double law_variance(double d2) const;
  double iso_log_pdf(const Vector& r, double v) const;
  BeaconObservationParams p_;
  int dim_;
  std::vector<double> beacons_soa_;  // coordinate k of beacon b at [k * nb + b]
};

}  // namespace ploss
