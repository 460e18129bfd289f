// Fuzzes parse_config with TOML text and --set overrides. Input: the config text, then optional
// lines after a line "--set", each one override. A ploss::Error is the expected answer to bad
// input; any other exception, a crash or a sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ploss/core/error.hpp"
#include "ploss/config/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  std::string text = input;
  std::vector<std::string> overrides;
  const auto sep = input.find("\n--set\n");
  if (sep != std::string::npos) {
    text = input.substr(0, sep);
    std::string rest = input.substr(sep + 7);
    std::size_t start = 0;
    while (start <= rest.size()) {
      const auto end = rest.find('\n', start);
      const std::string line = rest.substr(start, end == std::string::npos ? std::string::npos : end - start);
      if (!line.empty()) overrides.push_back(line);
      if (end == std::string::npos) break;
      start = end + 1;
    }
  }
  try {
    const ploss::RunConfig c = ploss::parse_config(text, "fuzz.toml", overrides);
    (void)c;
  } catch (const ploss::Error&) {
  }
  return 0;
}
