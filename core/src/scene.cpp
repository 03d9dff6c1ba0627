// Scene loading: TOML text -> overrides -> validation against the core's and every named
// plugin's schema -> resolved scene. Every problem found is collected (with file:line:column)
// and reported together. The core's sections are read by the loaders of the section table
// (core_sections()), then the component sections by one loader for all kinds.
#include "modmd/scene.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <type_traits>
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

const ParamSpec& analyzer_every() {
  static const ParamSpec every =
      param_int("every", default_analyzer_every, "sample every N steps (step 0 included)", 1);
  return every;
}

std::string checkpoint_name(const std::string& output_file) {
  fs::path p(output_file);
  std::string stem = p.filename().string();
  if (p.extension() == ".h5") stem = p.stem().string();
  return (p.parent_path() / (stem + ".ckpt.h5")).string();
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

// The component sections, in the order their components are loaded (and run: initializers,
// neighbours, forces, integrator, thermostats, analyzers). A Table section is one [table], an
// Array section [[tables]] ([force] written for [[force]] is taken as its one entry), and
// TableOrArray either ([thermostat] or [[thermostat]]: several velocity modifiers, e.g. a
// thermostat and drift removal, applied in scene order).
enum class Form { Table, Array, TableOrArray };
struct ComponentSection {
  const char* name;
  Kind kind;
  Form form;
};
constexpr ComponentSection kComponentSections[] = {
    {"init", Kind::Initializer, Form::Array},   {"neighbours", Kind::NeighbourFinder, Form::Table},
    {"force", Kind::Force, Form::Array},        {"integrator", Kind::Integrator, Form::Table},
    {"thermostat", Kind::Thermostat, Form::TableOrArray}, {"analyzer", Kind::Analyzer, Form::Array}};

const ComponentSection* component_section(const std::string& name) {
  for (const auto& c : kComponentSections)
    if (name == c.name) return &c;
  return nullptr;
}
// Whether the section `name` is (here) written as [[tables]].
bool array_section(const std::string& name, const toml::table& root) {
  const ComponentSection* c = component_section(name);
  if (!c) return false;
  const toml::node* n = root.get(name);
  return c->form == Form::Array || (c->form == Form::TableOrArray && n && n->is_array());
}

std::string describe_node(const toml::node& n) {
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
std::string expected(const ParamSpec& s) {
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
std::string range_text(const ParamSpec& s) {
  constexpr double unbounded = 9.0e18;  // int64 limits
  const bool has_lo = !std::isinf(s.min) && std::fabs(s.min) < unbounded;
  const bool has_hi = !std::isinf(s.max) && std::fabs(s.max) < unbounded;
  std::string lo = has_lo ? fmt::format("{} {}", s.min_exclusive ? ">" : ">=", s.min) : "";
  std::string hi = has_hi ? fmt::format("<= {}", s.max) : "";
  if (!lo.empty() && !hi.empty()) return lo + " and " + hi;
  return lo + hi;
}
double number_of(const toml::node& n) {
  return n.is_integer() ? static_cast<double>(*n.value<std::int64_t>()) : *n.value<double>();
}
// " (did you mean 'x'?)" when x in `accepted` is close to `typed`, else "".
std::string did_you_mean(const std::string& typed, const std::vector<std::string>& accepted,
                         const char* open = "'", const char* close = "'") {
  const auto m = closest_match(typed, accepted);
  return m ? fmt::format(" (did you mean {}{}{}?)", open, *m, close) : std::string();
}

template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};
struct InsertValue {
  toml::table& t;
  const std::string& k;
  template <class T>
  void operator()(const T& x) const {
    if constexpr (IsVector<T>::value) {
      toml::array arr;
      for (const auto& e : x) arr.push_back(e);
      t.insert_or_assign(k, std::move(arr));
    } else {
      t.insert_or_assign(k, x);
    }
  }
};
void insert_value(toml::table& tbl, const std::string& key, const ParamValue& v) { std::visit(InsertValue{tbl, key}, v); }

class Validator {
 public:
  explicit Validator(std::string source) : source_(std::move(source)) {}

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
  // Problems with `n` are reported at `label` (the --set option that wrote it).
  void attribute(const toml::node* n, std::string label) { overrides_[n] = std::move(label); }

  // Converts one TOML value to the spec's type; appends a diagnostic and returns nullopt if it
  // does not fit.
  std::optional<ParamValue> convert(const toml::node& n, const ParamSpec& s, int dim, const std::string& label) {
    const Check c{*this, s, where(&n), label, dim};
    switch (s.type) {
      case ParamType::Bool:
        if (auto b = n.value_exact<bool>()) return *b;
        break;
      case ParamType::Int:
        if (auto i = n.value_exact<std::int64_t>()) return c.in_range(static_cast<double>(*i)) ? value(*i) : none;
        break;
      case ParamType::Float:
        if (n.is_number()) return c.in_range(number_of(n)) ? value(number_of(n)) : none;
        break;
      case ParamType::String:
        if (auto str = n.value_exact<std::string>()) return c.allowed(*str) ? value(*str) : none;
        break;
      case ParamType::StringArray: return convert_strings(n, c);
      case ParamType::FloatArray:
      case ParamType::IntArray: return convert_numbers(n, c);
    }
    return c.bad_type(describe_node(n));
  }

  // Validates `tbl` against specs; extra_keys are accepted (consumed elsewhere). Missing
  // defaults are inserted into tbl (so the resolved scene shows them).
  std::map<std::string, ParamValue> validate(toml::table& tbl, const std::vector<ParamSpec>& specs,
                                             const std::set<std::string>& extra_keys, const std::string& label,
                                             int dim, std::map<std::string, std::string>* key_where) {
    check_keys(tbl, specs, extra_keys, label);
    std::map<std::string, ParamValue> out;
    for (const auto& s : specs) {
      if (!s.removed.empty()) continue;
      toml::node* n = tbl.get(s.name);
      if (!n) {
        if (s.default_value) {
          out[s.name] = *s.default_value;
          insert_value(tbl, s.name, *s.default_value);
        } else if (!s.optional) {
          error(where(&tbl), fmt::format("{}: missing required key '{}' ({}{}{})", label, s.name, expected(s),
                                         s.unit.empty() ? "" : ", unit " + s.unit, s.doc.empty() ? "" : ": " + s.doc));
        }
        continue;
      }
      if (key_where) (*key_where)[s.name] = where(n);
      if (auto val = convert(*n, s, dim, label)) out[s.name] = *val;
    }
    return out;
  }

  std::vector<Diagnostic> diags;

 private:
  // What convert() checks of one value against one spec; each check reports what it refuses.
  struct Check {
    Validator& v;
    const ParamSpec& s;
    std::string w, label;
    int dim;
    bool array() const { return s.type == ParamType::FloatArray || s.type == ParamType::IntArray; }
    std::nullopt_t bad_type(const std::string& got) const {
      v.error(w, fmt::format("{}: '{}' must be {}, got {}", label, s.name, expected(s), got));
      return std::nullopt;
    }
    bool in_range(double x) const {
      if (std::isnan(x) || (std::isinf(x) && !s.infinite)) {
        const char* want = !s.infinite ? "finite" : array() ? "numbers" : "a number";
        v.error(w, fmt::format("{}: '{}'{} must be {}, got {}", label, s.name, array() ? " entries" : "", want, x));
        return false;
      }
      const bool lo_ok = s.min_exclusive ? x > s.min : x >= s.min;
      if (!lo_ok || x > s.max) {
        v.error(w, fmt::format("{}: '{}' = {} is out of range: allowed {}", label, s.name, x, range_text(s)));
        return false;
      }
      return true;
    }
    bool length_ok(std::size_t len) const {
      const int want = s.length < 0 ? dim : s.length;
      if (want > 0 && len != static_cast<std::size_t>(want)) {
        v.error(w, fmt::format("{}: '{}' must have {} entries{}, got {}", label, s.name, want,
                               s.length < 0 ? " (one per dimension)" : "", len));
        return false;
      }
      return true;
    }
    bool allowed(const std::string& str) const {
      if (s.choices.empty() || std::find(s.choices.begin(), s.choices.end(), str) != s.choices.end()) return true;
      v.error(w, fmt::format("{}: '{}' = \"{}\" is not allowed; choose one of: {}", label, s.name, shown(str),
                             fmt::join(s.choices, ", ")));
      return false;
    }
  };
  static constexpr std::nullopt_t none = std::nullopt;
  template <class T>
  static std::optional<ParamValue> value(T x) {
    return ParamValue(std::move(x));
  }

  std::optional<ParamValue> convert_strings(const toml::node& n, const Check& c) {
    const toml::array* a = n.as_array();
    if (!a) return c.bad_type(describe_node(n));
    if (!c.length_ok(a->size())) return std::nullopt;
    std::vector<std::string> out;
    for (const auto& e : *a) {
      if (!e.is_string()) return c.bad_type("an array containing " + describe_node(e));
      out.push_back(*e.value<std::string>());
    }
    return out;
  }
  std::optional<ParamValue> convert_numbers(const toml::node& n, const Check& c) {
    const toml::array* a = n.as_array();
    if (!a) return c.bad_type(describe_node(n));
    if (!c.length_ok(a->size())) return std::nullopt;
    const bool integers = c.s.type == ParamType::IntArray;
    std::vector<double> d;
    std::vector<std::int64_t> iv;
    for (const auto& e : *a) {
      if ((integers && !e.is_integer()) || !e.is_number()) return c.bad_type("an array containing " + describe_node(e));
      if (!c.in_range(number_of(e))) return std::nullopt;
      d.push_back(number_of(e));
      if (e.is_integer()) iv.push_back(*e.value<std::int64_t>());
    }
    if (integers) return iv;
    return d;
  }

  // Every key of tbl must be a spec's or an extra key; a removed key says what replaces it.
  void check_keys(const toml::table& tbl, const std::vector<ParamSpec>& specs, const std::set<std::string>& extra_keys,
                  const std::string& label) {
    std::vector<std::string> accepted;
    for (const auto& s : specs)
      if (s.removed.empty()) accepted.push_back(s.name);
    for (const auto& e : extra_keys) accepted.push_back(e);
    for (auto&& [k, v] : tbl) {
      const std::string key(k.str());
      if (std::find(accepted.begin(), accepted.end(), key) != accepted.end()) continue;
      const auto removed = std::find_if(specs.begin(), specs.end(),
                                        [&](const ParamSpec& s) { return s.name == key && !s.removed.empty(); });
      if (removed != specs.end())
        error(where_key(k, &v), fmt::format("{}: '{}' is no longer accepted: {}", label, key, removed->removed));
      else
        error(where_key(k, &v), fmt::format("{}: unknown key '{}'{}; accepted keys: {}", label, shown(key),
                                            did_you_mean(key, accepted), fmt::join(accepted, ", ")));
    }
  }

  std::map<const toml::node*, std::string> overrides_;
  std::string source_;
};

// ---- --set section.key=value, section.N.key=value (N-th entry of [[section]]), or section.key
// for an array section that has exactly one entry.

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    parts.push_back(path.substr(start, dot - start));
    if (dot == std::string::npos) return parts;
    start = dot + 1;
  }
}

