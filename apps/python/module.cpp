// The Python module `modmd`: a scene loaded, run in steps and inspected from Python, on the
// core library as the CLI uses it (docs/python.md).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <memory>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <tuple>
#include <variant>
#include <vector>

#include <modmd/abi.hpp>
#include <modmd/error.hpp>
#include <modmd/scene.hpp>
#include <modmd/simulation.hpp>

namespace py = pybind11;

namespace modmd::python {
namespace {

// ---- SIGINT while run() has released the GIL ------------------------------------------------
// While any run() is in its step loop, SIGINT sets the core's stop flag (the run ends at the
// current step, as `modmd run` does) and is passed on to the handler it replaced (Python's, which
// then raises KeyboardInterrupt, or runs the user's handler, once run() is back in Python). With
// SIGINT at SIG_DFL or SIG_IGN nothing is replaced: the user chose what Ctrl-C does.
volatile std::sig_atomic_t g_stop = 0;
struct sigaction g_previous {};
extern "C" void on_sigint(int sig) {
  g_stop = 1;
  g_previous.sa_handler(sig);
}

class InterruptWatch {
 public:
  InterruptWatch() {
    std::lock_guard lock(mutex_);
    if (watchers_++ > 0) return;
    g_stop = 0;
    struct sigaction current {};
    sigaction(SIGINT, nullptr, &current);
    installed_ = !(current.sa_flags & SA_SIGINFO) && current.sa_handler != SIG_DFL && current.sa_handler != SIG_IGN;
    if (!installed_) return;
    g_previous = current;
    struct sigaction ours = current;
    ours.sa_handler = on_sigint;
    sigaction(SIGINT, &ours, nullptr);
  }
  ~InterruptWatch() {
    std::lock_guard lock(mutex_);
    if (--watchers_ > 0 || !installed_) return;
    sigaction(SIGINT, &g_previous, nullptr);
    installed_ = false;
  }
  InterruptWatch(const InterruptWatch&) = delete;
  InterruptWatch& operator=(const InterruptWatch&) = delete;

 private:
  static inline std::mutex mutex_;
  static inline int watchers_ = 0;
  static inline bool installed_ = false;
};

// After a run stopped by SIGINT: Python's handler runs here (in the main thread; the default
// raises KeyboardInterrupt). In another thread, where Python runs no handlers, run() raises
// KeyboardInterrupt itself.
bool in_main_thread() {
  const auto threading = py::module_::import("threading");
  return threading.attr("current_thread")().is(threading.attr("main_thread")());
}
void raise_interrupt() {
  if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  if (in_main_thread()) return;  // the user's handler chose not to raise
  PyErr_SetNone(PyExc_KeyboardInterrupt);
  throw py::error_already_set();
}

// ---- scenes ------------------------------------------------------------------------------
std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '\\' || c == '"') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

// A `set` value as the TOML text of `modmd run --set key=value`.
std::string toml_value(const py::handle& v) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) return py::str(v).cast<std::string>();
  if (py::isinstance<py::float_>(v)) return py::repr(v).cast<std::string>();
  if (py::isinstance<py::str>(v)) return toml_string(v.cast<std::string>());
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::vector<std::string> items;
    for (const auto& x : v) items.push_back(toml_value(x));
    return fmt::format("[{}]", fmt::join(items, ", "));
  }
  throw py::type_error(fmt::format("set: {} is not a number, bool, string or list of them",
                                   py::repr(v).cast<std::string>()));
}

std::vector<std::string> overrides(const py::dict& set) {
  std::vector<std::string> out;
  for (const auto& [k, v] : set) out.push_back(py::str(k).cast<std::string>() + "=" + toml_value(v));
  return out;
}

// A str with a line break is the scene's TOML text, anything else (str, os.PathLike) its file.
Scene load(const py::object& scene, const py::dict& set) {
  if (py::isinstance<py::str>(scene)) {
    const auto text = scene.cast<std::string>();
    if (text.find('\n') != std::string::npos) return load_scene_text(text, "<scene text>", overrides(set), "");
  }
  return load_scene_file(py::module_::import("os").attr("fspath")(scene).cast<std::string>(), overrides(set));
}

