// Scene loading: TOML text -> overrides -> validation against the core's and every named
// plugin's schema -> resolved scene. Every problem found is collected (with file:line:column)
// and reported together.
#include "modmd/scene.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "modmd/input_file.hpp"

namespace fs = std::filesystem;

namespace modmd {

SceneError::SceneError(std::vector<Diagnostic> d)
    : std::runtime_error([&] {
        std::string s;
        for (const auto& x : d) s += x.where + ": " + x.message + "\n";
        return s;
      }()),
      diagnostics(std::move(d)) {}

const ComponentSpec* Scene::find(Kind k) const {
  for (const auto& c : components)
    if (c.kind == k) return &c;
  return nullptr;
}
std::vector<const ComponentSpec*> Scene::all(Kind k) const {
  std::vector<const ComponentSpec*> out;
  for (const auto& c : components)
    if (c.kind == k) out.push_back(&c);
  return out;
}

ParamSpec param_strings_fields() {
  ParamSpec p;
  p.name = "fields";
  p.type = ParamType::StringArray;
  p.default_value = std::vector<std::string>{};
  p.doc = "per-particle fields written with each trajectory frame besides the radius, e.g. [\"bridges\"]";
  return p;
}

std::string checkpoint_name(const std::string& output_file) {
  fs::path p(output_file);
  std::string stem = p.filename().string();
  if (p.extension() == ".h5") stem = p.stem().string();
  return (p.parent_path() / (stem + ".ckpt.h5")).string();
}

const std::vector<CoreSection>& core_sections() {
  static const std::vector<CoreSection> s = [] {
    std::vector<CoreSection> v;
    v.push_back({"system", "the whole scene",
                 {[] {
                    auto p = param_int("dimension", 3, "spatial dimension: 2 or 3", 2, 3);
                    return p;
                  }(),
                  param_int("seed", 12345,
                            "seed of all random streams; each component derives its own stream from it",
                            0)}});
    v.push_back({"box", "the simulation box, when no initializer sets it",
                 {param_floats("lengths", std::nullopt, "length", "box edge lengths L_x, L_y[, L_z]", -1),
                  [] {
                    auto p = param_bool("periodic", true,
                                        "periodic boundaries: one bool for all axes or one per axis");
                    return p;
                  }()}});
    v.push_back({"output", "the H5MD output file",
                 {optional_param(param_string(
                      "file", std::nullopt, "output file (default: the scene's name with .h5, in the working directory)")),
                  param_int("trajectory_every", 0, "write a trajectory frame every N steps (0: none)", 0),
                  param_bool("velocities", true, "write velocities with each trajectory frame"),
                  param_string("author", "modmd user", "recorded in /h5md/author"),
                  param_int("checkpoint_every", 0,
                            "write a checkpoint every N steps (0: none; see docs/reliability.md)", 0),
                  [] {
                    auto p = param_float("checkpoint_seconds", 0.0, "s",
                                         "also write a checkpoint when this much wall time passed since the last (0: "
                                         "off)");
                    p.min = 0.0;
                    return p;
                  }(),
                  param_strings_fields(),
                  optional_param(param_string("checkpoint", std::nullopt,
                                              "checkpoint file (default: the output file's name with .ckpt.h5; "
                                              "the previous one is kept as .ckpt.prev.h5)"))}});
    v.push_back({"run", "the length of the run",
                 {param_int("steps", std::nullopt,
                            "number of steps; 0 evaluates and samples the initial state only", 0),
                  optional_param(param_int("threads", std::nullopt,
                                           "threads of the force, neighbour and integration loops (default: "
                                           "OMP_NUM_THREADS if set, else 1); results are bit-reproducible for a "
                                           "fixed count (with balance = fixed)",
                                           1, 1024)),
                  param_string("balance", "fixed",
                               "how loops split over the threads: fixed (by their work counts; bit-reproducible for a "
                               "fixed count) or measured (also by each thread's measured speed, for unequal cores; "
                               "reproducible only up to the summation order)",
                               {"fixed", "measured"}),
                  optional_param(allow_infinite(positive(param_float(
                      "max_temperature", std::nullopt, "energy",
                      "the divergence guard: the run stops when its temperature (sum of v^2 / (D sum of 1/m)) exceeds "
                      "this, checked after every step (default: the temperature at which the rms speed would carry the "
                      "particles ten times the box's shortest edge in one step; inf: no bound; docs/reliability.md)")))),
                  param_float("max_energy_drift", 0.0, "energy",
                              "the divergence guard on the total energy per particle: the run stops when it is this "
                              "far from the run's first energy sample, checked on the steps where an analyzer "
                              "samples the energy (0: off)",
                              0.0)}});
    v.push_back({"plugins", "where to look for plugins besides the built-in directory and MODMD_PLUGIN_PATH",
                 {[] {
                    ParamSpec p;
                    p.name = "path";
                    p.type = ParamType::StringArray;
                    p.default_value = std::vector<std::string>{};
                    p.doc = "directories searched for modmd-<name>.so, relative to the scene file";
                    return p;
                  }()}});
    return v;
  }();
  return s;
}

std::string format_value(const ParamValue& v) {
  struct V {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const { return fmt::format("{}", d); }
    std::string operator()(const std::string& s) const { return "\"" + s + "\""; }
    std::string operator()(const std::vector<double>& a) const { return fmt::format("[{}]", fmt::join(a, ", ")); }
    std::string operator()(const std::vector<std::int64_t>& a) const {
      return fmt::format("[{}]", fmt::join(a, ", "));
    }
    std::string operator()(const std::vector<std::string>& a) const {
      std::string s = "[";
      for (std::size_t i = 0; i < a.size(); ++i) s += (i ? ", \"" : "\"") + a[i] + "\"";
      return s + "]";
    }
  };
  return std::visit(V{}, v);
}

namespace {

const std::set<std::string> kArraySections = {"init", "force", "analyzer"};
const std::set<std::string> kComponentTables = {"neighbours", "integrator", "thermostat"};
// Sections that may be one table or an array of tables ([thermostat] or [[thermostat]]: several
// velocity modifiers, e.g. a thermostat and drift removal, applied in scene order).
const std::set<std::string> kTableOrArray = {"thermostat"};
bool array_section(const std::string& name, const toml::table& root) {
  if (kArraySections.count(name)) return true;
  const toml::node* n = root.get(name);
  return kTableOrArray.count(name) && n && n->is_array();
}

Kind kind_of_section(const std::string& s) {
  if (s == "init") return Kind::Initializer;
  if (s == "neighbours") return Kind::NeighbourFinder;
  if (s == "force") return Kind::Force;
  if (s == "integrator") return Kind::Integrator;
  if (s == "thermostat") return Kind::Thermostat;
  return Kind::Analyzer;
}

class Validator {
 public:
  Validator(std::string source) : source_(std::move(source)) {}

