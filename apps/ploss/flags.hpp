#pragma once
// Checks of numeric flags whose failures read like the config's messages:
// "--delta -1: must be a finite number >= 0", never the parser's own text. Each check parses the
// flag's text itself (CLI11 runs validators before converting), records the message in `problem`
// and fails; main() prints "ploss: error: <problem>" and exits 2.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <string>

namespace ploss::cli {

// A whole number in [lo, hi]; `words` says what is allowed, e.g. "must be a whole number from 1 to 4096".
inline CLI::Validator integer_flag(const std::string& flag, long long lo, long long hi, const std::string& words,
                                   std::string& problem) {
  return CLI::Validator(
      [flag, lo, hi, words, &problem](std::string& s) -> std::string {
        long long v = 0;
        const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
        if (ec == std::errc() && end == s.data() + s.size() && v >= lo && v <= hi) return {};
        problem = fmt::format("{} {}: {}", flag, s, words);
        return words;
      },
      "", "");
}

// A finite number with `ok(v)`; `words` as for integer_flag.
template <class Ok>
CLI::Validator number_flag(const std::string& flag, Ok ok, const std::string& words, std::string& problem) {
  return CLI::Validator(
      [flag, ok, words, &problem](std::string& s) -> std::string {
        double v = 0;
        const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
        if (ec == std::errc() && end == s.data() + s.size() && std::isfinite(v) && ok(v)) return {};
        problem = fmt::format("{} {}: {}", flag, s, words);
        return words;
      },
      "", "");
}

}  // namespace ploss::cli
