#pragma once
// One table of names per closed set of choices (simplification operator, bound kind, resampling,
// projection, reward, precision, noise law): the config, the Python module, to_string and
// docs/CONFIG.md's key list all read the same table, so that a choice is spelled the same
// everywhere (tests/config/test_config.cpp checks the docs against the tables). An entry marked
// `alias` is a spelling users may have written before: accepted on input, never written.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "ploss/core/error.hpp"

namespace ploss {

template <class E>
struct NamedValue {
  E value;
  std::string_view name;
  bool alias = false;
};

template <class E, std::size_t K>
using NameTable = std::array<NamedValue<E>, K>;

// The canonical name of v ("" if the table lacks it).
template <class E, std::size_t K>
constexpr std::string_view name_of(const NameTable<E, K>& table, E v) {
  for (const auto& e : table)
    if (e.value == v && !e.alias) return e.name;
  return {};
}

// The value named s (a canonical name or an alias), if any.
template <class E, std::size_t K>
constexpr std::optional<E> value_of(const NameTable<E, K>& table, std::string_view s) {
  for (const auto& e : table)
    if (e.name == s) return e.value;
  return std::nullopt;
}

// The canonical names, comma-separated ("a, b").
template <class E, std::size_t K>
std::string names_list(const NameTable<E, K>& table) {
  std::string out;
  for (const auto& e : table)
    if (!e.alias) out += (out.empty() ? "" : ", ") + std::string(e.name);
  return out;
}

// The value named s; throws Error "<what>: 's' is not one of: a, b" otherwise.
template <class E, std::size_t K>
E parse_name(const NameTable<E, K>& table, std::string_view s, std::string_view what) {
  if (const auto v = value_of(table, s)) return *v;
  throw Error(std::string(what) + ": '" + std::string(s) + "' is not one of: " + names_list(table));
}

}  // namespace ploss
