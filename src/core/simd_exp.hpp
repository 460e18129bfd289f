#pragma once
// The SIMD exponential of the entropy kernel, e^x for x <= 0 on arrays (0 below -708 in double,
// -87 in float), for the layers below reward that need it too (the filter's weigh). Defined in
// src/reward/kernel_simd.cpp beside the kernel, with the same Highway run-time dispatch. Internal:
// not installed.
namespace ploss::detail {

void exp_nonpositive(const double* in, double* out, int n);
void exp_nonpositive(const float* in, float* out, int n);
// exp_nonpositive(in, out, n) and the sum of out in index order, (((0 + out[0]) + out[1]) + ...),
// the bits of that loop after the call.
double exp_nonpositive_sum(const double* in, double* out, int n);

}  // namespace ploss::detail
