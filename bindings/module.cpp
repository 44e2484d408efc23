// beltcore._core: pybind11 adapters only. Argument names match the C++ API; the
// lambdas only reshape input and output (JSON text in, JSON text or numbers out).
// InputError becomes beltcore._core.InputError (a ValueError).

#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>

#include "beltcore/common/build_info.hpp"
#include "beltcore/common/error.hpp"
#include "beltcore/geometry/layout_json.hpp"
#include "beltcore/geometry/string_modes.hpp"
#include "beltcore/spec/model_spec.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_core, m) {
  m.doc() = "beltcore C++ core (private; use the beltcore package)";
  py::register_exception<beltcore::InputError>(m, "InputError", PyExc_ValueError);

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
