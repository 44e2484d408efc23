// beltcore._core: pybind11 adapters only. Argument names match the C++ API; the
// lambdas only reshape input and output (JSON text in, JSON text, numbers or numpy
// arrays out). InputError becomes beltcore._core.InputError (a ValueError),
// IntegrationError beltcore._core.IntegrationError (a RuntimeError).

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>

#include "beltcore/common/build_info.hpp"
#include "beltcore/common/error.hpp"
#include "beltcore/geometry/layout_json.hpp"
#include "beltcore/geometry/string_modes.hpp"
#include "beltcore/pipeline/simulate.hpp"
#include "beltcore/sampling/span_probes.hpp"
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

py::dict stats_dict(const beltcore::IntegratorStats& s) {
  py::dict d;
  d["steps"] = s.steps;
  d["residual_evaluations"] = s.residual_evaluations;
  d["jacobian_evaluations"] = s.jacobian_evaluations;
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
  py::register_exception<beltcore::InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<beltcore::IntegrationError>(m, "IntegrationError", PyExc_RuntimeError);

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
        beltcore::SimulationResult r;
        std::vector<beltcore::SpanProbes> spans;
        std::unique_ptr<beltcore::BeltModel> model;
        bool stop = false;
        try {
          py::gil_scoped_release release;
          model = beltcore::assemble(beltcore::spec_from_json_text(spec_json));
          beltcore::check_sampling(*model);
          // Called now and then from the integrator: report, and stop on Ctrl-C.
          auto report = [&](double t, double t_end) {
            py::gil_scoped_acquire acquire;
            if (progress) progress(t, t_end);
            if (PyErr_CheckSignals() != 0) stop = true;
          };
          r = beltcore::simulate(*model, report, [&](double) { return stop; });
          spans = beltcore::sample_spans(*model, r);
        } catch (const beltcore::IntegrationError&) {
          if (stop) throw py::error_already_set();  // the pending KeyboardInterrupt
          throw;
        }
        const py::ssize_t S = static_cast<py::ssize_t>(r.time_s.size());
        const py::ssize_t N = r.teeth, P = r.pulleys;
        py::dict d;
        d["time_s"] = to_array(std::move(r.time_s), {S});
        d["tooth_state"] = to_array(std::move(r.tooth_state), {S, N, 6});
        d["contact_force_n"] = to_array(std::move(r.contact_force_n), {S, N, 4});
        d["contact_pulley"] = to_array(std::move(r.contact_pulley), {S, N, 4});
        d["cord_force_n"] = to_array(std::move(r.cord_force_n), {S, N});
        d["pulley_angle_rad"] = to_array(std::move(r.pulley_angle_rad), {S, P});
        d["pulley_speed_rad_per_s"] = to_array(std::move(r.pulley_speed_rad_per_s), {S, P});
        d["pulley_torque_n_m"] = to_array(std::move(r.pulley_torque_n_m), {S, P});
        d["hub_force_n"] = to_array(std::move(r.hub_force_n), {S, P, 2});
        d["stats"] = stats_dict(r.stats);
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
}
