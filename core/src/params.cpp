#include "modmd/params.hpp"

#include <fmt/format.h>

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
}  // namespace modmd
