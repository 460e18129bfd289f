#pragma once
// The SIMD exponential of the entropy kernel, e^x for x <= 0 on arrays (0 below -708 in double,
// -87 in float), for the layers below reward that need it too (the filter's weigh). Defined in
// src/reward/kernel_simd.cpp beside the kernel, with the same Highway run-time dispatch. Internal:
// not installed.
namespace ploss::detail {

void exp_nonpositive(const double* in, double* out, int n);
void exp_nonpositive(const float* in, float* out, int n);

}  // namespace ploss::detail
