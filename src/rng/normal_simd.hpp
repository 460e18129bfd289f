#pragma once
// The vectorised part of Stream::normals (src/rng/normal_simd.cpp, Highway with run-time
// dispatch): whole Box-Muller blocks of stream contract 2, the same bits as the scalar normal().

#include <cstddef>
#include <cstdint>

namespace ploss::detail {

// The normals 4 first .. 4 first + count - 1: the four of each Philox4x32-10 block
// b = first .. first + ceil(count / 4) - 1 under key and the counter
// {b mod 2^32, b >> 32, ctr_hi[0], ctr_hi[1]}, in the order and with the bits of box_muller_block
// (include/ploss/rng/stream.hpp states the map), the first count of them into out and the last
// block's four also into last_block (what a stream keeps for its next draws).
void box_muller_normals(const std::uint32_t key[2], const std::uint32_t ctr_hi[2], std::uint64_t first,
                        std::size_t count, double* out, double last_block[4]);

// One block of box_muller_normals in scalar code (stream.cpp): Random123's Philox4x32 and the
// portable functions, operation for operation what the lanes do.
void box_muller_block(const std::uint32_t key[2], const std::uint32_t ctr_hi[2], std::uint64_t b, double out[4]);

}  // namespace ploss::detail
