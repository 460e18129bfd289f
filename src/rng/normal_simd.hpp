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

// The same blocks first .. first + ceil(count / 4) - 1 of several streams, one stream per lane:
// stream r's key and counter upper half are keys[4 r .. 4 r + 3] (key[0], key[1], ctr_hi[0],
// ctr_hi[1]); its first count normals go to out + r stride, and its last block's four to
// last[4 r .. 4 r + 3]: for each stream, what box_muller_normals gives.
struct BoxMullerStreamsArgs {
  const std::uint64_t* keys = nullptr;
  std::size_t streams = 0;
  std::uint64_t first = 0;
  std::size_t count = 0;
  double* out = nullptr;
  std::size_t stride = 0;
  double* last = nullptr;
};
void box_muller_streams(const BoxMullerStreamsArgs& a);

// One block of box_muller_normals in scalar code (stream.cpp): Random123's Philox4x32 and the
// portable functions, operation for operation what the lanes do.
void box_muller_block(const std::uint32_t key[2], const std::uint32_t ctr_hi[2], std::uint64_t b, double out[4]);

}  // namespace ploss::detail
