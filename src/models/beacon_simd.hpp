#pragma once
// The beacon model's batched distances (src/models/beacon_simd.cpp, Highway with run-time
// dispatch): the part of log_pdf_n that is the same bits on every SIMD target.
#include <cstddef>

namespace ploss::detail {

// For the n particles j of x (column-major, coordinate k of particle j at x[k * ld + j]):
//   d2[j] = min over the nb beacons b of sum_k (x_kj - beacon_kb)^2, beacons[k * nb + b];
//   r2[j] = sum_k (z_k - x_kj)^2.
// Sums run over k in order, with separate multiplies and adds (no FMA: the file is compiled with
// -ffp-contract=off), so every target gives the bits of the scalar Eigen code for d <= 3.
void beacon_sq_distances(const double* x, std::ptrdiff_t ld, int n, int d, const double* beacons, int nb,
                         const double* z, double* d2, double* r2);

}  // namespace ploss::detail
