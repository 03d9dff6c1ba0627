#include "modmd/params.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>

#include "modmd/component.hpp"
#include "modmd/observables.hpp"

namespace modmd {

const char* version_string() { return "0.1.0"; }

std::string shown(std::string_view text) {
  std::string out;
  for (const char c : text.substr(0, max_shown)) out += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
  if (text.size() > max_shown) out += "...";
  return out;
}

const char* to_string(ParamType t) {
  switch (t) {
    case ParamType::Bool: return "bool";
    case ParamType::Int: return "integer";
    case ParamType::Float: return "float";
    case ParamType::String: return "string";
    case ParamType::FloatArray: return "array of floats";
    case ParamType::IntArray: return "array of integers";
    case ParamType::StringArray: return "array of strings";
  }
  return "?";
}

const char* to_string(Kind k) {
  switch (k) {
    case Kind::Initializer: return "init";
    case Kind::NeighbourFinder: return "neighbours";
    case Kind::Force: return "force";
    case Kind::Integrator: return "integrator";
    case Kind::Thermostat: return "thermostat";
    case Kind::Analyzer: return "analyzer";
  }
  return "?";
}
const char* describe_kind(Kind k) {
  switch (k) {
    case Kind::Initializer: return "initializer";
    case Kind::NeighbourFinder: return "neighbour finder";
    case Kind::Force: return "force";
    case Kind::Integrator: return "integrator";
    case Kind::Thermostat: return "thermostat";
    case Kind::Analyzer: return "analyzer";
  }
  return "?";
}

// Out-of-line destructors anchor the vtables and type information in libmodmd_core, so that
// every plugin sees the same types.
Component::~Component() = default;
ObservableSink::~ObservableSink() = default;

ParamSpec param_float(std::string name, std::optional<double> def, std::string unit, std::string doc,
                      double min, double max) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::Float;
  if (def) s.default_value = *def;
  s.unit = std::move(unit);
  s.doc = std::move(doc);
  s.min = min;
  s.max = max;
  return s;
}
ParamSpec param_int(std::string name, std::optional<std::int64_t> def, std::string doc, std::int64_t min,
                    std::int64_t max) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::Int;
  if (def) s.default_value = *def;
  s.doc = std::move(doc);
  s.min = static_cast<double>(min);
  s.max = static_cast<double>(max);
  return s;
}
ParamSpec param_bool(std::string name, bool def, std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::Bool;
  s.default_value = def;
  s.doc = std::move(doc);
  return s;
}
ParamSpec param_string(std::string name, std::optional<std::string> def, std::string doc,
                       std::vector<std::string> choices) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::String;
  if (def) s.default_value = *def;
  s.doc = std::move(doc);
  s.choices = std::move(choices);
  return s;
}
ParamSpec param_floats(std::string name, std::optional<std::vector<double>> def, std::string unit,
                       std::string doc, int length) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::FloatArray;
  if (def) s.default_value = *def;
  s.unit = std::move(unit);
  s.doc = std::move(doc);
  s.length = length;
  return s;
}
ParamSpec param_ints(std::string name, std::optional<std::vector<std::int64_t>> def, std::string doc,
                     int length, std::int64_t min) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::IntArray;
  if (def) s.default_value = *def;
  s.doc = std::move(doc);
  s.length = length;
  s.min = static_cast<double>(min);
  return s;
}
ParamSpec optional_param(ParamSpec s) {
  s.optional = true;
  s.default_value.reset();
  return s;
}

const ParamValue& Params::get(const std::string& key) const {
  auto it = values_.find(key);
  if (it == values_.end())
    throw ParamError(key, fmt::format("{}: parameter '{}' is not set", component_, key));
  return it->second;
}
double Params::number(const std::string& key) const {
  const auto& v = get(key);
  if (auto d = std::get_if<double>(&v)) return *d;
  if (auto i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  throw ParamError(key, fmt::format("{}: '{}' is not a number", component_, key));
}
std::int64_t Params::integer(const std::string& key) const {
  const auto& v = get(key);
  if (auto i = std::get_if<std::int64_t>(&v)) return *i;
  throw ParamError(key, fmt::format("{}: '{}' is not an integer", component_, key));
}
bool Params::boolean(const std::string& key) const {
  const auto& v = get(key);
  if (auto b = std::get_if<bool>(&v)) return *b;
  throw ParamError(key, fmt::format("{}: '{}' is not a bool", component_, key));
}
const std::string& Params::string(const std::string& key) const {
  const auto& v = get(key);
  if (auto s = std::get_if<std::string>(&v)) return *s;
  throw ParamError(key, fmt::format("{}: '{}' is not a string", component_, key));
}
std::vector<double> Params::numbers(const std::string& key) const {
  const auto& v = get(key);
  if (auto d = std::get_if<std::vector<double>>(&v)) return *d;
  if (auto i = std::get_if<std::vector<std::int64_t>>(&v)) return {i->begin(), i->end()};
  throw ParamError(key, fmt::format("{}: '{}' is not an array of numbers", component_, key));
}
std::vector<std::int64_t> Params::integers(const std::string& key) const {
  const auto& v = get(key);
  if (auto i = std::get_if<std::vector<std::int64_t>>(&v)) return *i;
  throw ParamError(key, fmt::format("{}: '{}' is not an array of integers", component_, key));
}
const std::vector<std::string>& Params::strings(const std::string& key) const {
  const auto& v = get(key);
  if (auto s = std::get_if<std::vector<std::string>>(&v)) return *s;
  throw ParamError(key, fmt::format("{}: '{}' is not an array of strings", component_, key));
}

}  // namespace modmd

namespace modmd {
ParamSpec positive(ParamSpec s) {
  s.min = 0;
  s.min_exclusive = true;
  return s;
}
ParamSpec allow_infinite(ParamSpec s) {
  s.infinite = true;
  return s;
}
ParamSpec removed_param(std::string name, std::string instead) {
  ParamSpec s;
  s.name = std::move(name);
  s.removed = std::move(instead);
  return s;
}

namespace {
// Edits (insertions, deletions, substitutions, transpositions of neighbours) between a and b,
// both lower case: the optimal string alignment distance.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1])});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}
std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}
}  // namespace

// A misspelling is taken to be at most one edit per three characters of the shorter name, at
// least one from three characters on and at most three: 'cutof' -> 'cutoff', 'lenard-jones'
// -> 'lennard-jones', but 'x' suggests nothing. Ties go to the earlier entry.
std::optional<std::string> closest_match(std::string_view typed, const std::vector<std::string>& accepted) {
  constexpr std::size_t longest = 200;  // longer input is no misspelling worth the quadratic cost
  if (typed.size() > longest) return std::nullopt;
  const std::string t = lower(typed);
  std::optional<std::string> best;
  std::size_t best_distance = 0;
  for (const auto& name : accepted) {
    const std::size_t shorter = std::min(t.size(), name.size());
    const std::size_t allowed = std::min<std::size_t>(3, shorter < 3 ? 0 : std::max<std::size_t>(1, shorter / 3));
    const std::size_t d = edit_distance(t, lower(name));
    if (d <= allowed && (!best || d < best_distance)) {
      best = name;
      best_distance = d;
    }
  }
  return best;
}
}  // namespace modmd