bool entry_number(const std::string& text, std::size_t& index) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) return false;
  try {
    index = std::stoul(text);
    return true;
  } catch (const std::out_of_range&) {
    return false;
  }
}

// The entry of [[section]] that section.N.key (or section.key with one entry) names.
toml::table* override_entry(toml::node* sec, const std::vector<std::string>& parts, const std::string& label,
                            Validator& val) {
  const std::string& section = parts[0];
  toml::array* arr = sec ? sec->as_array() : nullptr;
  if (!arr || arr->empty()) {
    val.error(label, fmt::format("the scene has no [[{}]] entry to override", section));
    return nullptr;
  }
  std::size_t index = 0;
  if (parts.size() == 3) {
    if (!entry_number(parts[1], index)) {
      val.error(label, fmt::format("'{}' is not an entry number of [[{}]]", shown(parts[1]), section));
      return nullptr;
    }
  } else if (arr->size() != 1) {
    val.error(label, fmt::format("the scene has {} [[{}]] entries: write {}.N.{}=... with N from 0", arr->size(),
                                 section, section, shown(parts.back())));
    return nullptr;
  }
  if (index >= arr->size() || !(*arr)[index].is_table()) {
    val.error(label, fmt::format("[[{}]] has no entry {} (it has {})", section, index, arr->size()));
    return nullptr;
  }
  return (*arr)[index].as_table();
}