  std::string where(const toml::node* n, const std::string& fallback = {}) const {
    if (n) {
      if (auto it = overrides_.find(n); it != overrides_.end()) return it->second;
      const auto& src = n->source();
      if (src.begin.line > 0) return fmt::format("{}:{}:{}", source_, src.begin.line, src.begin.column);
    }
    return fallback.empty() ? source_ : fallback;
  }
  std::string where_key(const toml::key& k, const toml::node* value) const {
    if (auto it = overrides_.find(value); it != overrides_.end()) return it->second;
    if (k.source().begin.line > 0)
      return fmt::format("{}:{}:{}", source_, k.source().begin.line, k.source().begin.column);
    return where(value);
  }
  void error(std::string w, std::string msg) { diags.push_back({std::move(w), std::move(msg)}); }

  // Converts one TOML value to the spec's type; appends a diagnostic and returns nullopt if it
  // does not fit.
  std::optional<ParamValue> convert(const toml::node& n, const ParamSpec& s, int dim,
                                    const std::string& label) {
    const std::string w = where(&n);
    auto bad_type = [&](const std::string& got) {
      error(w, fmt::format("{}: '{}' must be {}, got {}", label, s.name, expected(s), got));
      return std::nullopt;
    };
    const bool array = s.type == ParamType::FloatArray || s.type == ParamType::IntArray;
    auto check_range = [&](double x) {
      if (std::isnan(x) || (std::isinf(x) && !s.infinite)) {
        const char* want = !s.infinite ? "finite" : array ? "numbers" : "a number";
        error(w, fmt::format("{}: '{}'{} must be {}, got {}", label, s.name, array ? " entries" : "", want, x));
        return false;
      }
      const bool lo_ok = s.min_exclusive ? x > s.min : x >= s.min;
      if (!lo_ok || x > s.max) {
        error(w, fmt::format("{}: '{}' = {} is out of range: allowed {}", label, s.name, x, range_text(s)));
        return false;
      }
      return true;
    };
    auto check_len = [&](std::size_t len) {
      const int want = s.length < 0 ? dim : s.length;
      if (want > 0 && len != static_cast<std::size_t>(want)) {
        error(w, fmt::format("{}: '{}' must have {} entries{}, got {}", label, s.name, want,
                             s.length < 0 ? " (one per dimension)" : "", len));
        return false;
      }
      return true;
    };
    switch (s.type) {
      case ParamType::Bool:
        if (auto b = n.value_exact<bool>()) return *b;
        return bad_type(describe(n));
      case ParamType::Int:
        if (auto i = n.value_exact<std::int64_t>()) {
          if (!check_range(static_cast<double>(*i))) return std::nullopt;
          return *i;
        }
        return bad_type(describe(n));
      case ParamType::Float:
        if (n.is_number()) {
          const double d = n.is_integer() ? static_cast<double>(*n.value<std::int64_t>()) : *n.value<double>();
          if (!check_range(d)) return std::nullopt;
          return d;
        }
        return bad_type(describe(n));
      case ParamType::String:
        if (auto str = n.value_exact<std::string>()) {
          if (!s.choices.empty() && std::find(s.choices.begin(), s.choices.end(), *str) == s.choices.end()) {
            error(w, fmt::format("{}: '{}' = \"{}\" is not allowed; choose one of: {}", label, s.name, shown(*str),
                                 fmt::join(s.choices, ", ")));
            return std::nullopt;
          }
          return *str;
        }
        return bad_type(describe(n));
      case ParamType::FloatArray:
      case ParamType::IntArray:
      case ParamType::StringArray: {
        const toml::array* a = n.as_array();
        if (!a) return bad_type(describe(n));
        if (!check_len(a->size())) return std::nullopt;
        if (s.type == ParamType::StringArray) {
          std::vector<std::string> out;
          for (const auto& e : *a) {
            if (!e.is_string()) return bad_type("an array containing " + describe(e));
            out.push_back(*e.value<std::string>());
          }
          return out;
        }
        std::vector<double> d;
        std::vector<std::int64_t> iv;
        for (const auto& e : *a) {
          if (s.type == ParamType::IntArray && !e.is_integer())
            return bad_type("an array containing " + describe(e));
          if (!e.is_number()) return bad_type("an array containing " + describe(e));
          const double x = e.is_integer() ? static_cast<double>(*e.value<std::int64_t>()) : *e.value<double>();
          if (!check_range(x)) return std::nullopt;
          d.push_back(x);
          if (e.is_integer()) iv.push_back(*e.value<std::int64_t>());
        }
        if (s.type == ParamType::IntArray) return iv;
        return d;
      }
    }
    return std::nullopt;
  }

