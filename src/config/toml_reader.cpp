#include "config/toml_reader.hpp"

#include <sstream>

namespace ploss::config {

namespace {
bool known(const std::vector<std::string>& keys, const std::string& key) {
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

std::string allowed_in(const std::vector<std::string>& keys, const std::string& section) {
  std::string out;
  for (const auto& k : keys)
    if (k.rfind(section + ".", 0) == 0) out += (out.empty() ? "" : ", ") + k.substr(section.size() + 1);
  return out;
}
}  // namespace

std::string where(const std::string& source, const toml::source_region& r) {
  if (r.begin.line == 0) return source;
  return fmt::format("{}:{}:{}", source, r.begin.line, r.begin.column);
}

std::string show(const toml::node& n) {
  std::ostringstream os;
  if (auto s = n.as_string()) os << '"' << s->get() << '"';
  else if (n.is_table()) os << "a table";
  else n.visit([&](auto&& v) { os << v; });
  std::string raw = os.str(), v;
  for (char ch : raw) {  // one line: toml++ prints long arrays over several
    const char c = (ch == '\n' || ch == '\t') ? ' ' : ch;
    if (!(c == ' ' && !v.empty() && v.back() == ' ')) v += c;
  }
  if (v.size() > 60) v = v.substr(0, 57) + "...";
  return v;
}

const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::array: return "a list";
    case toml::node_type::table: return "a table";
    default: return "a date/time";
  }
}

bool positive(double v) { return v > 0; }
bool open_unit(double v) { return v > 0 && v < 1; }
bool unit_interval(double v) { return v > 0 && v <= 1; }

Vector vec_of(const std::vector<double>& v) {
  Vector x(static_cast<Eigen::Index>(v.size()));
  for (std::size_t k = 0; k < v.size(); ++k) x[static_cast<Eigen::Index>(k)] = v[k];
  return x;
}

// Walks the file's tables: every leaf must be a known key.
void check_known(const toml::table& t, const std::vector<std::string>& keys, const std::string& prefix,
                 const std::string& source) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (v.is_table() && prefix.empty()) {
      const std::string sec(k.str());
      if (allowed_in(keys, sec).empty()) throw Error(fmt::format("{}: unknown section [{}]", where(source, v.source()), sec));
      check_known(*v.as_table(), keys, key, source);
      continue;
    }
    if (prefix.empty() && !allowed_in(keys, key).empty())
      throw Error(fmt::format("{}: '{}' must be a section ([{}] with its keys), not a value", where(source, v.source()), key, key));
    if (!known(keys, key)) {
      const std::string sec = key.substr(0, key.find('.'));
      const std::string allowed = allowed_in(keys, sec);
      throw Error(fmt::format("{}: unknown key '{}'{}", where(source, v.source()), key,
                              allowed.empty() ? " (keys belong to a section such as [tree])"
                                              : fmt::format(" (known keys in [{}]: {})", sec, allowed)));
    }
  }
}

// Applies one --set key=value to the table; returns the key.
std::string apply_override(toml::table& t, const std::vector<std::string>& keys, const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos) throw Error(fmt::format("--set {}: expected key=value (e.g. --set belief.particles=300)", spec));
  std::string key = spec.substr(0, eq), value = spec.substr(eq + 1);
  key.erase(0, key.find_first_not_of(" \t"));
  key.erase(key.find_last_not_of(" \t") + 1);
  if (!known(keys, key)) {
    const std::string sec = key.substr(0, key.find('.'));
    const std::string allowed = allowed_in(keys, sec);
    throw Error(fmt::format("--set {}: unknown key '{}'{}", spec, key,
                            allowed.empty() ? "" : fmt::format(" (known keys in [{}]: {})", sec, allowed)));
  }
  toml::table holder;
  try {
    holder = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    holder = toml::table{};
    holder.insert("v", value);  // a bare word is a string
  }
  const auto dot = key.find('.');
  const std::string sec = key.substr(0, dot), name = key.substr(dot + 1);
  if (!t.contains(sec)) t.insert(sec, toml::table{});
  auto* section = t[sec].as_table();
  if (!section) throw Error(fmt::format("--set {}: '{}' is not a table in the config", spec, sec));
  section->insert_or_assign(name, std::move(*holder.get("v")));
  return key;
}

}  // namespace ploss::config