// ---- arrays in id order ----------------------------------------------------------------------
// Rows of `components` doubles per particle, from `data` (indexed by particle), in id order.
py::array_t<double> rows_by_id(const double* data, std::size_t components, const std::vector<std::uint32_t>& order,
                               bool matrix) {
  const auto n = static_cast<py::ssize_t>(order.size());
  py::array_t<double> out = matrix ? py::array_t<double>({n, static_cast<py::ssize_t>(components)})
                                   : py::array_t<double>(n);
  double* o = out.mutable_data();
  for (std::size_t r = 0; r < order.size(); ++r)
    for (std::size_t k = 0; k < components; ++k) o[r * components + k] = data[order[r] * components + k];
  return out;
}

template <class V>
py::array_t<double> vectors_by_id(const std::vector<V>& a, const std::vector<std::uint32_t>& order) {
  return rows_by_id(a.data()->data(), std::tuple_size_v<V>, order, true);
}

template <int D>
py::array_t<double> wrapped_positions_by_id(const Particles<D>& p, const Box<D>& box) {
  auto x = p.x;
  for (auto& xi : x) {
    IVec<D> uncounted{};
    box.wrap(xi, uncounted);
  }
  return vectors_by_id(x, p.id_order());
}

using InputArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// The rows of `value` (N x D, finite) written into `a` at the particles of those ids.
template <class V>
void set_vectors_by_id(std::vector<V>& a, const InputArray& value, const std::vector<std::uint32_t>& order,
                       const char* what) {
  constexpr auto D = static_cast<py::ssize_t>(std::tuple_size_v<V>);
  const auto n = static_cast<py::ssize_t>(order.size());
  if (value.ndim() != 2 || value.shape(0) != n || value.shape(1) != D)
    throw py::value_error(fmt::format("{}: expected an array of shape ({}, {}) (the particles in id order), got "
                                      "shape {}",
                                      what, n, D, py::str(value.attr("shape")).cast<std::string>()));
  const double* in = value.data();
  for (py::ssize_t i = 0; i < n * D; ++i)
    if (!std::isfinite(in[i]))
      throw py::value_error(fmt::format("{}: row {} (id order) is not finite", what, i / D));
  for (std::size_t r = 0; r < order.size(); ++r)
    for (std::size_t k = 0; k < a[0].size(); ++k) a[order[r]][k] = in[r * a[0].size() + k];
}

// ---- the Simulation class ----------------------------------------------------------------
using AnySimulation = std::variant<std::unique_ptr<Simulation<2>>, std::unique_ptr<Simulation<3>>>;

// f(simulation) for the scene's dimension.
template <class F>
decltype(auto) with_simulation(const AnySimulation& sim, F&& f) {
  return std::visit([&](const auto& s) -> decltype(auto) { return f(*s); }, sim);
}

class PySimulation {
 public:
  PySimulation(const py::object& scene, const py::dict& set, bool overwrite)
      : scene_(load(scene, set)), overwrite_(overwrite) {
    with_dimension(scene_, [&](auto d) {
      auto sim = std::make_unique<Simulation<d()>>(scene_);
      sim->initialize();
      sim_ = std::move(sim);
    });
  }