  static std::string expected(const ParamSpec& s) {
    switch (s.type) {
      case ParamType::Bool: return "true or false";
      case ParamType::Int: return "an integer";
      case ParamType::Float: return "a number";
      case ParamType::String: return "a string";
      case ParamType::FloatArray: return "an array of numbers";
      case ParamType::IntArray: return "an array of integers";
      case ParamType::StringArray: return "an array of strings";
    }
    return "?";
  }
  static std::string range_text(const ParamSpec& s) {
    constexpr double unbounded = 9.0e18;  // int64 limits
    const bool has_lo = !std::isinf(s.min) && std::fabs(s.min) < unbounded;
    const bool has_hi = !std::isinf(s.max) && std::fabs(s.max) < unbounded;
    std::string lo = has_lo ? fmt::format("{} {}", s.min_exclusive ? ">" : ">=", s.min) : "";
    std::string hi = has_hi ? fmt::format("<= {}", s.max) : "";
    if (!lo.empty() && !hi.empty()) return lo + " and " + hi;
    return lo + hi;
  }
  static std::string describe(const toml::node& n) {
    std::ostringstream os;
    switch (n.type()) {
      case toml::node_type::string: os << "string \"" << shown(*n.value<std::string>()) << "\""; break;
      case toml::node_type::integer: os << "integer " << *n.value<std::int64_t>(); break;
      case toml::node_type::floating_point: os << "number " << *n.value<double>(); break;
      case toml::node_type::boolean: os << (*n.value<bool>() ? "true" : "false"); break;
      case toml::node_type::array: os << "an array"; break;
      case toml::node_type::table: os << "a table"; break;
      default: os << "a date/time"; break;
    }
    return os.str();
  }

