#include "ploss/experiment/checkpoint.hpp"

#include <cstring>
#include <fmt/format.h>

#include "ploss/core/error.hpp"
#include "ploss/rng/stream.hpp"

// Header-only use of xxHash (Debian's libxxhash-dev): no library to link, for us or for
// downstream users of the installed static library.
#define XXH_INLINE_ALL
#include <xxhash.h>

namespace ploss {

namespace {

constexpr char kMagic[8] = {'P', 'L', 'O', 'S', 'S', 'C', 'K', 'P'};

template <class T>
void put(std::string& out, T v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}
template <class T>
T get(std::string_view in, std::size_t at) {
  T v{};
  std::memcpy(&v, in.data() + at, sizeof v);
  return v;
}

[[noreturn]] void refuse(const std::string& what) { throw Error("checkpoint: " + what); }

}  // namespace

std::uint64_t checkpoint_hash(std::string_view bytes) { return XXH3_64bits(bytes.data(), bytes.size()); }

std::string seal_checkpoint(std::string_view payload, std::string_view fingerprint) {
  std::string out;
  out.reserve(kCheckpointHeaderBytes + payload.size() + kCheckpointTrailerBytes);
  out.append(kMagic, sizeof kMagic);
  put<std::uint32_t>(out, kCheckpointFormatVersion);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(rng::kStreamContractVersion));
  put<std::uint64_t>(out, checkpoint_hash(fingerprint));
  put<std::uint64_t>(out, payload.size());
  out.append(payload);
  put<std::uint64_t>(out, checkpoint_hash(out));
  return out;
}

std::string_view open_checkpoint(std::string_view file, std::string_view fingerprint) {
  // 1. Is it ours at all? Formats 1 and 2 began "PLOSSCK" + their version digit.
  if (file.size() < sizeof kMagic || std::memcmp(file.data(), kMagic, sizeof kMagic) != 0) {
    if (file.size() >= sizeof kMagic && std::memcmp(file.data(), kMagic, 7) == 0 && (file[7] == '1' || file[7] == '2'))
      refuse(fmt::format("format version {} (an older ploss); this build reads version {}", file[7],
                         kCheckpointFormatVersion));
    refuse(file.empty() ? "the file is empty" : "not a ploss checkpoint (it does not begin with PLOSSCKP)");
  }
  // 2. Its length, from the one field that must be read before the checksum can be found.
  constexpr std::size_t frame = kCheckpointHeaderBytes + kCheckpointTrailerBytes;
  if (file.size() < frame) refuse(fmt::format("truncated ({} bytes; a checkpoint has at least {})", file.size(), frame));
  const auto announced = get<std::uint64_t>(file, 24);
  if (announced != file.size() - frame)
    refuse(fmt::format("truncated or damaged (the file has {} bytes, its header announces {})", file.size(),
                       announced <= SIZE_MAX - frame ? fmt::format("{}", announced + frame) : std::string("more")));
  // 3. The checksum over everything before it, before any other field is believed.
  const std::size_t body = file.size() - kCheckpointTrailerBytes;
  const auto stored = get<std::uint64_t>(file, body);
  const auto computed = checkpoint_hash(file.substr(0, body));
  if (stored != computed)
    refuse(fmt::format("damaged (its checksum is {:016x}, its bytes hash to {:016x})", stored, computed));
  // 4. Versions and configuration.
  const auto format = get<std::uint32_t>(file, 8);
  if (format != kCheckpointFormatVersion)
    refuse(fmt::format("format version {}; this build reads version {}", format, kCheckpointFormatVersion));
  const auto stream = get<std::uint32_t>(file, 12);
  if (stream != static_cast<std::uint32_t>(rng::kStreamContractVersion))
    refuse(fmt::format("made with stream-contract version {}; this build draws with version {}, so a resumed run "
                       "would mix two kinds of draws",
                       stream, rng::kStreamContractVersion));
  if (get<std::uint64_t>(file, 16) != checkpoint_hash(fingerprint)) refuse("it was made with another configuration");
  return file.substr(kCheckpointHeaderBytes, announced);
}

}  // namespace ploss