  void run(const std::optional<std::uint64_t>& steps) {
    check_idle();
    const std::uint64_t last = scene_.settings.steps;
    const std::uint64_t now = step();
    if (failed_) throw RunError(fmt::format("the run failed ({}); start a new Simulation", *failed_));
    if (ended_) throw py::value_error(fmt::format("the run has ended: it did its last step, {} ([run] steps)", last));
    if (steps && now + *steps > last)
      throw py::value_error(fmt::format("run({}) would go past step {}, the scene's [run] steps (now at step {}); "
                                        "give a larger [run] steps, e.g. set={{\"run.steps\": {}}}",
                                        *steps, last, now, now + *steps));
    RunOptions opts;
    opts.stop = &g_stop;
    opts.overwrite = overwrite_;
    opts.on_scalar = [this](const std::string& name, std::uint64_t, double, double value) {
      observables_[name] = value;
    };
    if (!analyzers_.empty()) opts.on_step = [this](std::uint64_t s) { call_analyzers(s); };
    if (steps) opts.until = now + *steps;
    RunSummary sum;
    try {
      FlagWhile running(running_);
      InterruptWatch watch;
      py::gil_scoped_release nogil;
      sum = with_simulation(sim_, [&](auto& sim) { return sim.run(opts); });
    } catch (const Refusal&) {  // nothing was written: a later run() may try again
      throw;
    } catch (const py::error_already_set&) {  // from an analyzer, after its step was done
      throw;
    } catch (const py::builtin_exception&) {  // what an analyzer returned, after its step was done
      throw;
    } catch (const std::exception& e) {
      failed_ = e.what();
      throw;
    }
    force_evaluations_ = sum.force_evaluations;
    ended_ = sum.steps == last && !sum.interrupted;
    if (sum.interrupted) raise_interrupt();
  }

  void add_analyzer(py::function fn, std::uint64_t every) {
    check_idle();
    if (every == 0) throw py::value_error("add_analyzer: every must be at least 1 (sample every N steps)");
    analyzers_.push_back({std::move(fn), every, std::nullopt});
  }

  std::uint64_t step() const {
    return with_simulation(sim_, [](const auto& sim) { return sim.step(); });
  }
  double time() const {
    return with_simulation(sim_, [](const auto& sim) { return sim.time(); });
  }

  // Wrapped into the box, as the frames are (the state is wrapped only at list builds).
  py::array_t<double> positions() const {
    check_readable();
    return with_simulation(sim_, [](auto& sim) { return wrapped_positions_by_id(sim.particles(), sim.box()); });
  }
  py::array_t<double> velocities() const {
    return vectors([](const auto& p) -> const auto& { return p.v; });
  }
  py::array_t<double> forces() const {
    return vectors([](const auto& p) -> const auto& { return p.f; });
  }
  void set_positions(const InputArray& x) {
    set_vectors(x, "positions", [](auto& p) -> auto& { return p.x; });
  }
  void set_velocities(const InputArray& v) {
    set_vectors(v, "velocities", [](auto& p) -> auto& { return p.v; });
  }

  py::array_t<std::int64_t> ids() const {
    check_readable();
    return with_simulation(sim_, [](auto& sim) {
      const auto& p = sim.particles();
      std::vector<std::int64_t> sorted(p.id.begin(), p.id.end());
      std::sort(sorted.begin(), sorted.end());
      return py::array_t<std::int64_t>(static_cast<py::ssize_t>(sorted.size()), sorted.data());
    });
  }

  py::array_t<double> field(const std::string& name) const {
    check_readable();
    return with_simulation(sim_, [&](auto& sim) {
      const auto& p = sim.particles();
      if (!p.has_field(name))
        throw py::key_error(fmt::format("no particle field '{}' in this scene (its fields: {})", name,
                                        fmt::join(p.field_names(), ", ")));
      const auto c = static_cast<std::size_t>(p.field_components(name));
      return rows_by_id(p.field(name).data(), c, p.id_order(), c > 1);
    });
  }

  py::dict box() const {
    check_readable();
    return with_simulation(sim_, [](auto& sim) {
      const auto& b = sim.box();
      py::dict d;
      d["lengths"] = py::array_t<double>(static_cast<py::ssize_t>(b.lengths().size()), b.lengths().data());
      d["periodic"] = py::tuple(py::cast(std::vector<bool>(b.periodic().begin(), b.periodic().end())));
      return d;
    });
  }

  const std::map<std::string, double>& observables() const { return observables_; }
  std::uint64_t force_evaluations() const { return force_evaluations_; }
  int dimension() const { return scene_.settings.dimension; }
  std::string output() const { return scene_.settings.output_file; }
  std::uint64_t last_step() const { return scene_.settings.steps; }