  // Validates `tbl` against specs; extra_keys are accepted (consumed elsewhere). Missing
  // defaults are inserted into tbl (so the resolved scene shows them).
  std::map<std::string, ParamValue> validate(toml::table& tbl, const std::vector<ParamSpec>& specs,
                                             const std::set<std::string>& extra_keys, const std::string& label,
                                             int dim, std::map<std::string, std::string>* key_where) {
    std::map<std::string, ParamValue> out;
    std::set<std::string> known(extra_keys);
    for (const auto& s : specs) known.insert(s.name);
    for (auto&& [k, v] : tbl) {
      if (known.count(std::string(k.str()))) continue;
      std::vector<std::string> accepted;
      for (const auto& s : specs) accepted.push_back(s.name);
      for (const auto& e : extra_keys) accepted.push_back(e);
      error(where_key(k, &v), fmt::format("{}: unknown key '{}'; accepted keys: {}", label, shown(k.str()),
                                          fmt::join(accepted, ", ")));
    }
    for (const auto& s : specs) {
      toml::node* n = tbl.get(s.name);
      if (!n) {
        if (s.default_value) {
          out[s.name] = *s.default_value;
          insert(tbl, s.name, *s.default_value);
        } else if (!s.optional) {
          error(where(&tbl), fmt::format("{}: missing required key '{}' ({}{}{})", label, s.name, expected(s),
                                         s.unit.empty() ? "" : ", unit " + s.unit,
                                         s.doc.empty() ? "" : ": " + s.doc));
        }
        continue;
      }
      if (key_where) (*key_where)[s.name] = where(n);
      if (auto val = convert(*n, s, dim, label)) out[s.name] = *val;
    }
    return out;
  }

  static void insert(toml::table& tbl, const std::string& key, const ParamValue& v) {
    struct V {
      toml::table& t;
      const std::string& k;
      void operator()(bool b) const { t.insert_or_assign(k, b); }
      void operator()(std::int64_t i) const { t.insert_or_assign(k, i); }
      void operator()(double d) const { t.insert_or_assign(k, d); }
      void operator()(const std::string& s) const { t.insert_or_assign(k, s); }
      void operator()(const std::vector<double>& a) const {
        toml::array arr;
        for (double x : a) arr.push_back(x);
        t.insert_or_assign(k, std::move(arr));
      }
      void operator()(const std::vector<std::int64_t>& a) const {
        toml::array arr;
        for (auto x : a) arr.push_back(x);
        t.insert_or_assign(k, std::move(arr));
      }
      void operator()(const std::vector<std::string>& a) const {
        toml::array arr;
        for (const auto& x : a) arr.push_back(x);
        t.insert_or_assign(k, std::move(arr));
      }
    };
    std::visit(V{tbl, key}, v);
  }

