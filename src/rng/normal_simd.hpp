#pragma once
// The vectorised part of Stream::normals (src/rng/normal_simd.cpp, Highway with run-time
// dispatch): the polar method's scale factors, the same bits as the scalar normal().

namespace ploss::detail {

// f[i] = sqrt(-2 portable_log(s[i]) / s[i]) for s[i] in (0, 1) normal doubles (what the polar
// method accepts: s >= 2^-106), bit for bit what the scalar expression gives, on every target.
void polar_factors(const double* s, double* f, int n);

}  // namespace ploss::detail
