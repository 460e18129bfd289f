#pragma once
// What the entropy kernel's two Highway files share (reward/kernel_simd.cpp: the kernel with the
// posterior particles in the lanes, the probe, the exponential arrays and the lane counts;
// reward/kernel_replicates_simd.cpp: the kernel with the replicates in the lanes): the inputs of
// one call of the per-target functions, and the grow-only per-thread scratch. Included once (not
// per target). Internal: not installed.
#include <hwy/aligned_allocator.h>

#include <cstddef>

#include "ploss/core/error.hpp"

namespace ploss::detail::simd {
// One call's inputs, in the lane type T (double, or float for the single-precision kernel).
// means: column-major n_in x d with leading dimension ld_means; next: column-major, ld_next.
template <class T>
struct Args {
  const T* means = nullptr;
  std::ptrdiff_t ld_means = 0;
  const T* log_w = nullptr;
  int n_in = 0;
  int d = 0;
  const T* next = nullptr;
  std::ptrdiff_t ld_next = 0;
  T h = 0;          // -1 / (2 s2)
  double c0 = 0;    // ln of the Gaussian's normaliser
  double* out = nullptr;
};
// The replicate-lane kernel's inputs (rep_rows_impl): m same-sized kernels interleaved, value
// (i, r) of replicate r at [i * mp + r], mp = m rounded up to the lane count (the padding lanes
// hold copies of a real replicate).
template <class T>
struct RepArgs {
  const T* means = nullptr;  // means[k * n_in * mp + i * mp + r]
  const T* log_w = nullptr;  // log_w[i * mp + r]
  int n_in = 0;
  int d = 0;
  int mp = 0;
  const T* next = nullptr;  // next[k * n_out * mp + j * mp + r]
  int n_out = 0;
  T h = 0;
  double c0 = 0;
  double* out = nullptr;  // out[j * mp + r]
};

// The lane counts of the dispatched target, in double and in float (kernel_simd.cpp).
int lanes_f64();
int lanes_f32();

// Grow-only per-thread scratch. Slot 0: the kernel's v buffer (aligned to the vector size);
// slots 1, 2: the single-precision copies of the inputs, or the replicate kernel's interleaved
// inputs; slot 3 (double): the replicate kernel's interleaved output.
template <class T>
struct Scratch {
  hwy::AlignedFreeUniquePtr<T[]> p;
  std::size_t cap = 0;
  T* get(std::size_t n) {
    if (n > cap) {
      p = hwy::AllocateAligned<T>(n);
      if (!p) throw Error("isotropic_kernel_log_sums: out of memory");
      cap = n;
    }
    return p.get();
  }
};
template <class T>
Scratch<T>& scratch(int slot) {
  thread_local Scratch<T> bufs[4];
  return bufs[static_cast<std::size_t>(slot)];
}
}  // namespace ploss::detail::simd