  std::vector<Diagnostic> diags;
  std::map<const toml::node*, std::string> overrides_;

 private:
  std::string source_;
};

// --set section.key=value, section.N.key=value (N-th entry of [[section]]), or section.key for
// an array section that has exactly one entry.
void apply_override(toml::table& root, const std::string& text, Validator& val) {
  const std::string label = "--set " + shown(text);
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    val.error(label, "expected section.key=value");
    return;
  }
  const std::string path = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    parts.push_back(path.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  if (parts.size() < 2 || parts.size() > 3) {
    val.error(label, "expected section.key=value or section.N.key=value");
    return;
  }
  toml::table* tbl = nullptr;
  const std::string& section = parts[0];
  toml::node* sec = root.get(section);
  if (array_section(section, root)) {
    toml::array* arr = sec ? sec->as_array() : nullptr;
    if (!arr || arr->empty()) {
      val.error(label, fmt::format("the scene has no [[{}]] entry to override", section));
      return;
    }
    std::size_t index = 0;
    if (parts.size() == 3) {
      try {
        if (parts[1].empty() || parts[1].find_first_not_of("0123456789") != std::string::npos)
          throw std::invalid_argument("not a number");
        index = std::stoul(parts[1]);
      } catch (...) {
        val.error(label, fmt::format("'{}' is not an entry number of [[{}]]", shown(parts[1]), section));
        return;
      }
    } else if (arr->size() != 1) {
      val.error(label, fmt::format("the scene has {} [[{}]] entries: write {}.N.{}=... with N from 0",
                                   arr->size(), section, section, shown(parts.back())));
      return;
    }
    if (index >= arr->size() || !(*arr)[index].is_table()) {
      val.error(label, fmt::format("[[{}]] has no entry {} (it has {})", section, index, arr->size()));
      return;
    }
    tbl = (*arr)[index].as_table();
  } else {
    if (parts.size() != 2) {
      val.error(label, fmt::format("[{0}] is a single table: write {0}.key=value", shown(section)));
      return;
    }
    if (!sec) {
      sec = root.insert_or_assign(section, toml::table{}).first->second.as_table();
      val.overrides_[sec] = label;  // problems with a section the --set created point at the --set
    }
    tbl = sec->as_table();
    if (!tbl) {
      val.error(label, fmt::format("'{}' is not a table in the scene", shown(section)));
      return;
    }
  }
  // The value is read as one TOML value (a number, boolean, array, inline table, quoted string);
  // anything else on one line is taken as a bare string, so --set output.file=run1.h5 works.
  // More TOML after the value (a line break and another key or table) is refused, not dropped.
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    if (value.find_first_of("\r\n") != std::string::npos) {
      val.error(label, "the value is not TOML and spans several lines: give one TOML value (quote a string)");
      return;
    }
    parsed = toml::table{};
    parsed.insert("v", value);
  }
  if (parsed.size() != 1) {
    std::vector<std::string> more;
    for (auto&& [k, v] : parsed)
      if (k.str() != "v") more.push_back("'" + shown(k.str()) + "'");
    val.error(label, fmt::format("the value must be exactly one TOML value, but more TOML follows it (defining {}); "
                                 "quote a string that holds line breaks",
                                 fmt::join(more, ", ")));
    return;
  }
  auto [it, ok] = tbl->insert_or_assign(parts.back(), std::move(*parsed.get("v")));
  (void)ok;
  val.overrides_[&it->second] = label;
}

toml::table parse_scene(const std::string& text, const std::string& source_name) {
  try {
    return toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    throw SceneError({{fmt::format("{}:{}:{}", source_name, e.source().begin.line, e.source().begin.column),
                       fmt::format("TOML syntax error: {}", e.description())}});
  }
}

const std::vector<ParamSpec>& core_keys(const std::string& name) {
  for (const auto& cs : core_sections())
    if (cs.name == name) return cs.keys;
  throw std::logic_error("no core section " + name);
}

// The directories of [plugins] path, relative ones taken relative to the scene file.
std::vector<fs::path> plugin_dirs(toml::table& plugins, const std::string& source_name, Validator& val) {
  auto plug = val.validate(plugins, core_keys("plugins"), {}, "[plugins]", 3, nullptr);
  const fs::path scene_dir = fs::path(source_name).has_parent_path() ? fs::path(source_name).parent_path() : fs::path(".");
  std::vector<fs::path> dirs;
  if (plug.count("path"))
    for (const auto& p : std::get<std::vector<std::string>>(plug["path"])) {
      const fs::path pp(p);
      dirs.push_back(pp.is_absolute() ? pp : scene_dir / pp);
    }
  return dirs;
}

}  // namespace

