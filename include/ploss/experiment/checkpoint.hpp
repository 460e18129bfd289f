#pragma once
// The checkpoint file: a sealed frame around a payload, so that a damaged, truncated, foreign or
// other-version file is refused before any of its payload is used (docs/ROBUSTNESS.md).
//
// Layout (native byte order, every field fixed-width):
//   offset  0  magic "PLOSSCKP"                            8 bytes
//           8  format version (kCheckpointFormatVersion)   u32
//          12  stream-contract version (rng)               u32
//          16  XXH3-64 of the resolved configuration       u64
//          24  payload length P                            u64
//          32  payload                                     P bytes
//     32 + P   XXH3-64 of bytes [0, 32 + P)                u64
//
// Contract of open_checkpoint: it returns the payload only if the file has exactly this length,
// the checksum matches, and the three versions/hashes equal the expected ones; otherwise it throws
// Error("checkpoint: <what is wrong>"). The checksum is checked before any header field other than
// the length is trusted, so a damaged header reads as "damaged", not as another version. The
// payload's own reader must still check its structure: a payload forged with a valid checksum is
// not trusted further than its parser's checks (fuzz/fuzz_checkpoint.cpp).
#include <cstdint>
#include <string>
#include <string_view>

namespace ploss {

// Version 3: the sealed frame (versions 1 and 2 were bare payloads with a magic at each end).
// Version 4: the same frame; the forest products in one layout in both payloads
// (src/experiment/checkpoint_codec.hpp), so a version-3 file is refused by its version.
inline constexpr std::uint32_t kCheckpointFormatVersion = 4;
inline constexpr std::size_t kCheckpointHeaderBytes = 32;
inline constexpr std::size_t kCheckpointTrailerBytes = 8;

// XXH3-64 of bytes (seed 0).
std::uint64_t checkpoint_hash(std::string_view bytes);

// header(fingerprint) + payload + checksum, as laid out above.
std::string seal_checkpoint(std::string_view payload, std::string_view fingerprint);

// The payload of a sealed file made with this fingerprint, this format and this stream contract.
// The returned view points into `file`.
std::string_view open_checkpoint(std::string_view file, std::string_view fingerprint);

}  // namespace ploss
