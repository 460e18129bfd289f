#pragma once
// What a user implements: the model contracts (the "interface" side; the library's "core" is
// belief/, filter/, reward/). A model is a small value type with two or three functions; the
// random stream is always passed in, never held, so that every draw is reproducible.
//
// Conventions for every model:
// - States, actions and observations are ploss::Vector (dimension <= kMaxDim).
// - Functions are const and thread-safe: the library calls them from several threads at once.
// - log_pdf returns a finite value or -inf (zero density); never NaN for finite arguments.
// - sample draws only from the stream it is given, in a fixed order, so the same stream state
//   gives the same result.
// - Wrong dimensions throw ploss::Error.
#include <concepts>
#include <optional>

#include "ploss/core/types.hpp"
#include "ploss/rng/stream.hpp"

namespace ploss {

// Transition model T(x' | x, a).
// Essential: state_dim(), sample(x, a, rng) -> x', log_pdf(x', x, a) = ln T(x' | x, a).
// Optional (detected at compile time, used when present):
//   isotropic_variance() -> std::optional<double>: when it holds a value s2, T(x' | x, a) is
//       N(x'; mean(x, a), s2 I), and mean(x, a) must exist; the entropy kernel then takes its
//       fast path (one squared distance per pair instead of a log_pdf call);
//   max_log_pdf() -> double: sup over x', x, a of ln T (the analytical entropy bounds need it).
template <class M>
concept TransitionModel = requires(const M& m, const Vector& x, const Vector& a, rng::Stream& s) {
  { m.state_dim() } -> std::convertible_to<int>;
  { m.sample(x, a, s) } -> std::convertible_to<Vector>;
  { m.log_pdf(x, x, a) } -> std::convertible_to<double>;
};

template <class M>
concept IsotropicGaussianTransition =
    TransitionModel<M> && requires(const M& m, const Vector& x, const Vector& a) {
      { m.isotropic_variance() } -> std::convertible_to<std::optional<double>>;
      { m.mean(x, a) } -> std::convertible_to<Vector>;
    };

// Observation model O(z | x).
// Essential: state_dim(), obs_dim(), sample(x, rng) -> z, log_pdf(z, x) = ln O(z | x).
// Optional: max_log_pdf() -> double, sup over z, x of ln O (the analytical entropy bounds).
template <class M>
concept ObservationModel = requires(const M& m, const Vector& x, rng::Stream& s) {
  { m.state_dim() } -> std::convertible_to<int>;
  { m.obs_dim() } -> std::convertible_to<int>;
  { m.sample(x, s) } -> std::convertible_to<Vector>;
  { m.log_pdf(x, x) } -> std::convertible_to<double>;
};

// Prior over states, from which a root belief is drawn.
// Essential: dim(), sample(rng) -> x.
template <class P>
concept StatePrior = requires(const P& p, rng::Stream& s) {
  { p.dim() } -> std::convertible_to<int>;
  { p.sample(s) } -> std::convertible_to<Vector>;
};

// Observation models with a variance floor (optional capability): at_variance_floor(x) is true
// when the noise at state x is clamped to the floor; log_pdf_floored(z, x, floored) returns
// log_pdf(z, x) bit for bit and sets floored = at_variance_floor(x), in one evaluation (the
// filter weighs and counts such particles with it).
template <class M>
concept HasVarianceFloor = requires(const M& m, const Vector& x, bool& floored) {
  { m.at_variance_floor(x) } -> std::convertible_to<bool>;
  { m.log_pdf_floored(x, x, floored) } -> std::convertible_to<double>;
};

// Models that know the supremum of their log density (optional capability).
template <class M>
concept HasMaxLogPdf = requires(const M& m) {
  { m.max_log_pdf() } -> std::convertible_to<double>;
};

}  // namespace ploss