 private:
  // A flag set for a scope: run() marks the simulation running while its loop runs without
  // the GIL (another Python thread may not read or change it then), and an analyzer call.
  struct FlagWhile {
    std::atomic<bool>& flag;
    explicit FlagWhile(std::atomic<bool>& f) : flag(f) { flag = true; }
    ~FlagWhile() { flag = false; }
  };
  void check_idle() const {
    if (!running_) return;
    throw py::value_error(in_analyzer_ ? "an analyzer may read the simulation, not change or run it"
                                       : "the simulation is running (run() in another thread); wait for it to return");
  }
  // Reading is also allowed from an analyzer, while the step loop waits for it.
  void check_readable() const {
    if (!in_analyzer_) check_idle();
  }

  // A Python analyzer: fn(simulation) on the steps divisible by `every`, once each (a run that
  // goes on calls on_step for the step before its first again).
  struct PyAnalyzer {
    py::function fn;
    std::uint64_t every;
    std::optional<std::uint64_t> last;
  };
  // From RunOptions::on_step, without the GIL: O(analyzers) per step, the GIL only when one is due.
  void call_analyzers(std::uint64_t s) {
    for (auto& a : analyzers_) {
      if (s % a.every != 0 || (a.last && *a.last >= s)) continue;
      a.last = s;
      py::gil_scoped_acquire gil;
      FlagWhile calling(in_analyzer_);
      record(a.fn(py::cast(this, py::return_value_policy::reference)), s);
    }
  }
  // What an analyzer returned: a dict of numbers, each recorded as an observable.
  void record(const py::handle& result, std::uint64_t s) {
    if (!py::isinstance<py::dict>(result))
      throw py::type_error(fmt::format("step {}: an analyzer returned {}, not a dict of numbers", s,
                                       py::repr(result).cast<std::string>()));
    for (const auto& [k, v] : result.cast<py::dict>()) {
      const auto name = py::str(k).cast<std::string>();
      if (!py::isinstance<py::float_>(v) && !py::isinstance<py::int_>(v) &&
          !py::isinstance(v, py::module_::import("numpy").attr("number")))
        throw py::type_error(fmt::format("step {}: an analyzer returned {} for '{}', not a number", s,
                                         py::repr(v).cast<std::string>(), name));
      with_simulation(sim_, [&](auto& sim) { sim.record(name, v.cast<double>(), ""); });
    }
  }

  template <class Get>
  py::array_t<double> vectors(Get get) const {
    check_readable();
    return with_simulation(sim_, [&](auto& sim) {
      const auto& p = sim.particles();
      return vectors_by_id(get(p), p.id_order());
    });
  }

  template <class Get>
  void set_vectors(const InputArray& value, const char* what,
                   Get get) {
    check_idle();
    with_simulation(sim_, [&](auto& sim) {
      auto& p = sim.particles();
      set_vectors_by_id(get(p), value, p.id_order(), what);
      sim.state_changed();
    });
  }

  Scene scene_;
  bool overwrite_;  // an existing output file is replaced (`modmd run --overwrite`)
  AnySimulation sim_;
  std::map<std::string, double> observables_;
  std::uint64_t force_evaluations_ = 0;  // of the run so far, as of the last run() call
  std::vector<PyAnalyzer> analyzers_;
  std::atomic<bool> running_{false};
  std::atomic<bool> in_analyzer_{false};  // an analyzer is being called (the step loop waits for it)
  bool ended_ = false;                  // the last step ([run] steps) is done
  std::optional<std::string> failed_;  // why a run() failed: the state is not one to go on from
};

// ---- plugins -----------------------------------------------------------------------------
PluginRegistry registry_with(const std::vector<std::string>& plugin_path) {
  return PluginRegistry(PluginRegistry::default_search_path({plugin_path.begin(), plugin_path.end()}));
}