// The table section.key=value writes into (a single table is created if the scene lacks it).
toml::table* override_table(toml::table& root, const std::vector<std::string>& parts, const std::string& label,
                            Validator& val) {
  const std::string& section = parts[0];
  toml::node* sec = root.get(section);
  if (array_section(section, root)) return override_entry(sec, parts, label, val);
  if (parts.size() != 2) {
    val.error(label, fmt::format("[{0}] is a single table: write {0}.key=value", shown(section)));
    return nullptr;
  }
  if (!sec) {
    sec = root.insert_or_assign(section, toml::table{}).first->second.as_table();
    val.attribute(sec, label);  // problems with a section the --set created point at the --set
  }
  if (!sec->is_table()) val.error(label, fmt::format("'{}' is not a table in the scene", shown(section)));
  return sec->as_table();
}

// The value is read as one TOML value (a number, boolean, array, inline table, quoted string);
// anything else on one line is taken as a bare string, so --set output.file=run1.h5 works.
// More TOML after the value (a line break and another key or table) is refused, not dropped.
// Returns a table whose key "v" holds the value.
std::optional<toml::table> override_value(const std::string& value, const std::string& label, Validator& val) {
  toml::table parsed;
  std::string doc = "v = ";
  doc += value;
  try {
    parsed = toml::parse(doc);
  } catch (const toml::parse_error&) {
    if (value.find_first_of("\r\n") != std::string::npos) {
      val.error(label, "the value is not TOML and spans several lines: give one TOML value (quote a string)");
      return std::nullopt;
    }
    parsed = toml::table{};
    parsed.insert("v", value);
  }
  if (parsed.size() == 1) return parsed;
  std::vector<std::string> more;
  for (auto&& [k, v] : parsed)
    if (k.str() != "v") more.push_back(fmt::format("'{}'", shown(k.str())));
  val.error(label, fmt::format("the value must be exactly one TOML value, but more TOML follows it (defining {}); "
                               "quote a string that holds line breaks",
                               fmt::join(more, ", ")));
  return std::nullopt;
}

