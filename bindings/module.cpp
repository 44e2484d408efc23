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
#include <nlohmann/json.hpp>

#include "beltcore/acoustics/mesh_shapes.hpp"
#include "beltcore/acoustics/radiation_solver.hpp"
#include "beltcore/common/build_info.hpp"
#include "beltcore/common/error.hpp"
#include "beltcore/geometry/layout_json.hpp"
#include "beltcore/geometry/string_modes.hpp"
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

py::dict stats_dict(const beltcore::IntegratorStats& s) {
  py::dict d;
  d["steps"] = s.steps;
  d["residual_evaluations"] = s.residual_evaluations;
  d["jacobian_evaluations"] = s.jacobian_evaluations;
  d["jacobian_reuses"] = s.jacobian_reuses;
  d["chain_factorisations"] = s.chain_factorisations;
  d["error_test_failures"] = s.error_test_failures;
  d["nonlinear_convergence_failures"] = s.nonlinear_convergence_failures;
  d["nonlinear_iterations"] = s.nonlinear_iterations;
  d["events"] = s.events;
  d["reinitialisations"] = s.reinitialisations;
  d["last_step_s"] = s.last_step_s;
  d["wall_s"] = s.wall_s;
  return d;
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

  // The spec's bounds (model_spec.hpp), SI, for the configuration's own in the user's units.
  py::dict limits;
  limits["max_teeth"] = beltcore::kMaxTeeth;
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
      [](const std::string& spec_json, const std::function<void(double, double)>& progress) {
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
          run = beltcore::run(beltcore::spec_from_json_text(spec_json),
                              {report, [&](double) { return stop; }});
        } catch (const beltcore::IntegrationError&) {
          if (stop) throw py::error_already_set();  // the pending KeyboardInterrupt
          throw;
        }
        beltcore::SimulationResult& r = run.result;
        const beltcore::BeltModel* model = run.model.get();
        std::vector<beltcore::SpanProbes>& spans = run.spans;
        const py::ssize_t S = static_cast<py::ssize_t>(r.time_s.size());
        const py::ssize_t N = r.teeth, P = r.pulleys;
        py::dict d;
        d["time_s"] = to_array(std::move(r.time_s), {S});
        d["tooth_state"] = to_array(std::move(r.tooth_state), {S, N, 6});
        d["contact_force_n"] = to_array(std::move(r.contact_force_n), {S, N, 4});
        d["contact_pulley"] = to_array(std::move(r.contact_pulley), {S, N, 4});
        d["contact_force_peak_n"] = to_array(std::move(r.contact_force_peak_n), {S, N});
        d["contact_peak_pulley"] = to_array(std::move(r.contact_peak_pulley), {S, N});
        d["contact_force_elastic_peak_n"] =
            to_array(std::move(r.contact_force_elastic_peak_n), {N, P});
        d["cord_force_n"] = to_array(std::move(r.cord_force_n), {S, N});
        d["pulley_angle_rad"] = to_array(std::move(r.pulley_angle_rad), {S, P});
        d["pulley_speed_rad_per_s"] = to_array(std::move(r.pulley_speed_rad_per_s), {S, P});
        d["pulley_torque_n_m"] = to_array(std::move(r.pulley_torque_n_m), {S, P});
        d["hub_force_n"] = to_array(std::move(r.hub_force_n), {S, P, 2});
        d["energy_j"] = to_array(std::move(r.energy_j), {S});
        const py::ssize_t E = static_cast<py::ssize_t>(r.onset_time_s.size());
        d["onset_time_s"] = to_array(std::move(r.onset_time_s), {E});
        d["onset_tooth"] = to_array(std::move(r.onset_tooth), {E});
        d["onset_pulley"] = to_array(std::move(r.onset_pulley), {E});
        d["onset_point"] = to_array(std::move(r.onset_point), {E});
        d["onset_strike"] = to_array(std::move(r.onset_strike), {E});
        d["onset_speed_m_per_s"] = to_array(std::move(r.onset_speed_m_per_s), {E});
        py::dict stats = stats_dict(r.stats);
        stats["static_relaxation_iterations"] = r.static_relaxation_iterations;
        stats["static_relaxation_residual"] = r.static_relaxation_residual;
        stats["static_relaxation_converged"] = r.static_relaxation_converged;
        stats["preload_steps"] = r.preload_steps;
        d["stats"] = stats;
        d["settle_s"] = r.settle_s;
        d["static_tension_n"] = model->static_tension_n;
        const py::ssize_t F =
            static_cast<py::ssize_t>(model->spec.acoustics.analysis_frequencies_hz.size());
        py::list span_list;
        for (beltcore::SpanProbes& s : spans) {
          const py::ssize_t Q = s.probes();
          py::dict sd;
          sd["from_pulley"] = s.from;
          sd["to_pulley"] = s.to;
          sd["start_m"] = to_array(std::vector<double>{s.start_m.x(), s.start_m.y()}, {2});
          sd["end_m"] = to_array(std::vector<double>{s.end_m.x(), s.end_m.y()}, {2});
          sd["normal"] = to_array(std::vector<double>{s.normal.x(), s.normal.y()}, {2});
          sd["length_m"] = s.length_m;
          sd["position_m"] = to_array(std::move(s.position_m), {Q});
          sd["point_m"] = to_array(std::move(s.point_m), {Q, 2});
          sd["displacement_m"] = to_array(std::move(s.displacement_m), {S, Q});
          sd["velocity_m_per_s"] = to_array(std::move(s.velocity_m_per_s), {S, Q});
          sd["displacement_amplitude_m"] = to_array(std::move(s.displacement_amplitude_m), {F, Q});
          sd["velocity_amplitude_m_per_s"] =
              to_array(std::move(s.velocity_amplitude_m_per_s), {F, Q});
          span_list.append(sd);
        }
        d["spans"] = span_list;
        return d;
      },
      py::arg("spec_json"), py::arg("progress") = std::function<void(double, double)>(),
      "Assembles and integrates the model of a spec over its settle and record "
      "revolutions. Returns numpy arrays (SI) and solver statistics. progress(t, t_end) is "
      "called now and then. Raises InputError, IntegrationError, KeyboardInterrupt.");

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
                       const std::string& formulation, std::optional<double> rigid_plane_z_m) {
             beltcore::RadiationOptions options;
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
           py::call_guard<py::gil_scoped_release>())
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
