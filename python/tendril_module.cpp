// The Python module `tendril` (pybind11) over the public C++ API (include/tendril/): scenes from
// files, text or dicts (a dict is the scene document, as in a YAML file), Model, State, the tasks,
// batches and sweeps. Arrays the engine owns come out as read-only numpy views (no copy) that keep
// their owner alive; the GIL is released during solves, batches and sweeps.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <functional>

#include <tendril/tendril.hpp>

namespace py = pybind11;
namespace td = tendril::api;
using namespace pybind11::literals;

namespace {

struct InputTag {};
struct SolveTag {};
struct UsageTag {};
struct InternalTag {};

// A read-only numpy view of doubles at `data` with the given shape and strides (in elements),
// kept alive by `owner`; an empty view points at a dummy (numpy wants an address).
py::array strided(const double* data, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides, py::handle owner) {
  static const double empty = 0;
  for (auto& s : strides) s *= py::ssize_t(sizeof(double));
  py::array a(py::dtype::of<double>(), std::move(shape), std::move(strides), data ? data : &empty, owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}
// row-major rows x cols; a vector; column-major rows x cols (W)
py::array view(const double* data, py::ssize_t rows, py::ssize_t cols, py::handle owner) {
  return strided(data, {rows, cols}, {cols, 1}, owner);
}
py::array view(const double* data, py::ssize_t n, py::handle owner) { return strided(data, {n}, {1}, owner); }
py::array view_colmajor(const double* data, py::ssize_t rows, py::ssize_t cols, py::handle owner) {
  return strided(data, {rows, cols}, {1, std::max<py::ssize_t>(rows, 1)}, owner);
}

// A block of a Result's W (column-major k x k) as a strided read-only view: 0 W_ea, 1 W_aa, 2 W_sa.
py::array block(py::object self, int which) {
  const td::Result& r = self.cast<const td::Result&>();
  const auto w = r.compliance();
  const py::ssize_t k = w.rows(), ne3 = 3 * r.n_effectors(), na = r.n_actuators(), ns = r.n_sensors();
  const py::ssize_t row0 = which == 0 ? 0 : which == 1 ? ne3 : ne3 + na, rows = which == 0 ? ne3 : which == 1 ? na : ns;
  if (k == 0)  // no step formed W: NaN of the block's shape, as the C++ blocks give
    return py::cast(which == 0 ? r.w_ea() : which == 1 ? r.w_aa() : r.w_sa());
  return strided(w.data() + row0 + ne3 * k, {rows, na}, {1, k}, self);
}

[[noreturn]] void input_error(const std::string& m) { throw td::Error(td::Error::Kind::Input, m); }

// An (n, 3) array of numbers, as float64 (converted; any other shape or a non-numeric dtype is an
// error naming the argument).
td::RowsX3 rows3(const py::handle& obj, const char* what) {
  py::array a = py::array::ensure(obj);
  if (!a) input_error(std::string(what) + ": expected an array of shape (n, 3)");
  if (a.dtype().kind() != 'f' && a.dtype().kind() != 'i' && a.dtype().kind() != 'u')
    input_error(std::string(what) + ": expected numbers, got dtype " + std::string(py::str(a.dtype())));
  if (a.ndim() == 1 && a.shape(0) == 3) a = a.attr("reshape")(1, 3);
  if (a.ndim() != 2 || a.shape(1) != 3)
    input_error(std::string(what) + ": expected shape (n, 3), got " + std::string(py::str(py::tuple(a.attr("shape")))));
  auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  td::RowsX3 out(d.shape(0), 3);
  std::copy(d.data(), d.data() + 3 * d.shape(0), out.data());
  return out;
}

td::TetsX4 tets4(const py::handle& obj) {
  py::array a = py::array::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(1) != 4) input_error("tets: expected an integer array of shape (m, 4)");
  if (a.dtype().kind() != 'i' && a.dtype().kind() != 'u') input_error("tets: expected integer node indices, got dtype " + std::string(py::str(a.dtype())));
  auto d = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
  td::TetsX4 out(d.shape(0), 4);
  for (py::ssize_t i = 0; i < 4 * d.shape(0); ++i) {
    const int64_t v = d.data()[i];
    if (v < 0 || v > INT32_MAX) input_error("tets: entry " + std::to_string(v) + " is not a node index");
    out.data()[i] = int32_t(v);
  }
  return out;
}

Eigen::VectorXd vector_of(const py::handle& obj, py::ssize_t n, const char* what) {
  py::array a = py::array::ensure(obj);
  if (!a || (a.dtype().kind() != 'f' && a.dtype().kind() != 'i' && a.dtype().kind() != 'u'))
    input_error(std::string(what) + ": expected a sequence of numbers");
  if (a.ndim() != 1 || a.shape(0) != n)
    input_error(std::string(what) + ": expected shape (" + std::to_string(n) + ",), got " + std::string(py::str(py::tuple(a.attr("shape")))));
  auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  return Eigen::Map<const Eigen::VectorXd>(d.data(), n);
}

// An actuator, effector or sensor given by name or index.
int index_of(const py::handle& h, int n, const std::function<int(const std::string&)>& by_name, const char* what) {
  if (py::isinstance<py::str>(h)) return by_name(h.cast<std::string>());
  if (py::isinstance<py::int_>(h) && !py::isinstance<py::bool_>(h)) {
    int overflow = 0;
    const long long i = PyLong_AsLongLongAndOverflow(h.ptr(), &overflow);
    if (overflow != 0 || i < 0 || i >= n)
      throw td::Error(td::Error::Kind::Usage, std::string(what) + " index " + std::string(py::str(h)) +
                                                  " out of range (the model has " + std::to_string(n) + ")");
    return int(i);
  }
  input_error(std::string(what) + ": give its name (str) or index (int), not " + std::string(py::str(h.get_type().attr("__name__"))));
}

td::Task task_of(const std::string& t) {
  if (t == "static") return td::Task::Static;
  if (t == "forward") return td::Task::Forward;
  if (t == "inverse") return td::Task::Inverse;
  if (t == "forward_kinematics") return td::Task::ForwardKinematics;
  if (t == "dynamic") return td::Task::Dynamic;
  input_error("task: '" + t + "' is not one of static, forward, inverse, forward_kinematics, dynamic");
}
const char* task_name(td::Task t) {
  static const char* names[] = {"static", "forward", "inverse", "forward_kinematics", "dynamic"};
  return names[int(t)];
}
td::Mode mode_of(const std::string& m) {
  if (m == "converged") return td::Mode::Converged;
  if (m == "steps") return td::Mode::Steps;
  input_error("mode: '" + m + "' is not one of converged, steps");
}

td::Scene scene_from_dict(const py::dict& d, const py::object& nodes, const py::object& tets, const py::object& regions,
                          const std::string& base_dir, const std::string& name) {
  // numpy arrays and scalars become lists and numbers; NaN and infinity are refused (JSON has none)
  const py::cpp_function plain([](py::handle o) -> py::object {
    if (py::hasattr(o, "tolist")) return o.attr("tolist")();
    throw py::type_error(std::string(py::str(o.get_type().attr("__name__"))) + " is not a scene value");
  });
  std::string text;
  try {
    text = py::str(py::module_::import("json").attr("dumps")(d, "allow_nan"_a = false, "default"_a = plain));
  } catch (py::error_already_set& e) {
    input_error(std::string("Scene.from_dict: the dict is not a scene document: ") + std::string(py::str(e.value())) +
                " (NaN and infinity have no JSON form: leave the key out instead)");
  }
  if (nodes.is_none() != tets.is_none()) input_error("Scene.from_dict: give both nodes and tets, or neither");
  if (nodes.is_none() && !regions.is_none()) input_error("Scene.from_dict: regions tag the tetrahedra of nodes and tets; give those too");
  if (nodes.is_none()) return td::Scene::parse(text, base_dir, name);
  std::vector<int32_t> reg;
  if (!regions.is_none()) {
    py::array a = py::array::ensure(regions);
    if (!a || a.ndim() != 1 || (a.dtype().kind() != 'i' && a.dtype().kind() != 'u'))
      input_error("regions: expected a 1-d sequence of integer tags, one per tetrahedron");
    auto d = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
    for (py::ssize_t i = 0; i < d.shape(0); ++i) {
      const int64_t v = d.data()[i];
      if (v < INT32_MIN || v > INT32_MAX) input_error("regions: tag " + std::to_string(v) + " is out of the 32-bit range");
      reg.push_back(int32_t(v));
    }
  }
  return td::Scene::parse(text, rows3(nodes, "nodes"), tets4(tets), reg, base_dir, name);
}

}  // namespace