void apply_override(toml::table& root, const std::string& text, Validator& val) {
  const std::string label = "--set " + shown(text);
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    val.error(label, "expected section.key=value");
    return;
  }
  const std::vector<std::string> parts = split_path(text.substr(0, eq));
  if (parts.size() < 2 || parts.size() > 3) {
    val.error(label, "expected section.key=value or section.N.key=value");
    return;
  }
  toml::table* tbl = override_table(root, parts, label, val);
  if (!tbl) return;
  auto parsed = override_value(text.substr(eq + 1), label, val);
  if (!parsed) return;
  auto it = tbl->insert_or_assign(parts.back(), std::move(*parsed->get("v"))).first;
  val.attribute(&it->second, label);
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
const ParamSpec& core_key(const std::string& section, const std::string& name) {
  for (const auto& k : core_keys(section))
    if (k.name == name) return k;
  throw std::logic_error("no core key " + section + "." + name);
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

// What the section loaders share while a scene is loaded.
struct SceneLoad {
  Validator& val;
  toml::table& root;
  Scene& scene;
  const std::string& default_output;
  int dim = 3;  // [system] dimension, once its loader ran

  // The table of section `name`, created empty if the scene has none.
  toml::table& section(const std::string& name) {
    if (!root.get(name) || !root.get(name)->is_table()) root.insert_or_assign(name, toml::table{});
    return *root.get(name)->as_table();
  }
  // Section `name` validated against its keys in the section table, defaults filled in.
  Params validated(const std::string& name, int dimension) {
    const std::string label = "[" + name + "]";
    return Params(label, val.validate(section(name), core_keys(name), {}, label, dimension, nullptr), dimension);
  }
};

namespace {

std::uint64_t count(const Params& p, const std::string& key) { return static_cast<std::uint64_t>(p.integer(key)); }

// ---- the core sections: one function for the keys, one that reads them into the scene ------

std::vector<ParamSpec> system_keys() {
  return {param_int("dimension", 3, "spatial dimension: 2 or 3", 2, 3),
          param_int("seed", 12345, "seed of all random streams; each component derives its own stream from it", 0)};
}
void load_system(SceneLoad& c) {
  const Params sys = c.validated("system", 3);
  auto& S = c.scene.settings;
  c.dim = sys.has("dimension") ? static_cast<int>(sys.integer("dimension")) : 3;
  S.dimension = c.dim;
  if (sys.has("seed")) S.seed = count(sys, "seed");
}

std::vector<ParamSpec> box_keys() {
  return {param_floats("lengths", std::nullopt, "length", "box edge lengths L_x, L_y[, L_z]", -1),
          param_bool("periodic", true, "periodic boundaries: one bool for all axes or one per axis")};
}
// [box] periodic: one bool for all axes or one per axis (read here, not by the schema, which
// has one type per key).
std::vector<bool> box_periodic(const toml::table& box, int dim, Validator& val) {
  std::vector<bool> periodic(static_cast<std::size_t>(dim), true);
  const toml::node* p = box.get("periodic");
  if (!p) return periodic;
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
  return periodic;
}
void load_box(SceneLoad& c) {
  auto& S = c.scene.settings;
  if (!c.root.get("box")) {
    S.box_periodic.assign(static_cast<std::size_t>(c.dim), true);
    return;
  }
  toml::table& box = c.section("box");
  S.box_periodic = box_periodic(box, c.dim, c.val);
  auto b = c.val.validate(box, {core_key("box", "lengths")}, {"periodic"}, "[box]", c.dim, nullptr);
  if (b.count("lengths")) S.box_lengths = std::get<std::vector<double>>(b["lengths"]);
  if (S.box_lengths)
    for (double L : *S.box_lengths)
      if (!(L > 0)) c.val.error(c.val.where(box.get("lengths")), "[box]: 'lengths' must be positive");
}

std::vector<ParamSpec> output_keys() {
  return {optional_param(param_string(
              "file", std::nullopt, "output file (default: the scene's name with .h5, in the working directory)")),
          param_int("trajectory_every", 0, "write a trajectory frame every N steps (0: none)", 0),
          param_bool("velocities", true, "write velocities with each trajectory frame"),
          param_string("author", "modmd user", "recorded in /h5md/author"),
          param_int("checkpoint_every", 0, "write a checkpoint every N steps (0: none; see docs/reliability.md)", 0),
          param_float("checkpoint_seconds", 0.0, "s",
                      "also write a checkpoint when this much wall time passed since the last (0: off)", 0.0),
          param_strings_fields(),
          param_string("units", "reduced",
                       "the trajectory's units: reduced (as simulated; no unit attributes), argon (sigma = "
                       "0.3405 nm, epsilon/k_B = 119.8 K, m = 39.948 u) or custom (unit_scales): positions, "
                       "radii and box in nm, times in ps, velocities in nm/ps, with H5MD unit attributes "
                       "(MDAnalysis reads them; docs/pipeline.md)",
                       {"reduced", "argon", "custom"}),
          optional_param(positive(param_floats("unit_scales", std::nullopt, "",
                                               "units = \"custom\": [sigma in nm, epsilon in kJ/mol, mass in u]",
                                               3))),
          optional_param(param_string("checkpoint", std::nullopt,
                                      "checkpoint file (default: the output file's name with .ckpt.h5; "
                                      "the previous one is kept as .ckpt.prev.h5)"))};
}
// [output] units and unit_scales: which physical units the trajectory is written in, if any.
std::optional<PhysicalUnits> output_units(SceneLoad& c, const Params& out) {
  const std::string name = out.has("units") ? out.string("units") : "reduced";
  const toml::table& section = c.section("output");
  if (name == "custom" && !out.has("unit_scales")) {
    c.val.error(c.val.where(section.get("units")),
                "[output]: 'units' = \"custom\" needs 'unit_scales' = [sigma in nm, epsilon in kJ/mol, mass in u]");
    return std::nullopt;
  }
  if (name != "custom" && out.has("unit_scales"))
    c.val.error(c.val.where(section.get("unit_scales")),
                fmt::format("[output]: 'unit_scales' is used only with units = \"custom\" (units is \"{}\")", name));
  if (name == "argon") return argon_units();
  if (name == "custom") return custom_units(out.numbers("unit_scales"));
  return std::nullopt;
}

void load_output(SceneLoad& c) {
  const Params out = c.validated("output", c.dim);
  auto& S = c.scene.settings;
  S.output_file = out.has("file") ? out.string("file") : c.default_output;
  if (!out.has("file")) c.section("output").insert_or_assign("file", c.default_output);
  if (out.has("trajectory_every")) S.trajectory_every = count(out, "trajectory_every");
  if (out.has("velocities")) S.write_velocities = out.boolean("velocities");
  if (out.has("author")) S.author = out.string("author");
  if (out.has("fields")) S.frame_fields = out.strings("fields");
  S.units = output_units(c, out);
  if (out.has("checkpoint_every")) S.checkpoint_every = count(out, "checkpoint_every");
  if (out.has("checkpoint_seconds")) S.checkpoint_seconds = out.number("checkpoint_seconds");
  if (out.has("checkpoint")) S.checkpoint_file = out.string("checkpoint");
  else if (!S.output_file.empty()) S.checkpoint_file = checkpoint_name(S.output_file);
}

std::vector<ParamSpec> run_keys() {
  return {param_int("steps", std::nullopt, "number of steps; 0 evaluates and samples the initial state only", 0),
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
                      0.0)};
}
void load_run(SceneLoad& c) {
  const Params run = c.validated("run", c.dim);
  auto& S = c.scene.settings;
  if (run.has("steps")) S.steps = count(run, "steps");
  if (run.has("threads")) S.threads = static_cast<int>(run.integer("threads"));
  if (run.has("balance")) S.balance_measured = run.string("balance") == "measured";
  if (run.has("max_temperature")) S.max_temperature = run.number("max_temperature");
  if (run.has("max_energy_drift")) S.max_energy_drift = run.number("max_energy_drift");
}

std::vector<ParamSpec> plugins_keys() {
  ParamSpec p;
  p.name = "path";
  p.type = ParamType::StringArray;
  p.default_value = std::vector<std::string>{};
  p.doc = "directories searched for modmd-<name>.so, relative to the scene file";
  return {p};
}
void load_plugins(SceneLoad& c) {
  auto& S = c.scene.settings;
  S.plugin_path = plugin_dirs(c.section("plugins"), c.scene.source, c.val);
  c.scene.registry = std::make_shared<PluginRegistry>(PluginRegistry::default_search_path(S.plugin_path));
}

}  // namespace

