// beltcore-sim: the standalone executable. Reads a resolved model spec (JSON, as
// written by `beltcore spec CONFIG`), runs the pipeline and writes its results.
//
//   beltcore-sim SPEC.json -o RESULTS.h5          simulate; the HDF5 results file
//   beltcore-sim --layout SPEC.json [-o OUT.json]  the layout report (JSON)
//
// Exit status: 0 on success, 2 on bad input or usage (one line "error: ..."), 1 on an
// internal error.

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "beltcore/common/build_info.hpp"
#include "beltcore/common/error.hpp"
#include "beltcore/geometry/layout_json.hpp"
#include "beltcore/io/results_h5.hpp"
#include "beltcore/pipeline/simulate.hpp"
#include "beltcore/sampling/span_probes.hpp"
#include "beltcore/spec/model_spec.hpp"

namespace {

constexpr const char* kUsage =
    "usage: beltcore-sim SPEC.json -o RESULTS.h5\n"
    "       beltcore-sim --layout SPEC.json [-o REPORT.json]\n"
    "       beltcore-sim --version\n"
    "Reads a beltcore model spec (JSON, SI units; write one with `beltcore spec CONFIG`),\n"
    "simulates it and writes the HDF5 results file, or with --layout writes the layout\n"
    "report as JSON (to REPORT.json or stdout).\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Checks, before any work is done, that an output file can be written at path: its
// folder exists and takes a new file (tried with the temporary name the writers use).
void check_output_path(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    throw beltcore::InputError("-o", "is a folder, not a file name", "'" + path.string() + "'");
  }
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::exists(folder, ec)) {
    throw beltcore::InputError("-o", "its folder does not exist", "'" + path.string() + "'");
  }
  if (!fs::is_directory(folder, ec)) {
    throw beltcore::InputError("-o", "'" + folder.string() + "' is a file, not a folder");
  }
  fs::path probe = path;
  probe += ".tmp";
  const bool existed = fs::exists(probe, ec);
  std::FILE* f = std::fopen(probe.c_str(), "ab");
  if (f == nullptr) {
    throw beltcore::InputError(
        "-o", "cannot write in '" + folder.string() + "' (" + std::strerror(errno) + ")");
  }
  std::fclose(f);
  if (!existed) fs::remove(probe, ec);
}

// Writes text to path through a temporary name, so no partial file is ever left.
void write_atomically(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw beltcore::InputError("-o", "cannot write the output file", path.string());
    out << text;
    out.close();
    if (!out) {
      std::filesystem::remove(tmp);
      throw beltcore::InputError("-o", "writing the output file failed", path.string());
    }
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace

int main(int argc, char** argv) {
  std::string spec_path;
  std::string output_path;
  bool layout_only = false;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg == "-h" || arg == "--help") {
        std::cout << kUsage;
        return 0;
      } else if (arg == "--version") {
        const beltcore::BuildInfo info = beltcore::build_info();
        std::cout << "beltcore-sim " << info.beltcore_version << " (Eigen " << info.eigen_version
                  << ", SUNDIALS " << info.sundials_version << ")\n";
        return 0;
      } else if (arg == "--layout") {
        layout_only = true;
      } else if (arg == "-o" || arg == "--output") {
        if (i + 1 >= argc) throw UsageError("-o needs a file name");
        output_path = argv[++i];
      } else if (!arg.empty() && arg[0] == '-') {
        throw UsageError("unknown option '" + arg + "'");
      } else if (spec_path.empty()) {
        spec_path = arg;
      } else {
        throw UsageError("only one SPEC.json is taken, got also '" + arg + "'");
      }
    }
    if (spec_path.empty()) throw UsageError("missing SPEC.json");
    if (!layout_only && output_path.empty()) throw UsageError("a simulation needs -o RESULTS.h5");
  } catch (const UsageError& e) {
    std::cerr << "error: " << e.what() << "\n" << kUsage;
    return 2;
  }

  try {
    if (!output_path.empty()) check_output_path(output_path);
    std::ifstream in(spec_path, std::ios::binary);
    if (!in) throw beltcore::InputError("", "cannot read the file");
    std::ostringstream text;
    text << in.rdbuf();
    const beltcore::ModelSpec spec = beltcore::spec_from_json_text(text.str());
    if (layout_only) {
      const beltcore::LayoutReport report = beltcore::analyze_layout(spec);
      const std::string out = beltcore::layout_report_to_json(spec, report).dump(2) + "\n";
      if (output_path.empty()) {
        std::cout << out;
      } else {
        write_atomically(output_path, out);
      }
      return 0;
    }
    // The same spec text the Python path stores: the resolved spec, re-serialised.
    const std::string spec_json = beltcore::spec_to_json(spec).dump();
    auto model = beltcore::assemble(spec);
    beltcore::check_sampling(*model);
    const beltcore::SimulationResult result = beltcore::simulate(*model);
    const std::vector<beltcore::SpanProbes> spans = beltcore::sample_spans(*model, result);
    std::vector<std::string> names;
    for (const auto& p : spec.pulleys) names.push_back(p.name);
    beltcore::write_results_h5(output_path, result, spans, spec.acoustics.analysis_frequencies_hz,
                               names, spec_json, "", model->static_tension_n);
    std::cerr << "wrote " << output_path << " (" << result.time_s.size() << " samples, "
              << result.stats.steps << " steps, " << beltcore::format_number(result.stats.wall_s)
              << " s)\n";
    return 0;
  } catch (const beltcore::InputError& e) {
    std::cerr << "error: " << spec_path << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << spec_path << ": " << e.what() << "\n";
    return 1;
  }
}
