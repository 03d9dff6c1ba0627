#include "commands.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <modmd/scene.hpp>
#include <modmd/simulation.hpp>

#include "default_scene.hpp"

namespace modmd::app {

namespace {
void print_diagnostics(const SceneError& e) {
  std::fprintf(stderr, "modmd: the scene has %zu problem%s:\n", e.diagnostics.size(),
               e.diagnostics.size() == 1 ? "" : "s");
  for (const auto& d : e.diagnostics) std::fprintf(stderr, "%s: error: %s\n", d.where.c_str(), d.message.c_str());
}

Scene load(const RunArgs& a) {
  std::vector<std::string> ov = a.overrides;
  if (!a.output.empty()) ov.push_back("output.file=\"" + a.output + "\"");
  if (a.scene.empty()) return load_scene_text(default_scene, "<built-in default scene>", ov, "modmd-default.h5");
  return load_scene_file(a.scene, ov);
}
}  // namespace

int cmd_run(const RunArgs& a) {
  std::string output;
  try {
    Scene scene = load(a);
    output = scene.settings.output_file;
    RunOptions opts;
    opts.progress = !a.quiet;
    const RunSummary s = run_scene(scene, opts);
    if (!a.quiet) {
      std::printf("modmd: %llu steps of %zu particles in %.3f s (%.3g s per particle-step), %llu force evaluations, "
                  "%llu neighbour-list builds\n",
                  (unsigned long long)s.steps, s.particles, s.seconds,
                  s.steps ? s.seconds / (double(s.steps) * double(s.particles)) : 0.0,
                  (unsigned long long)s.force_evaluations, (unsigned long long)s.neighbour_builds);
      for (const auto& [k, v] : s.last) std::printf("  %-24s %.10g\n", k.c_str(), v);
      if (!output.empty()) std::printf("  output: %s\n", output.c_str());
    }
    return 0;
  } catch (const SceneError& e) {
    print_diagnostics(e);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "modmd: error: %s\n", e.what());
    if (!output.empty() && std::filesystem::exists(output))
      std::fprintf(stderr, "modmd: %s is incomplete (attribute complete = 0)\n", output.c_str());
    return 1;
  }
}

int cmd_validate(const RunArgs& a) {
  try {
    Scene scene = load(a);
    // Instantiate and initialize too: parameter checks inside factories and combination
    // checks (box size, fields, neighbours) run there. No output is written.
    if (scene.settings.dimension == 2) {
      Simulation<2> sim(scene);
      sim.initialize();
    } else {
      Simulation<3> sim(scene);
      sim.initialize();
    }
    std::printf("%s: valid\n", a.scene.c_str());
    return 0;
  } catch (const SceneError& e) {
    print_diagnostics(e);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "modmd: error: %s\n", e.what());
    return 2;
  }
}

int cmd_plugins(const std::string& kind) {
  PluginRegistry reg(PluginRegistry::default_search_path());
  auto scan = reg.scan_all();
  std::printf("%-22s %-11s %-5s %-8s %-60s %s\n", "name", "kind", "dims", "version", "description", "file");
  for (const auto& p : scan.plugins) {
    const auto& m = *p.manifest;
    if (!kind.empty() && kind != to_string(m.kind)) continue;
    std::string dims = std::string(m.make2 ? "2" : "") + (m.make2 && m.make3 ? "," : "") + (m.make3 ? "3" : "");
    std::printf("%-22s %-11s %-5s %-8s %-60s %s\n", m.name.c_str(), to_string(m.kind), dims.c_str(),
                m.version.c_str(), m.description.c_str(), p.file.c_str());
  }
  for (const auto& f : scan.failures) std::fprintf(stderr, "modmd: warning: %s\n", f.c_str());
  return 0;
}

int cmd_describe(const std::string& name) {
  auto print_params = [](const std::vector<ParamSpec>& ps) {
    for (const auto& s : ps) {
      std::string def = s.default_value ? format_value(*s.default_value) : (s.optional ? "(optional)" : "(required)");
      std::string range;
      constexpr double unbounded = 9.0e18;  // int64 limits: no bound worth printing
      if (!std::isinf(s.min) && std::fabs(s.min) < unbounded)
        range += fmt::format(" {}{}", s.min_exclusive ? ">" : ">=", s.min);
      if (!std::isinf(s.max) && std::fabs(s.max) < unbounded) range += fmt::format(" <={}", s.max);
      if (!s.choices.empty()) range += fmt::format(" one of {}", fmt::join(s.choices, "|"));
      std::printf("  %-18s %-18s %-14s %-16s%s\n      %s\n", s.name.c_str(), to_string(s.type), def.c_str(),
                  s.unit.empty() ? "-" : s.unit.c_str(), range.c_str(), s.doc.c_str());
    }
  };
  for (const auto& cs : core_sections())
    if (cs.name == name) {
      std::printf("[%s]: %s\n", cs.name.c_str(), cs.doc.c_str());
      print_params(cs.keys);
      return 0;
    }
  PluginRegistry reg(PluginRegistry::default_search_path());
  try {
    const auto& p = reg.load(name);
    const auto& m = *p.manifest;
    std::printf("%s (%s plugin, version %s, dimensions %s%s%s)\n  %s\n  file: %s\nparameters:\n", m.name.c_str(),
                describe_kind(m.kind), m.version.c_str(), m.make2 ? "2" : "", m.make2 && m.make3 ? "," : "",
                m.make3 ? "3" : "", m.description.c_str(), p.file.c_str());
    std::printf("  %-18s %-18s %-14s %-16s\n", "key", "type", "default", "unit");
    if (m.kind == Kind::Analyzer) std::printf("  %-18s %-18s %-14s %-16s\n      %s\n", "every", "integer", "100", "-", "sample every N steps (step 0 included)");
    print_params(m.params);
    return 0;
  } catch (const PluginError& e) {
    std::fprintf(stderr, "modmd: %s\n", e.what());
    return 2;
  }
}

}  // namespace modmd::app