Scene load_scene_text(const std::string& text, const std::string& source_name,
                      const std::vector<std::string>& overrides, const std::string& default_output) {
  Validator val(source_name);
  toml::table root = parse_scene(text, source_name);
  for (const auto& o : overrides) apply_override(root, o, val);

  Scene scene;
  scene.source = source_name;

  // ---- top level ----
  for (const auto& name : kArraySections) {  // [force] written for [[force]]: accept as one entry
    if (toml::node* n = root.get(name); n && n->is_table()) {
      toml::array arr;
      arr.push_back(std::move(*n->as_table()));
      root.insert_or_assign(name, std::move(arr));
    }
  }
  std::set<std::string> known_sections;
  for (const auto& cs : core_sections()) known_sections.insert(cs.name);
  for (const auto& s : kArraySections) known_sections.insert(s);
  for (const auto& s : kComponentTables) known_sections.insert(s);
  for (auto&& [k, v] : root) {
    const std::string name(k.str());
    if (!known_sections.count(name)) {
      val.error(val.where_key(k, &v), fmt::format("unknown section [{}]; sections are: {}", shown(name),
                                                  fmt::join(known_sections, ", ")));
      continue;
    }
    if (kArraySections.count(name) || (kTableOrArray.count(name) && v.is_array())) {
      const toml::array* arr = v.as_array();
      bool ok = arr != nullptr;
      if (arr)
        for (const auto& e : *arr) ok = ok && e.is_table();
      if (!ok) val.error(val.where(&v), fmt::format("'{}' must be written as [[{}]] tables", name, name));
    } else if (!v.is_table()) {
      val.error(val.where(&v), fmt::format("'{}' must be a table: [{}]", name, name));
    }
  }
  auto section = [&](const std::string& name) -> toml::table& {
    if (!root.get(name) || !root.get(name)->is_table()) root.insert_or_assign(name, toml::table{});
    return *root.get(name)->as_table();
  };

  auto sys = val.validate(section("system"), core_keys("system"), {}, "[system]", 3, nullptr);
  const int dim = sys.count("dimension") ? static_cast<int>(std::get<std::int64_t>(sys["dimension"])) : 3;
  auto& S = scene.settings;
  S.dimension = dim;
  if (sys.count("seed")) S.seed = static_cast<std::uint64_t>(std::get<std::int64_t>(sys["seed"]));

  if (root.get("box")) {
    toml::table& box = section("box");
    // periodic may be one bool or one per axis
    std::vector<bool> periodic(static_cast<std::size_t>(dim), true);
    if (toml::node* p = box.get("periodic")) {
      if (auto b = p->value_exact<bool>()) {
        periodic.assign(static_cast<std::size_t>(dim), *b);
      } else if (auto a = p->as_array(); a && a->size() == static_cast<std::size_t>(dim)) {
        for (std::size_t i = 0; i < a->size(); ++i) {
          if (auto b2 = (*a)[i].value_exact<bool>()) periodic[i] = *b2;
          else val.error(val.where(&(*a)[i]), "[box]: 'periodic' entries must be true or false");
        }
      } else {
        val.error(val.where(p), fmt::format("[box]: 'periodic' must be true/false or an array of {} bools", dim));
      }
    }
    std::vector<ParamSpec> box_keys{core_keys("box")[0]};
    auto b = val.validate(box, box_keys, {"periodic"}, "[box]", dim, nullptr);
    if (b.count("lengths")) S.box_lengths = std::get<std::vector<double>>(b["lengths"]);
    S.box_periodic = periodic;
    if (S.box_lengths)
      for (double L : *S.box_lengths)
        if (!(L > 0)) val.error(val.where(box.get("lengths")), "[box]: 'lengths' must be positive");
  } else {
    S.box_periodic.assign(static_cast<std::size_t>(dim), true);
  }

  auto out = val.validate(section("output"), core_keys("output"), {}, "[output]", dim, nullptr);
  S.output_file = out.count("file") ? std::get<std::string>(out["file"]) : default_output;
  if (!out.count("file")) section("output").insert_or_assign("file", default_output);
  if (out.count("trajectory_every"))
    S.trajectory_every = static_cast<std::uint64_t>(std::get<std::int64_t>(out["trajectory_every"]));
  if (out.count("velocities")) S.write_velocities = std::get<bool>(out["velocities"]);
  if (out.count("author")) S.author = std::get<std::string>(out["author"]);
  if (out.count("fields")) S.frame_fields = std::get<std::vector<std::string>>(out["fields"]);
  if (out.count("checkpoint_every"))
    S.checkpoint_every = static_cast<std::uint64_t>(std::get<std::int64_t>(out["checkpoint_every"]));
  if (out.count("checkpoint_seconds")) S.checkpoint_seconds = std::get<double>(out["checkpoint_seconds"]);
  if (out.count("checkpoint")) S.checkpoint_file = std::get<std::string>(out["checkpoint"]);
  else if (!S.output_file.empty()) S.checkpoint_file = checkpoint_name(S.output_file);

  auto run = val.validate(section("run"), core_keys("run"), {}, "[run]", dim, nullptr);
  if (run.count("steps")) S.steps = static_cast<std::uint64_t>(std::get<std::int64_t>(run["steps"]));
  if (run.count("threads")) S.threads = static_cast<int>(std::get<std::int64_t>(run["threads"]));
  if (run.count("balance")) S.balance_measured = std::get<std::string>(run["balance"]) == "measured";
  if (run.count("max_temperature")) S.max_temperature = std::get<double>(run["max_temperature"]);
  if (run.count("max_energy_drift")) S.max_energy_drift = std::get<double>(run["max_energy_drift"]);

  S.plugin_path = plugin_dirs(section("plugins"), source_name, val);
  scene.registry = std::make_shared<PluginRegistry>(PluginRegistry::default_search_path(S.plugin_path));

  // ---- components ----
  auto handle = [&](const std::string& sec, toml::table& tbl, const std::string& label_base) {
    const Kind kind = kind_of_section(sec);
    ComponentSpec spec;
    spec.kind = kind;
    spec.where = val.where(&tbl);
    toml::node* pn = tbl.get("plugin");
    if (!pn) {
      val.error(spec.where, fmt::format("{}: missing required key 'plugin' (the name of a {} plugin; "
                                        "`modmd plugins --kind {}` lists them)",
                                        label_base, describe_kind(kind), to_string(kind)));
      return;
    }
    auto pname = pn->value_exact<std::string>();
    if (!pname) {
      val.error(val.where(pn), fmt::format("{}: 'plugin' must be a string", label_base));
      return;
    }
    const std::string label = fmt::format("{} ({})", label_base, shown(*pname));
    spec.label = label;
    const PluginInfo* info = nullptr;
    try {
      info = &scene.registry->load(*pname);
    } catch (const PluginError& e) {
      std::string msg = fmt::format("{}: {}", label, e.what());
      if (scene.registry->available_names().size() > 0 && std::string(e.what()).rfind("no plugin", 0) == 0) {
        std::vector<std::string> same_kind;
        for (const auto& p : scene.registry->list_all().plugins)
          if (p.kind == kind) same_kind.push_back(p.name);
        msg += fmt::format("\n  available {} plugins: {}", describe_kind(kind),
                           same_kind.empty() ? std::string("none") : fmt::format("{}", fmt::join(same_kind, ", ")));
      }
      val.error(val.where(pn), msg);
      return;
    }
    const PluginManifest& m = *info->manifest;
    if (m.kind != kind) {
      auto article = [](const char* k) { return std::string(std::strchr("aeiou", k[0]) ? "an " : "a ") + k; };
      val.error(val.where(pn), fmt::format("{}: '{}' is {} plugin, not {} plugin (it belongs in [{}])", label, shown(*pname),
                                           article(describe_kind(m.kind)), article(describe_kind(kind)),
                                           to_string(m.kind)));
      return;
    }
    if ((dim == 2 && !m.make2) || (dim == 3 && !m.make3)) {
      val.error(val.where(pn), fmt::format("{}: '{}' does not support dimension {} ([system] dimension)", label,
                                           shown(*pname), dim));
      return;
    }
    std::set<std::string> extra{"plugin"};
    std::vector<ParamSpec> specs = m.params;
    if (kind == Kind::Analyzer) {
      extra.insert("every");
      toml::node* ev = tbl.get("every");
      ParamSpec every = analyzer_every_param();
      if (ev) {
        if (auto v = val.convert(*ev, every, dim, label)) spec.every = static_cast<std::uint64_t>(std::get<std::int64_t>(*v));
      } else {
        spec.every = default_analyzer_every;
        tbl.insert_or_assign("every", default_analyzer_every);
      }
    }
    spec.plugin = info;
    std::map<std::string, std::string> key_where;
    auto values = val.validate(tbl, specs, extra, label, dim, &key_where);
    spec.params = Params(label, std::move(values), dim);
    spec.key_where = std::move(key_where);
    scene.components.push_back(std::move(spec));
  };
  // fixed order of kinds: initializers, neighbours, forces, integrator, thermostat, analyzers
  for (const std::string sec : {"init", "neighbours", "force", "integrator", "thermostat", "analyzer"}) {
    toml::node* n = root.get(sec);
    if (!n) continue;
    if (array_section(sec, root)) {
      if (!n->is_array()) continue;
      std::size_t i = 0;
      for (auto& e : *n->as_array()) {
        if (e.is_table()) handle(sec, *e.as_table(), fmt::format("{}[{}]", sec, i));
        ++i;
      }
    } else if (n->is_table()) {
      handle(sec, *n->as_table(), "[" + sec + "]");
    }
  }
  if (S.steps > 0 && !scene.find(Kind::Integrator))
    val.error(val.where(section("run").get("steps"), source_name),
              fmt::format("[run] steps = {} needs an [integrator] section (`modmd plugins --kind "
                                       "integrator` lists them)",
                                       S.steps));

  if (!val.diags.empty()) throw SceneError(std::move(val.diags));
  std::ostringstream os;
  os << root;
  scene.resolved_toml = os.str() + "\n";
  return scene;
}

Scene load_scene_file(const fs::path& file, const std::vector<std::string>& overrides) {
  const std::string stem = file.stem().string();
  return load_scene_text(read_scene_file(file), file.string(), overrides, stem + ".h5");
}

std::vector<fs::path> scene_plugin_path(const fs::path& file) {
  const std::string source = file.string();
  toml::table root = parse_scene(read_scene_file(file), source);
  Validator val(source);
  toml::table none;
  toml::node* plugins = root.get("plugins");
  if (plugins && !plugins->is_table()) throw SceneError({{val.where(plugins), "'plugins' must be a table: [plugins]"}});
  auto dirs = plugin_dirs(plugins ? *plugins->as_table() : none, source, val);
  if (!val.diags.empty()) throw SceneError(std::move(val.diags));
  return dirs;
}

std::string read_scene_file(const fs::path& file) {
  try {
    return read_input_file(file, max_scene_bytes);
  } catch (const std::runtime_error& e) {
    throw SceneError({{file.string(), fmt::format("cannot read the scene file: {}", e.what())}});
  }
}

}  // namespace modmd
