#pragma once
// The vectorised part of Stream::normals (src/rng/normal_simd.cpp, Highway with run-time
// dispatch): the polar method's scale factors, the same bits as the scalar normal().

#include <cstdint>

namespace ploss::detail {

// f[i] = sqrt(-2 portable_log(s[i]) / s[i]) for s[i] in (0, 1) normal doubles (what the polar
// method accepts: s >= 2^-106), bit for bit what the scalar expression gives, on every target.
void polar_factors(const double* s, double* f, int n);

// The polar method's acceptance over n candidate pairs: candidate j is the words w[2j], w[2j+1],
// u = 2 U(w[2j]) - 1, v = 2 U(w[2j+1]) - 1 with U = r123::u01fixedpt<double>, s = u u + v v; the
// accepted ones (0 < s < 1), in order, go to u, v, s and their index j (as a double) to j.
// Returns how many were accepted. Each output needs room for the count plus one SIMD vector
// (the packing stores whole vectors). The bits of Stream::normal()'s expressions.
int polar_accept(const std::uint64_t* w, int n, double* u, double* v, double* s, double* j);

}  // namespace ploss::detail
