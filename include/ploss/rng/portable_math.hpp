#pragma once
// Elementary functions whose results are the same bits on every IEEE-754 platform.
//
// libm's log is not specified to the last bit and differs between libraries (and between the
// FMA / non-FMA code paths of one library). Every random draw that needs a logarithm (normal and
// Laplace variates) uses these instead, so that a seed gives the same numbers everywhere. They
// use only +, -, *, / and frexp/ldexp, which IEEE-754 defines exactly, and are compiled with
// -ffp-contract=off so that no fused multiply-add changes a rounding.

#include <cstdint>

namespace ploss::rng {

// ln(x) for finite x > 0, within 2 ulp of the exact value; NaN for x < 0 or NaN, -inf for 0,
// +inf for +inf. Identity: portable_log(2^e * m) = e ln 2 + ln m.
double portable_log(double x);

// sin and cos of the angle 2 pi (x + 1/2) 2^-32, the turn a 32-bit word stands for (what the
// Box-Muller normal sampler needs). The reduction to a quadrant and to |phi| < pi/4 is exact (it
// works on x's bits); sin phi and cos phi are Taylor polynomials. Within 2 ulp of libm's.
// Identity: (sin, cos)(2 pi (x + 2^30) 2^-32) = (cos, -sin)(2 pi x 2^-32).
void portable_sincos_turn(std::uint32_t x, double* sin_out, double* cos_out);

}  // namespace ploss::rng