PYBIND11_MODULE(tendril, m) {
  m.doc() = "Tendril: finite-element modeling and control of soft continuum robots (the C++ engine's Python module)";

  static py::exception<td::Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<InputTag> input(m, "InputError", error.ptr());
  static py::exception<SolveTag> solve(m, "SolveError", error.ptr());
  static py::exception<UsageTag> usage(m, "UsageError", error.ptr());
  static py::exception<InternalTag> internal(m, "InternalError", error.ptr());
  error.doc() = "Base of Tendril's errors; the message names the input at fault (file and line, scene field, argument).";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const td::Error& e) {
      switch (e.kind()) {
        case td::Error::Kind::Input: PyErr_SetString(input.ptr(), e.what()); return;
        case td::Error::Kind::Solve: PyErr_SetString(solve.ptr(), e.what()); return;
        case td::Error::Kind::Usage: PyErr_SetString(usage.ptr(), e.what()); return;
        case td::Error::Kind::Internal: PyErr_SetString(internal.ptr(), e.what()); return;
      }
    }
  });

  py::class_<td::Scene>(m, "Scene", "A validated scene: from a YAML file, YAML/JSON text, or a dict holding the scene document.")
      .def_static("load", &td::Scene::load, "path"_a, "Loads a YAML scene file (relative paths resolve against its directory).")
      .def_static("parse", py::overload_cast<const std::string&, const std::string&, const std::string&>(&td::Scene::parse),
                  "text"_a, "base_dir"_a = ".", "name"_a = "<scene>", "Parses scene text (YAML or JSON).")
      .def_static("from_dict", &scene_from_dict, "scene"_a, "nodes"_a = py::none(), "tets"_a = py::none(),
                  "regions"_a = py::none(), "base_dir"_a = ".", "name"_a = "<scene dict>",
                  "A scene from a dict with the keys of a scene file (docs/scene-format.md); with nodes (n, 3) and\n"
                  "tets (m, 4) the mesh comes from arrays and the dict has no 'mesh' key.")
      .def_property_readonly("name", &td::Scene::name)
      .def_property_readonly("task", [](const td::Scene& s) { return task_name(s.task()); })
      .def_property_readonly("mode", [](const td::Scene& s) { return s.mode() == td::Mode::Steps ? "steps" : "converged"; })
      .def_property_readonly("actuator_names", &td::Scene::actuator_names)
      .def_property_readonly("effector_names", &td::Scene::effector_names)
      .def_property_readonly("sensor_names", &td::Scene::sensor_names);

  py::class_<td::Model>(m, "Model", "The compiled robot: immutable, shared by any number of States.")
      .def(py::init<const td::Scene&>(), "scene"_a, py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("n_nodes", &td::Model::n_nodes)
      .def_property_readonly("n_tets", &td::Model::n_tets)
      .def_property_readonly("n_free", &td::Model::n_free)
      .def_property_readonly("n_actuators", &td::Model::n_actuators)
      .def_property_readonly("n_effectors", &td::Model::n_effectors)
      .def_property_readonly("n_sensors", &td::Model::n_sensors)
      .def_property_readonly("actuator_names", &td::Model::actuator_names)
      .def_property_readonly("effector_names", &td::Model::effector_names)
      .def_property_readonly("sensor_names", &td::Model::sensor_names)
      .def("actuator", &td::Model::actuator, "name"_a, "The index of an actuator by name.")
      .def("effector", &td::Model::effector, "name"_a)
      .def("sensor", &td::Model::sensor, "name"_a)
      .def_property_readonly(
          "rest_positions", [](py::object self) {
            const auto& mo = self.cast<const td::Model&>();
            return view(mo.rest_positions().data(), mo.n_nodes(), 3, self);
          }, "(n_nodes, 3) rest positions, a read-only view")
      .def_property_readonly("tets", [](const td::Model& mo) { return td::TetsX4(mo.tets()); }, "(n_tets, 4) node indices (engine order)")
      .def_property_readonly("total_mass", &td::Model::total_mass)
      .def_property_readonly("length_scale", &td::Model::length_scale)
      .def_property_readonly("task", [](const td::Model& mo) { return task_name(mo.task()); })
      .def_property_readonly("mode", [](const td::Model& mo) { return mo.mode() == td::Mode::Steps ? "steps" : "converged"; })
      .def("make_state", &td::Model::make_state, "A fresh State at rest.");

  py::class_<td::State>(m, "State", "One robot instance: its configuration and the solver's data. Keeps its Model alive.")
      .def(py::init<const td::Model&>(), "model"_a)
      .def_property_readonly("model", [](const td::State& s) { return s.model(); })
      .def_property_readonly(
          "displacement", [](py::object self) {
            const auto& s = self.cast<const td::State&>();
            return view(s.displacement().data(), s.model().n_nodes(), 3, self);
          }, "(n_nodes, 3) displacement from rest: a read-only view of the engine's unknown (no copy)")
      .def_property_readonly("positions", [](const td::State& s) { return s.positions(); }, "(n_nodes, 3) rest + displacement (a new array)")
      .def("set_displacement", [](td::State& s, const py::object& u) { s.set_displacement(rows3(u, "displacement")); }, "u"_a)
      .def_property_readonly(
          "lambda_", [](py::object self) {
            const auto& s = self.cast<const td::State&>();
            return view(s.lambda().data(), s.lambda().size(), self);
          }, "actuator multipliers (tension, pressure) of the last solve: a read-only view")
      .def("set_actuation", [](td::State& s, py::object a, double v) {
             const td::Model& mo = s.model();
             s.set_actuation(index_of(a, mo.n_actuators(), [&](const std::string& n) { return mo.actuator(n); }, "actuator"), v);
           }, "actuator"_a, "value"_a, "Imposes an actuator's value (its valueType) for the next solves; NaN: the scene's.")
      .def("set_goal", [](td::State& s, py::object e, const py::object& g) {
             const td::RowsX3 p = rows3(g, "goal");
             if (p.rows() != 1) input_error("goal: expected 3 numbers");
             const td::Model& mo = s.model();
             s.set_goal(index_of(e, mo.n_effectors(), [&](const std::string& n) { return mo.effector(n); }, "effector"),
                        {p(0, 0), p(0, 1), p(0, 2)});
           }, "effector"_a, "goal"_a)
      .def("set_sensor_length", [](td::State& s, py::object i, double l) {
             const td::Model& mo = s.model();
             s.set_sensor_length(index_of(i, mo.n_sensors(), [&](const std::string& n) { return mo.sensor(n); }, "sensor"), l);
           }, "sensor"_a, "length"_a)
      .def("clear_inputs", &td::State::clear_inputs)
      .def("reset", &td::State::reset, "Back to a fresh State at rest, without reallocating.");

  py::class_<td::Sample>(m, "Sample", "One goal, step or time step of a Result (views into it).")
      .def_property_readonly("effector", [](py::object self) {
        const auto e = self.cast<const td::Sample&>().effector();
        return view(e.data(), e.rows(), 3, self);
      })
      .def_property_readonly("goals", [](py::object self) {
        const auto e = self.cast<const td::Sample&>().goals();
        return view(e.data(), e.rows(), 3, self);
      })
      .def_property_readonly("lambda_", [](py::object self) { auto v = self.cast<const td::Sample&>().lambda(); return view(v.data(), v.size(), self); })
      .def_property_readonly("delta", [](py::object self) { auto v = self.cast<const td::Sample&>().delta(); return view(v.data(), v.size(), self); })
      .def_property_readonly("measure", [](py::object self) { auto v = self.cast<const td::Sample&>().measure(); return view(v.data(), v.size(), self); })
      .def_property_readonly("sensor", [](py::object self) { auto v = self.cast<const td::Sample&>().sensor(); return view(v.data(), v.size(), self); })
      .def_property_readonly("iterations", &td::Sample::iterations)
      .def_property_readonly("residual", &td::Sample::residual)
      .def_property_readonly("converged", &td::Sample::converged)
      .def_property_readonly("reached", &td::Sample::reached)
      .def_property_readonly("goal_error", &td::Sample::goal_error)
      .def_property_readonly("limits_active", &td::Sample::limits_active)
      .def_property_readonly("time", &td::Sample::time);

  py::class_<td::Result>(m, "Result", "What a solve ended with. Not converging is a status here, not an exception.")
      .def_property_readonly("task", [](const td::Result& r) { return task_name(r.task()); })
      .def_property_readonly("mode", [](const td::Result& r) { return r.mode() == td::Mode::Steps ? "steps" : "converged"; })
      .def_property_readonly("converged", &td::Result::converged)
      .def_property_readonly("completed", &td::Result::completed)
      .def_property_readonly("diverged", &td::Result::diverged)
      .def_property_readonly("load_fraction", &td::Result::load_fraction)
      .def_property_readonly("goals_reached", &td::Result::goals_reached)
      .def_property_readonly("qp_feasible", &td::Result::qp_feasible)
      .def_property_readonly("status", &td::Result::status)
      .def_property_readonly("iterations", &td::Result::iterations)
      .def_property_readonly("residual", &td::Result::residual)
      .def_property_readonly("energy", &td::Result::energy)
      .def("__len__", &td::Result::n_samples)
      .def("__getitem__", [](const td::Result& r, int i) {
        const int k = i < 0 ? i + r.n_samples() : i;
        if (k < 0 || k >= r.n_samples()) throw py::index_error("Result: sample " + std::to_string(i) + " of " + std::to_string(r.n_samples()));
        return r.sample(k);
      })
      .def_property_readonly("last", &td::Result::last)
      .def_property_readonly("compliance", [](py::object self) {
        const auto w = self.cast<const td::Result&>().compliance();
        return view_colmajor(w.data(), w.rows(), w.cols(), self);
      }, "W = H K^-1 H^T of the last step (rows: 3 per effector, then actuators, then sensors): a read-only view")
      .def_property_readonly("w_ea", [](py::object self) { return block(self, 0); }, "W_ea (3 n_effectors x n_actuators): a view of W")
      .def_property_readonly("w_aa", [](py::object self) { return block(self, 1); }, "W_aa (n_actuators x n_actuators): a view of W")
      .def_property_readonly("w_sa", [](py::object self) { return block(self, 2); }, "W_sa (n_sensors x n_actuators): a view of W")
      .def("__repr__", [](const td::Result& r) { return "<tendril.Result " + std::string(task_name(r.task())) + ": " + r.status() + ">"; });

  m.def("solve", [](td::State& s, std::optional<std::string> task, std::optional<std::string> mode) {
          const td::Task t = task ? task_of(*task) : s.model().task();
          const td::Mode mo = mode ? mode_of(*mode) : (task ? td::Mode::Converged : s.model().mode());
          py::gil_scoped_release release;
          return td::solve(s, t, mo);
        }, "state"_a, "task"_a = py::none(), "mode"_a = py::none(),
        "Solves a task on the State (default: the scene's task and mode). The GIL is released.");
  m.def("solve_forward", [](td::State& s, const py::object& values, const std::string& mode) {
          const Eigen::VectorXd v = vector_of(values, s.model().n_actuators(), "values");
          const td::Mode mo = mode_of(mode);
          py::gil_scoped_release release;
          return td::solve_forward(s, v, mo);
        }, "state"_a, "values"_a, "mode"_a = "converged", "Forward task with imposed actuator values (NaN: the scene's).");
  m.def("solve_inverse", [](td::State& s, const py::object& goals, const std::string& mode) {
          const td::RowsX3 g = rows3(goals, "goals");
          const td::Mode mo = mode_of(mode);
          py::gil_scoped_release release;
          return td::solve_inverse(s, g, mo);
        }, "state"_a, "goals"_a, "mode"_a = "converged", "Inverse task toward effector goals, shape (n_effectors, 3).");
  m.def("solve_forward_kinematics", [](td::State& s, const py::object& lengths, const std::string& mode) {
          const Eigen::VectorXd v = vector_of(lengths, s.model().n_sensors(), "lengths");
          const td::Mode mo = mode_of(mode);
          py::gil_scoped_release release;
          return td::solve_forward_kinematics(s, v, mo);
        }, "state"_a, "lengths"_a, "mode"_a = "converged", "Forward kinematics from measured sensor lengths.");
  m.def("kinematic_jacobian", &td::kinematic_jacobian, "state"_a, "W_ea W_aa^-1 of the last constrained solve.",
        py::call_guard<py::gil_scoped_release>());
  m.def("run_scene", &td::run_scene, "scene_path"_a, "out_dir"_a, py::call_guard<py::gil_scoped_release>(),
        "What `tendril run` does: writes result.json and the other outputs; returns the status line.");

  m.def("run_batch", [](const td::Model& model, const std::string& task, std::vector<int> actuators, const py::object& values,
                        const py::object& goals, std::vector<std::vector<int>> chains, int chain_length,
                        bool stop_chain_on_failure, int threads) {
          td::BatchSpec spec;
          spec.task = task_of(task);
          spec.actuators = std::move(actuators);
          if (!values.is_none()) {
            py::array a = py::array::ensure(values);
            if (!a || a.ndim() != 2) input_error("values: expected a 2-d array (samples x actuators)");
            spec.values = py::cast<Eigen::MatrixXd>(py::array_t<double, py::array::forcecast>::ensure(a));
          } else {
            spec.values.resize(0, Eigen::Index(spec.actuators.size()));
          }
          if (!goals.is_none()) {
            py::array a = py::array::ensure(goals);
            if (!a || a.ndim() != 2) input_error("goals: expected a 2-d array (samples x 3 n_effectors)");
            spec.goals = py::cast<Eigen::MatrixXd>(py::array_t<double, py::array::forcecast>::ensure(a));
          }
          spec.chains = std::move(chains);
          spec.chain_length = chain_length;
          spec.stop_chain_on_failure = stop_chain_on_failure;
          spec.threads = threads;
          td::BatchResults r;
          {
            py::gil_scoped_release release;
            r = td::run_batch(model, spec);
          }
          py::dict out;
          out["converged"] = py::cast(std::move(r.converged), py::return_value_policy::move);
          out["reached"] = py::cast(std::move(r.reached), py::return_value_policy::move);
          out["iterations"] = py::cast(std::move(r.iterations), py::return_value_policy::move);
          out["residual"] = py::cast(std::move(r.residual), py::return_value_policy::move);
          out["energy"] = py::cast(std::move(r.energy), py::return_value_policy::move);
          out["effector"] = py::cast(std::move(r.effector), py::return_value_policy::move);
          out["lambda"] = py::cast(std::move(r.lambda), py::return_value_policy::move);
          out["delta"] = py::cast(std::move(r.delta), py::return_value_policy::move);
          out["measure"] = py::cast(std::move(r.measure), py::return_value_policy::move);
          out["sensor"] = py::cast(std::move(r.sensor), py::return_value_policy::move);
          return out;
        }, "model"_a, "task"_a = "forward", "actuators"_a = std::vector<int>{}, "values"_a = py::none(), "goals"_a = py::none(),
        "chains"_a = std::vector<std::vector<int>>{}, "chain_length"_a = 32, "stop_chain_on_failure"_a = false, "threads"_a = 0,
        "Many instances over one Model in parallel, warm-started along chains (results do not depend on threads).\n"
        "Returns a dict of arrays, one row per sample (NaN where a sample was not solved).");

  // bench/bench_python.py's baseline: the same per-call inverse solves looped in C++ (no Python
  // between them), timed with the same clock in the same process.
  m.def("_cpp_inverse_loop", [](td::State& s, const py::object& goals, const std::string& mode) {
          const td::RowsX3 g = rows3(goals, "goals");
          const td::Mode mo = mode_of(mode);
          if (s.model().n_effectors() != 1) input_error("_cpp_inverse_loop: a model with one effector");
          py::gil_scoped_release release;
          td::RowsX3 one(1, 3);
          const auto t0 = std::chrono::steady_clock::now();
          for (Eigen::Index k = 0; k < g.rows(); ++k) {
            one = g.row(k);
            td::solve_inverse(s, one, mo);
          }
          return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        }, "state"_a, "goals"_a, "mode"_a = "steps");

  py::module_ st = m.def_submodule("stages", "The step pipeline stage by stage (include/tendril/stages.hpp): begin once, then per step\n"
                                             "evaluate, factorize, free_motion, constraint_rows, compliance, qp, correction.");
  st.def("begin", [](td::State& s, const std::string& task) { td::stages::begin(s, task_of(task)); }, "state"_a, "task"_a);
  st.def("evaluate", &td::stages::evaluate, "state"_a, py::call_guard<py::gil_scoped_release>(),
         "Forces, tangent and constraint rows at x; returns the relative residual.");
  st.def("factorize", &td::stages::factorize, "state"_a, py::call_guard<py::gil_scoped_release>());
  st.def("free_motion", &td::stages::free_motion, "state"_a, py::call_guard<py::gil_scoped_release>());
  st.def("constraint_rows", &td::stages::constraint_rows, "state"_a, py::call_guard<py::gil_scoped_release>());
  st.def("compliance", &td::stages::compliance, "state"_a, py::call_guard<py::gil_scoped_release>());
  st.def("qp", &td::stages::qp, "state"_a, py::call_guard<py::gil_scoped_release>(), "Returns the QP's outcome name.");
  st.def("correction", &td::stages::correction, "state"_a, py::call_guard<py::gil_scoped_release>());

  py::class_<td::SweepSummary>(m, "SweepSummary")
      .def_readonly("samples", &td::SweepSummary::samples)
      .def_readonly("computed", &td::SweepSummary::computed)
      .def_readonly("resumed", &td::SweepSummary::resumed)
      .def_readonly("converged", &td::SweepSummary::converged)
      .def_readonly("seconds", &td::SweepSummary::seconds);
  m.def("run_sweep", &td::run_sweep, "scene_path"_a, "out_dir"_a, "threads"_a = 0, py::call_guard<py::gil_scoped_release>(),
        "What `tendril sweep` does: the scene's sweep into out_dir (resumable).");
}
