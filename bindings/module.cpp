// beltcore._core: pybind11 adapters only. Argument names match the C++ API; the
// lambdas only reshape input and output (JSON text in, JSON text, numbers or numpy
// arrays out). InputError becomes beltcore._core.InputError (a ValueError) with its
// fields key, rule and value, IntegrationError beltcore._core.IntegrationError (a
// RuntimeError).

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <complex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <type_traits>
#include <variant>

#include "beltcore/acoustics/mesh_shapes.hpp"
#include "beltcore/acoustics/radiation_solver.hpp"
#include "beltcore/common/build_info.hpp"
#include "beltcore/common/error.hpp"
#include "beltcore/geometry/layout_json.hpp"
#include "beltcore/geometry/string_modes.hpp"
#include "beltcore/pipeline/result_datasets.hpp"
#include "beltcore/pipeline/run.hpp"
#include "beltcore/spec/model_spec.hpp"

namespace py = pybind11;

namespace {

// A numpy array owning a moved std::vector (no copy of the data).
template <typename T>
py::array_t<T> to_array(std::vector<T>&& data, std::vector<py::ssize_t> shape) {
  auto* owner = new std::vector<T>(std::move(data));
  py::capsule free_when_done(owner, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, owner->data(), free_when_done);
}

// A numpy array owning a moved Eigen array (no copy of the data); column-major strides.
template <typename M>
py::array_t<typename M::Scalar> to_array(M&& data) {
  using Scalar = typename M::Scalar;
  auto* owner = new M(std::move(data));
  py::capsule free_when_done(owner, [](void* p) { delete static_cast<M*>(p); });
  const auto s = static_cast<py::ssize_t>(sizeof(Scalar));
  if (M::ColsAtCompileTime == 1) {
    return py::array_t<Scalar>({static_cast<py::ssize_t>(owner->size())}, owner->data(),
                               free_when_done);
  }
  const auto rows = static_cast<py::ssize_t>(owner->rows());
  const auto cols = static_cast<py::ssize_t>(owner->cols());
  return py::array_t<Scalar>({rows, cols}, {s, s * rows}, owner->data(), free_when_done);
}

// A dataset's shape for numpy.
std::vector<py::ssize_t> shape(const char* axes, const beltcore::ResultSizes& sizes) {
  const std::vector<std::size_t> shape = beltcore::dataset_shape(axes, sizes);
  return {shape.begin(), shape.end()};
}

// A span's dataset as numpy: a point or vector (2), a real array, complex amplitudes (the
// table's shape without its trailing axis of two, real and imaginary, of the file).
py::array_t<double> span_array(Eigen::Vector2d&& v, const std::vector<py::ssize_t>& shape) {
  return to_array(std::vector<double>{v.x(), v.y()}, shape);
}
py::array_t<double> span_array(std::vector<double>&& values,
                               const std::vector<py::ssize_t>& shape) {
  return to_array(std::move(values), shape);
}
py::array_t<std::complex<double>> span_array(std::vector<std::complex<double>>&& values,
                                             std::vector<py::ssize_t> shape) {
  shape.pop_back();
  return to_array(std::move(values), shape);
}

// A span as simulate gives it: its pulleys and length, and the span table's datasets
// (kSpanDatasets; moved out of `s`), or with `lines_only` only those of its static line
// (the points and vectors: start_m, end_m, normal), which exist before the time march.
py::dict span_dict(beltcore::SpanProbes& s, beltcore::ResultSizes sizes, bool lines_only) {
  sizes.probes = static_cast<std::size_t>(s.probes());
  py::dict sd;
  sd["from_pulley"] = s.from;
  sd["to_pulley"] = s.to;
  sd["length_m"] = s.length_m;
  for (const beltcore::SpanDataset& set : beltcore::kSpanDatasets) {
    std::visit(
        [&](auto member) {
          using Member = std::decay_t<decltype(s.*member)>;
          if (lines_only && !std::is_same_v<Member, Eigen::Vector2d>) return;
          sd[set.name] = span_array(std::move(s.*member), shape(set.axes, sizes));
        },
        set.member);
  }
  return sd;
}

// The numpy element type of a dataset's member.
template <typename Owner, typename T>
const char* dtype(std::vector<T> Owner::*) {
  return std::is_same_v<T, double>                 ? "float64"
         : std::is_same_v<T, std::int8_t>          ? "int8"
         : std::is_same_v<T, std::int32_t>         ? "int32"
         : std::is_same_v<T, std::complex<double>> ? "complex128"
                                                   : "unknown";
}
const char* dtype(Eigen::Vector2d beltcore::SpanProbes::*) { return "float64"; }

// The results' datasets (result_datasets.hpp) for the Python package and its docs: name,
// path in the results file, kind ("result": the time march's, "frequencies", "span": each
// span group's), axes, unit, element type, description, optional.
py::list result_datasets() {
  py::list out;
  auto add = [&](const char* kind, const std::string& path, const char* name, const char* axes,
                 const char* unit, const char* type, const char* description, bool optional,
                 bool deflate) {
    py::list axis_names;
    std::stringstream list(axes);
    for (std::string axis; std::getline(list >> std::ws, axis, ',');) axis_names.append(axis);
    py::dict d;
    d["name"] = name;
    d["path"] = path;
    d["kind"] = kind;
    d["axes"] = py::tuple(axis_names);
    d["unit"] = unit;
    d["dtype"] = type;
    d["description"] = description;
    d["optional"] = optional;
    d["deflate"] = deflate;
    out.append(d);
  };
  const auto type_of = [](auto member) { return dtype(member); };
  for (const beltcore::ResultDataset& set : beltcore::kResultDatasets) {
    add("result", set.name, set.name, set.axes, set.unit, std::visit(type_of, set.member),
        set.description, set.optional, set.deflate);
  }
  const beltcore::FrequencyDataset& f = beltcore::kFrequencyDataset;
  add("frequencies", f.name, f.name, f.axes, f.unit, "float64", f.description, false, false);
  for (const beltcore::SpanDataset& set : beltcore::kSpanDatasets) {
    add("span", std::string("spans/<i>/") + set.name, set.name, set.axes, set.unit,
        std::visit(type_of, set.member), set.description, false, false);
  }
  return out;
}

// The contact parameters (model_spec.hpp, kContactParameters) for the configuration: the
// spec's key, the configuration's key, its unit in SI and default, its bounds as pydantic
// names them in the spec's unit ("gt" or "ge" 0; "le" or "lt" max; the force height's
// upper bound on the tooth is checked by the spec), and its description.
py::list contact_parameters() {
  py::list out;
  for (const beltcore::ContactParameter& p : beltcore::kContactParameters) {
    using beltcore::ContactRule;
    const bool positive =
        p.rule == ContactRule::kPositiveAtMost || p.rule == ContactRule::kQuarterTurnAboveZero;
    const bool below =
        p.rule == ContactRule::kQuarterTurnFromZero || p.rule == ContactRule::kQuarterTurnAboveZero;
    py::dict d;
    d["key"] = p.key;
    d["config_key"] = p.config_key;
    d["config_unit"] = p.config_unit;
    d["default"] = p.config_default;
    d["lower"] = positive ? "gt" : "ge";
    d["upper"] = below ? "lt" : "le";
    d["max"] = p.max;
    d["description"] = p.description;
    out.append(d);
  }
  return out;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "beltcore C++ core (private; use the beltcore package)";
  // InputError carries its key, rule and value as attributes, so Python need not parse
  // the text. (The type object lives as long as the module: a leaked reference.)
  static PyObject* input_error =
      py::exception<beltcore::InputError>(m, "InputError", PyExc_ValueError).release().ptr();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const beltcore::InputError& e) {
      py::object error = py::reinterpret_borrow<py::object>(input_error)(e.what());
      error.attr("key") = e.key();
      error.attr("rule") = e.rule();
      error.attr("value") = e.value();
      PyErr_SetObject(input_error, error.ptr());
    }
  });
  py::register_exception<beltcore::IntegrationError>(m, "IntegrationError", PyExc_RuntimeError);

  py::tuple points(beltcore::kContactPointNames.size());
  for (std::size_t i = 0; i < points.size(); ++i) points[i] = beltcore::kContactPointNames[i];
  m.attr("CONTACT_POINTS") = points;  // the onset record's point names, in the engine's order
  py::tuple kinds(beltcore::kContactKindNames.size());
  for (std::size_t i = 0; i < kinds.size(); ++i) kinds[i] = beltcore::kContactKindNames[i];
  m.attr("CONTACT_KINDS") = kinds;  // contact_force_n's kinds (its last axis), in order

  // The spec's bounds (model_spec.hpp), SI, for the configuration's own in the user's units.
  py::dict limits;
  limits["max_teeth"] = beltcore::kMaxTeeth;
  limits["max_land_segments"] = beltcore::kMaxLandSegments;
  limits["max_loss_factor"] = beltcore::kMaxLossFactor;
  limits["max_harmonic_order"] = beltcore::kMaxHarmonicOrder;
  limits["max_section_m"] = beltcore::kMaxSectionM;
  limits["max_length_m"] = beltcore::kMaxLengthM;
  limits["max_coordinate_m"] = beltcore::kMaxCoordinateM;
  limits["max_belt_width_m"] = beltcore::kMaxBeltWidthM;
  limits["max_mass_per_length_kg_per_m"] = beltcore::kMaxMassPerLengthKgPerM;
  limits["max_speed_rad_per_s"] = beltcore::kMaxSpeedRadPerS;
  limits["max_torque_n_m"] = beltcore::kMaxTorqueNM;
  limits["max_tension_n"] = beltcore::kMaxTensionN;
  limits["max_stiffness"] = beltcore::kMaxStiffness;
  limits["max_inertia_kg_m2"] = beltcore::kMaxInertiaKgM2;
  limits["max_friction_coefficient"] = beltcore::kMaxFrictionCoefficient;
  limits["max_frequency_hz"] = beltcore::kMaxFrequencyHz;
  limits["max_sample_rate_hz"] = beltcore::kMaxSampleRateHz;
  limits["max_revolutions"] = beltcore::kMaxRevolutions;
  limits["max_phase_rad"] = beltcore::kMaxPhaseRad;
  limits["max_memory_limit_mb"] = beltcore::kMaxMemoryLimitMb;
  limits["max_step_limit"] = beltcore::kMaxStepLimitCount;
  limits["max_step_s"] = beltcore::kMaxStepLimit;
  limits["default_memory_limit_mb"] = beltcore::kDefaultMemoryLimitMb;
  limits["default_step_limit"] = beltcore::kDefaultStepLimit;
  limits["span_modes"] = beltcore::kSpanModes;
  m.attr("SPEC_LIMITS") = limits;

  m.def(
      "build_info",
      [] {
        const beltcore::BuildInfo info = beltcore::build_info();
        py::dict d;
        d["beltcore_version"] = info.beltcore_version;
        d["eigen_version"] = info.eigen_version;
        d["sundials_version"] = info.sundials_version;
        d["compiler"] = info.compiler;
        return d;
      },
      "Versions of beltcore and the libraries it was built against.");

  m.def("contact_parameters", &contact_parameters,
        "The contact parameters: a list of dicts (key, config_key, config_unit, default, "
        "lower, upper, max, description), in the spec's order.");
  m.def("result_datasets", &result_datasets,
        "The results' datasets: a list of dicts (name, path, kind, axes, unit, dtype, "
        "description, optional, deflate), in the order they are written.");
  m.def(
      "solver_statistics",
      [] {
        py::list out;
        beltcore::visit_solver_statistics(
            beltcore::SimulationResult{}, [&](const char* name, auto value, const char* what) {
              py::dict d;
              d["name"] = name;
              d["type"] = std::is_same_v<decltype(value), bool>       ? "bool"
                          : std::is_floating_point_v<decltype(value)> ? "float"
                                                                      : "int";
              d["description"] = what;
              out.append(d);
            });
        return out;
      },
      "The solver statistics of a run (the results file's solver_json, simulate's stats): a "
      "list of dicts (name, type, description), in order.");

  m.def(
      "normalize_spec",
      [](const std::string& spec_json) {
        return beltcore::spec_to_json(beltcore::spec_from_json_text(spec_json)).dump();
      },
      py::arg("spec_json"),
      "Parses and validates a model spec (JSON text, SI); returns it re-serialised.");

  m.def(
      "analyze_layout",
      [](const std::string& spec_json) {
        std::string out;
        {
          py::gil_scoped_release release;
          const beltcore::ModelSpec spec = beltcore::spec_from_json_text(spec_json);
          out = beltcore::layout_report_to_json(spec, beltcore::analyze_layout(spec)).dump();
        }
        return out;
      },
      py::arg("spec_json"),
      "Layout stage: belt path, preload, span tensions and modes. Returns the report as "
      "JSON text (mm, deg, Hz, N). Raises InputError for an infeasible layout.");

  m.def(
      "simulate",
      [](const std::string& spec_json, const std::function<void(double, double)>& progress,
         const std::function<void(py::dict)>& assembled) {
        // Runs with the GIL released; every sample briefly takes it back to report
        // progress and to let Ctrl-C (a pending KeyboardInterrupt) stop the run.
        beltcore::RunResult run;
        bool stop = false;
        try {
          py::gil_scoped_release release;
          // Called now and then from the integrator: report, and stop on Ctrl-C.
          // Python is called at most every 50 ms of wall time: taking the GIL at every
          // poll (every sample, 20,000 per simulated second) cost several per cent.
          auto last = std::chrono::steady_clock::now() - std::chrono::seconds(1);
          auto report = [&](double t, double t_end) {
            const auto now = std::chrono::steady_clock::now();
            if (now - last < std::chrono::milliseconds(50) && t < t_end) return;
            last = now;
            py::gil_scoped_acquire acquire;
            if (progress) progress(t, t_end);
            if (PyErr_CheckSignals() != 0) stop = true;
          };
          beltcore::RunHooks hooks{report, [&](double) { return stop; }, {}};
          if (assembled) {
            // The spans' static lines and the static tension, as simulate's result gives
            // them (from_pulley, to_pulley, length_m, start_m, end_m, normal).
            hooks.assembled = [&](const beltcore::BeltModel& model,
                                  const std::vector<beltcore::SpanProbes>& lines) {
              py::gil_scoped_acquire acquire;
              py::dict d;
              d["static_tension_n"] = model.static_tension_n;
              py::list span_list;
              for (beltcore::SpanProbes line : lines) {
                span_list.append(span_dict(line, {}, true));
              }
              d["spans"] = span_list;
              assembled(d);
            };
          }
          run = beltcore::run(beltcore::spec_from_json_text(spec_json), hooks);
        } catch (const beltcore::IntegrationError&) {
          if (stop) throw py::error_already_set();  // the pending KeyboardInterrupt
          throw;
        }
        beltcore::SimulationResult& r = run.result;
        const beltcore::BeltModel* model = run.model.get();
        std::vector<beltcore::SpanProbes>& spans = run.spans;
        const std::size_t F = model->spec.acoustics.analysis_frequencies_hz.size();
        beltcore::ResultSizes sizes = beltcore::result_sizes(r, F);
        py::dict d;
        for (const beltcore::ResultDataset& set : beltcore::kResultDatasets) {
          std::visit(
              [&](auto member) {
                d[set.name] = to_array(std::move(r.*member), shape(set.axes, sizes));
              },
              set.member);
        }
        py::dict stats;
        beltcore::visit_solver_statistics(
            r, [&](const char* name, auto value, const char*) { stats[name] = value; });
        d["stats"] = stats;
        d["settle_s"] = r.settle_s;
        d["static_tension_n"] = model->static_tension_n;
        py::list span_list;
        for (beltcore::SpanProbes& s : spans) span_list.append(span_dict(s, sizes, false));
        d["spans"] = span_list;
        return d;
      },
      py::arg("spec_json"), py::arg("progress") = std::function<void(double, double)>(),
      py::arg("assembled") = std::function<void(py::dict)>(),
      "Assembles and integrates the model of a spec over its settle and record "
      "revolutions. Returns numpy arrays (SI) and solver statistics. progress(t, t_end) is "
      "called now and then; assembled(static) once before the time march, with the static "
      "tension and the spans' static lines (static_tension_n; spans: from_pulley, "
      "to_pulley, length_m, start_m, end_m, normal). Raises InputError, IntegrationError, "
      "KeyboardInterrupt.");

  m.def("string_frequency_hz", &beltcore::string_frequency_hz, py::arg("mode"), py::arg("length_m"),
        py::arg("tension_n"), py::arg("mass_per_length_kg_per_m"),
        "Stationary string frequency of mode n (paper eq. 2), Hz.");
  m.def("moving_string_frequency_hz", &beltcore::moving_string_frequency_hz, py::arg("mode"),
        py::arg("length_m"), py::arg("tension_n"), py::arg("mass_per_length_kg_per_m"),
        py::arg("speed_m_per_s"), "Axially moving string frequency of mode n, Hz.");
  m.def("string_tension_from_frequency", &beltcore::string_tension_from_frequency,
        py::arg("length_m"), py::arg("frequency_hz"), py::arg("mass_per_length_kg_per_m"),
        py::arg("mode") = 1, "Span tension from a measured span frequency, N.");
  m.def("impact_velocity_m_per_s", &beltcore::impact_velocity_m_per_s, py::arg("teeth"),
        py::arg("pitch_m"), py::arg("tip_land_m"), py::arg("speed_rad_per_s"),
        "Paper eq. 1 impact velocity (closed form), m/s.");

  // Boundary element acoustics (beltcore/acoustics/*.hpp).
  m.def(
      "bem_sphere_mesh",
      [](double radius_m, int subdivisions) {
        beltcore::SurfaceMesh mesh = beltcore::sphere_mesh(radius_m, subdivisions);
        return py::make_tuple(to_array(std::move(mesh.vertices_m)),
                              to_array(std::move(mesh.faces)));
      },
      py::arg("radius_m"), py::arg("subdivisions"),
      "Geodesic sphere: (vertices (n, 3) m, triangles (20 s^2, 3)), outward counter-clockwise.");
  m.def(
      "bem_box_mesh",
      [](double length_m, double width_m, double thickness_m, int n_length, int n_width,
         int n_thickness) {
        beltcore::BoxMesh box =
            beltcore::box_mesh(length_m, width_m, thickness_m, n_length, n_width, n_thickness);
        return py::make_tuple(to_array(std::move(box.mesh.vertices_m)),
                              to_array(std::move(box.mesh.faces)), to_array(std::move(box.group)));
      },
      py::arg("length_m"), py::arg("width_m"), py::arg("thickness_m"), py::arg("n_length"),
      py::arg("n_width"), py::arg("n_thickness"),
      "Closed box of quadrilaterals: (vertices (n, 3) m, faces (m, 4), group per face: 0 top, "
      "1 bottom, 2 edges).");
  m.def("sound_power_level_db", &beltcore::sound_power_level_db, py::arg("power_w"),
        "L_W = 10 log10(W / 1e-12 W), dB.");

  py::class_<beltcore::RadiationSolver>(
      m, "BemSolver",
      "Boundary element system of one mesh at one frequency, assembled and factorised once "
      "(time convention e^{-i omega t}).")
      .def(py::init([](const Eigen::MatrixXd& vertices_m, const Eigen::MatrixXi& faces,
                       double frequency_hz, double density_kg_per_m3, double sound_speed_m_per_s,
                       const std::string& formulation, std::optional<double> rigid_plane_z_m,
                       int threads) {
             beltcore::RadiationOptions options;
             options.threads = threads;
             options.density_kg_per_m3 = density_kg_per_m3;
             options.sound_speed_m_per_s = sound_speed_m_per_s;
             options.formulation = beltcore::parse_bem_formulation(formulation);
             options.rigid_plane_z_m = rigid_plane_z_m;
             return beltcore::RadiationSolver(beltcore::SurfaceMesh{vertices_m, faces},
                                              frequency_hz, options);
           }),
           py::arg("vertices_m"), py::arg("faces"), py::arg("frequency_hz"),
           py::arg("density_kg_per_m3") = 1.21, py::arg("sound_speed_m_per_s") = 343.0,
           py::arg("formulation") = "burton-miller", py::arg("rigid_plane_z_m") = py::none(),
           py::arg("threads") = 0, py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("face_count", &beltcore::RadiationSolver::face_count)
      .def_property_readonly("frequency_hz", &beltcore::RadiationSolver::frequency_hz)
      .def_property_readonly("wavenumber_per_m", &beltcore::RadiationSolver::wavenumber_per_m)
      .def_property_readonly(
          "assembly_s", [](const beltcore::RadiationSolver& s) { return s.timings().assembly_s; })
      .def_property_readonly(
          "factorisation_s",
          [](const beltcore::RadiationSolver& s) { return s.timings().factorisation_s; })
      .def_property_readonly("face_areas_m2",
                             [](const beltcore::RadiationSolver& s) {
                               Eigen::VectorXd a(s.face_count());
                               for (int j = 0; j < s.face_count(); ++j)
                                 a[j] = s.panels()[j].area_m2;
                               return to_array(std::move(a));
                             })
      .def_property_readonly("face_centroids_m",
                             [](const beltcore::RadiationSolver& s) {
                               Eigen::MatrixXd c(s.face_count(), 3);
                               for (int j = 0; j < s.face_count(); ++j) {
                                 c.row(j) = s.panels()[j].centroid_m.transpose();
                               }
                               return to_array(std::move(c));
                             })
      .def_property_readonly("face_normals",
                             [](const beltcore::RadiationSolver& s) {
                               Eigen::MatrixXd n(s.face_count(), 3);
                               for (int j = 0; j < s.face_count(); ++j) {
                                 n.row(j) = s.panels()[j].normal.transpose();
                               }
                               return to_array(std::move(n));
                             })
      .def(
          "surface_pressure",
          [](const beltcore::RadiationSolver& s, const Eigen::VectorXcd& normal_velocity_m_per_s) {
            Eigen::VectorXcd p;
            {
              py::gil_scoped_release release;
              p = s.surface_pressure(normal_velocity_m_per_s);
            }
            return to_array(std::move(p));
          },
          py::arg("normal_velocity_m_per_s"),
          "Surface pressure per face (Pa) for a velocity field.")
      .def("power_w", &beltcore::RadiationSolver::power_w, py::arg("normal_velocity_m_per_s"),
           py::arg("surface_pressure_pa"), "Radiated power, W.")
      .def(
          "group_power_w",
          [](const beltcore::RadiationSolver& s, const Eigen::VectorXcd& normal_velocity_m_per_s,
             const Eigen::VectorXcd& surface_pressure_pa, const Eigen::VectorXi& group_of_face) {
            return to_array(
                s.group_power_w(normal_velocity_m_per_s, surface_pressure_pa, group_of_face));
          },
          py::arg("normal_velocity_m_per_s"), py::arg("surface_pressure_pa"),
          py::arg("group_of_face"), "Power through each group of faces, W.")
      .def(
          "field_pressure",
          [](const beltcore::RadiationSolver& s, const Eigen::MatrixXd& points_m,
             const Eigen::VectorXcd& normal_velocity_m_per_s,
             const Eigen::VectorXcd& surface_pressure_pa) {
            Eigen::VectorXcd p;
            {
              py::gil_scoped_release release;
              p = s.field_pressure(points_m, normal_velocity_m_per_s, surface_pressure_pa);
            }
            return to_array(std::move(p));
          },
          py::arg("points_m"), py::arg("normal_velocity_m_per_s"), py::arg("surface_pressure_pa"),
          "Pressure (Pa) at field points (k, 3) m.")
      .def(
          "field_pressures",
          [](const beltcore::RadiationSolver& s, const Eigen::MatrixXd& points_m,
             const Eigen::MatrixXcd& normal_velocities_m_per_s,
             const Eigen::MatrixXcd& surface_pressures_pa) {
            Eigen::MatrixXcd p;
            {
              py::gil_scoped_release release;
              p = s.field_pressures(points_m, normal_velocities_m_per_s, surface_pressures_pa);
            }
            return p;
          },
          py::arg("points_m"), py::arg("normal_velocities_m_per_s"),
          py::arg("surface_pressures_pa"),
          "Pressures (Pa, k x c) at field points (k, 3) m of c fields (columns, m x c).");
}