// Loaded in this order: [system] first (the dimension the others need), [plugins] last (the
// registry the components need).
const std::vector<CoreSection>& core_sections() {
  static const std::vector<CoreSection> s{
      {"system", "the whole scene", system_keys(), load_system},
      {"box", "the simulation box, when no initializer sets it", box_keys(), load_box},
      {"output", "the H5MD output file", output_keys(), load_output},
      {"run", "the length of the run", run_keys(), load_run},
      {"plugins", "where to look for plugins besides the built-in directory and MODMD_PLUGIN_PATH", plugins_keys(),
       load_plugins}};
  return s;
}

namespace {

// ---- the scene's top level ------------------------------------------------------------------

// [force] written for [[force]] is taken as its one entry.
void arrays_from_single_tables(toml::table& root) {
  for (const auto& c : kComponentSections) {
    if (c.form != Form::Array) continue;
    if (toml::node* n = root.get(c.name); n && n->is_table()) {
      toml::array arr;
      arr.push_back(std::move(*n->as_table()));
      root.insert_or_assign(c.name, std::move(arr));
    }
  }
}

// Every top-level key must be a known section, written as a table or [[tables]] as it takes.
void check_sections(const toml::table& root, Validator& val) {
  std::set<std::string> known;
  for (const auto& cs : core_sections()) known.insert(cs.name);
  for (const auto& c : kComponentSections) known.insert(c.name);
  const std::vector<std::string> names(known.begin(), known.end());
  for (auto&& [k, v] : root) {
    const std::string name(k.str());
    if (!known.count(name)) {
      val.error(val.where_key(k, &v), fmt::format("unknown section [{}]{}; sections are: {}", shown(name),
                                                  did_you_mean(name, names, "[", "]"), fmt::join(known, ", ")));
    } else if (array_section(name, root)) {
      const toml::array* arr = v.as_array();
      const bool ok = arr && std::all_of(arr->begin(), arr->end(), [](const toml::node& e) { return e.is_table(); });
      if (!ok) val.error(val.where(&v), fmt::format("'{}' must be written as [[{}]] tables", name, name));
    } else if (!v.is_table()) {
      val.error(val.where(&v), fmt::format("'{}' must be a table: [{}]", name, name));
    }
  }
}

// ---- the component sections -----------------------------------------------------------------

std::string with_article(const char* kind) { return std::string(std::strchr("aeiou", kind[0]) ? "an " : "a ") + kind; }

// What an "unknown plugin" message adds: the plugins of the section's kind (the registry reads
// every plugin of the search path for this, each in a child process) and the closest name.
std::string unknown_plugin_note(const PluginRegistry& registry, Kind kind, const std::string& name) {
  std::vector<std::string> same_kind;
  for (const auto& p : registry.list_all().plugins)
    if (p.kind == kind) same_kind.push_back(p.name);
  std::string note = fmt::format("\n  available {} plugins: {}", describe_kind(kind),
                                 same_kind.empty() ? std::string("none") : fmt::format("{}", fmt::join(same_kind, ", ")));
  if (auto m = closest_match(name, same_kind)) note += fmt::format("\n  did you mean '{}'?", *m);
  return note;
}

// The plugin called `name`, loaded and checked against the section's kind and the scene's
// dimension; nullptr after reporting why not (at `where`, the table's plugin key).
const PluginInfo* component_plugin(SceneLoad& c, Kind kind, const std::string& name, const std::string& label,
                                   const std::string& where) {
  const PluginInfo* info = nullptr;
  try {
    info = &c.scene.registry->load(name);
  } catch (const PluginError& e) {
    std::string msg = fmt::format("{}: {}", label, e.what());
    if (!c.scene.registry->available_names().empty() && std::string(e.what()).rfind("no plugin", 0) == 0)
      msg += unknown_plugin_note(*c.scene.registry, kind, name);
    c.val.error(where, msg);
    return nullptr;
  }
  const PluginManifest& m = *info->manifest;
  if (m.kind != kind) {
    c.val.error(where, fmt::format("{}: '{}' is {} plugin, not {} plugin (it belongs in [{}])", label, shown(name),
                                   with_article(describe_kind(m.kind)), with_article(describe_kind(kind)),
                                   to_string(m.kind)));
    return nullptr;
  }
  if ((c.dim == 2 && !m.make2) || (c.dim == 3 && !m.make3)) {
    c.val.error(where, fmt::format("{}: '{}' does not support dimension {} ([system] dimension)", label, shown(name),
                                   c.dim));
    return nullptr;
  }
  return info;
}

// The `plugin` key of a component table; nullopt after reporting that it is missing or not a
// string.
std::optional<std::string> plugin_name(SceneLoad& c, Kind kind, const toml::table& tbl, const std::string& label_base) {
  const toml::node* pn = tbl.get("plugin");
  if (!pn) {
    c.val.error(c.val.where(&tbl), fmt::format("{}: missing required key 'plugin' (the name of a {} plugin; "
                                               "`modmd plugins --kind {}` lists them)",
                                               label_base, describe_kind(kind), to_string(kind)));
    return std::nullopt;
  }
  auto name = pn->value_exact<std::string>();
  if (!name) c.val.error(c.val.where(pn), fmt::format("{}: 'plugin' must be a string", label_base));
  return name;
}

// One component table: its plugin and the plugin's keys (and, for an analyzer, `every`).
void load_component(SceneLoad& c, Kind kind, toml::table& tbl, const std::string& label_base) {
  const auto name = plugin_name(c, kind, tbl, label_base);
  if (!name) return;
  ComponentSpec spec;
  spec.kind = kind;
  spec.where = c.val.where(&tbl);
  spec.label = fmt::format("{} ({})", label_base, shown(*name));
  spec.plugin = component_plugin(c, kind, *name, spec.label, c.val.where(tbl.get("plugin")));
  if (!spec.plugin) return;
  std::vector<ParamSpec> specs = spec.plugin->manifest->params;
  if (kind == Kind::Analyzer) specs.push_back(analyzer_every());
  auto values = c.val.validate(tbl, specs, {"plugin"}, spec.label, c.dim, &spec.key_where);
  if (kind == Kind::Analyzer) {
    if (auto it = values.find("every"); it != values.end()) spec.every = static_cast<std::uint64_t>(std::get<std::int64_t>(it->second));
    values.erase("every");
    spec.key_where.erase("every");
  }
  spec.params = Params(spec.label, std::move(values), c.dim);
  c.scene.components.push_back(std::move(spec));
}

void load_components(SceneLoad& c) {
  for (const auto& cs : kComponentSections) {
    toml::node* n = c.root.get(cs.name);
    if (!n) continue;
    if (array_section(cs.name, c.root)) {
      if (!n->is_array()) continue;
      std::size_t i = 0;
      for (auto& e : *n->as_array()) {
        if (e.is_table()) load_component(c, cs.kind, *e.as_table(), fmt::format("{}[{}]", cs.name, i));
        ++i;
      }
    } else if (n->is_table()) {
      load_component(c, cs.kind, *n->as_table(), fmt::format("[{}]", cs.name));
    }
  }
}

void check_integrator(SceneLoad& c) {
  const auto steps = c.scene.settings.steps;
  if (steps > 0 && !c.scene.find(Kind::Integrator))
    c.val.error(c.val.where(c.section("run").get("steps"), c.scene.source),
                fmt::format("[run] steps = {} needs an [integrator] section (`modmd plugins --kind integrator` lists "
                            "them)",
                            steps));
}

}  // namespace

Scene load_scene_text(const std::string& text, const std::string& source_name,
                      const std::vector<std::string>& overrides, const std::string& default_output) {
  Validator val(source_name);
  toml::table root = parse_scene(text, source_name);
  for (const auto& o : overrides) apply_override(root, o, val);
  Scene scene;
  scene.source = source_name;
  arrays_from_single_tables(root);
  check_sections(root, val);
  SceneLoad load{val, root, scene, default_output};
  for (const auto& cs : core_sections()) cs.load(load);
  load_components(load);
  check_integrator(load);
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