py::list plugins(const std::optional<std::string>& kind, const std::vector<std::string>& plugin_path) {
  const auto list = registry_with(plugin_path).list_all();
  py::list out;
  for (const auto& p : list.plugins) {
    if (kind && *kind != to_string(p.kind)) continue;
    py::list dims;
    if (p.dim2) dims.append(2);
    if (p.dim3) dims.append(3);
    py::dict d;
    d["name"] = p.name;
    d["kind"] = to_string(p.kind);
    d["dimensions"] = py::tuple(dims);
    d["version"] = p.version;
    d["description"] = p.description;
    d["file"] = p.file.string();
    out.append(d);
  }
  const auto warn = py::module_::import("warnings").attr("warn");
  for (const auto& f : list.failures) warn(f);
  return out;
}

}  // namespace
}  // namespace modmd::python

PYBIND11_MODULE(modmd, m) {
  using namespace modmd::python;
  namespace md = modmd;
  m.doc() = "modmd: molecular dynamics scenes run and inspected from Python (docs/python.md)";
  m.attr("__version__") = md::version_string();

  static py::exception<md::SceneError> scene_error(m, "SceneError", PyExc_ValueError);
  static py::exception<md::RunError> run_error(m, "RunError", PyExc_RuntimeError);
  static py::exception<md::PluginError> plugin_error(m, "PluginError", PyExc_LookupError);
  py::register_exception_translator([](std::exception_ptr e) {
    try {
      if (e) std::rethrow_exception(e);
    } catch (const md::SceneError& x) {
      std::string text;
      for (const auto& d : x.diagnostics) text += (text.empty() ? "" : "\n") + d.where + ": error: " + d.message;
      scene_error(text.c_str());
    } catch (const md::RunError& x) {
      run_error(x.what());
    } catch (const md::PluginError& x) {
      plugin_error(x.what());
    }
  });

  py::class_<PySimulation>(m, "Simulation",
                           "A scene bound to its components: Simulation(path_or_toml_text, set={...}).")
      .def(py::init<const py::object&, const py::dict&, bool>(), py::arg("scene"), py::arg("set") = py::dict(),
           py::kw_only(), py::arg("overwrite") = false)
      .def("run", &PySimulation::run, py::arg("steps") = py::none(),
           "Runs `steps` more steps (default: up to [run] steps), without the GIL.")
      .def("add_analyzer", &PySimulation::add_analyzer, py::arg("function"),
           py::arg("every") = static_cast<std::uint64_t>(md::default_analyzer_every),
           "function(simulation) -> dict of numbers, on every `every`-th step (step 0 included); the "
           "numbers go to the output as observables.")
      .def_property_readonly("step", &PySimulation::step)
      .def_property_readonly("time", &PySimulation::time)
      .def_property("positions", &PySimulation::positions, &PySimulation::set_positions)
      .def_property("velocities", &PySimulation::velocities, &PySimulation::set_velocities)
      .def_property_readonly("forces", &PySimulation::forces)
      .def_property_readonly("ids", &PySimulation::ids)
      .def("field", &PySimulation::field, py::arg("name"))
      .def_property_readonly("box", &PySimulation::box)
      .def_property_readonly("observables", &PySimulation::observables)
      .def_property_readonly("force_evaluations", &PySimulation::force_evaluations)
      .def_property_readonly("dimension", &PySimulation::dimension)
      .def_property_readonly("output", &PySimulation::output)
      .def_property_readonly("last_step", &PySimulation::last_step);

  m.def("plugins", &plugins, py::arg("kind") = py::none(), py::arg("plugin_path") = std::vector<std::string>{},
        "The plugins in the search path, as `modmd plugins` lists them.");
  m.def(
      "describe",
      [](const std::string& name, const std::vector<std::string>& plugin_path) {
        return md::describe(name, registry_with(plugin_path));
      },
      py::arg("name"), py::arg("plugin_path") = std::vector<std::string>{},
      "What `modmd describe NAME` prints.");
}
