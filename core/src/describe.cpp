// What `modmd describe` (and the Python module's modmd.describe) shows: the keys of a core
// section, or a plugin's description and parameters with their types, defaults, units and ranges.
#include <fmt/format.h>

#include <cmath>

#include "modmd/scene.hpp"

namespace modmd {
namespace {

std::string params_text(const std::vector<ParamSpec>& ps) {
  std::string out;
  for (const auto& s : ps) {
    if (!s.removed.empty()) continue;  // no longer accepted: not documented
    std::string def = s.default_value ? format_value(*s.default_value) : (s.optional ? "(optional)" : "(required)");
    std::string range;
    constexpr double unbounded = 9.0e18;  // int64 limits: no bound worth printing
    if (!std::isinf(s.min) && std::fabs(s.min) < unbounded)
      range += fmt::format(" {}{}", s.min_exclusive ? ">" : ">=", s.min);
    if (!std::isinf(s.max) && std::fabs(s.max) < unbounded) range += fmt::format(" <={}", s.max);
    if (!s.choices.empty()) range += fmt::format(" one of {}", fmt::join(s.choices, "|"));
    out += fmt::format("  {:<18} {:<18} {:<14} {:<16}{}\n      {}\n", s.name, to_string(s.type), def,
                       s.unit.empty() ? "-" : s.unit, range, s.doc);
  }
  return out;
}

std::string plugin_text(const PluginInfo& p) {
  const auto& m = *p.manifest;
  std::string out = fmt::format("{} ({} plugin, version {}, dimensions {}{}{})\n  {}\n  file: {}\nparameters:\n", m.name,
                                describe_kind(m.kind), m.version, m.make2 ? "2" : "", m.make2 && m.make3 ? "," : "",
                                m.make3 ? "3" : "", m.description, p.file.string());
  out += fmt::format("  {:<18} {:<18} {:<14} {:<16}\n", "key", "type", "default", "unit");
  if (m.kind == Kind::Analyzer) out += params_text({analyzer_every()});
  return out + params_text(m.params);
}

}  // namespace

std::string describe(const std::string& name, const PluginRegistry& registry) {
  for (const auto& cs : core_sections())
    if (cs.name == name) return fmt::format("[{}]: {}\n{}", cs.name, cs.doc, params_text(cs.keys));
  return registry.inspect(name, plugin_text);
}

}  // namespace modmd
