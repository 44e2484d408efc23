// beltcore-sim: the standalone executable. Reads a resolved model spec (JSON, as
// written by `beltcore spec CONFIG`), runs the pipeline and writes its results.
//
//   beltcore-sim SPEC.json -o RESULTS.h5          simulate; the HDF5 results file
//   beltcore-sim --layout SPEC.json [-o OUT.json]  the layout report (JSON)
//
// Exit status: 0 on success, 2 on bad input or usage (one line "error: ..."), and on
// SIGINT, SIGTERM or SIGHUP (no output written), 1 on an internal error.

#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "beltcore/common/build_info.hpp"
#include "beltcore/common/error.hpp"
#include "beltcore/geometry/layout_json.hpp"
#include "beltcore/io/results_h5.hpp"
#include "beltcore/pipeline/run.hpp"
#include "beltcore/spec/model_spec.hpp"

namespace {

constexpr const char* kUsage =
    "usage: beltcore-sim SPEC.json -o RESULTS.h5\n"
    "       beltcore-sim --layout SPEC.json [-o REPORT.json]\n"
    "       beltcore-sim --version\n"
    "Reads a beltcore model spec (JSON, SI units; write one with `beltcore spec CONFIG`),\n"
    "simulates it and writes the HDF5 results file, or with --layout writes the layout\n"
    "report as JSON (to REPORT.json or stdout).\n"
    "  --memory-limit-mb N  override simulation.memory_limit_mb (the run's size limits)\n"
    "  --step-limit N       override simulation.step_limit\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Signals. While the temporary output file is being written its name is in g_tmp_path,
// and a signal removes it and ends the process (unlink and _exit are async-signal-safe);
// before that a signal only sets g_signal, which the integrator polls, so the run stops
// at its next poll and main reports it.
volatile std::sig_atomic_t g_signal = 0;
volatile std::sig_atomic_t g_writing = 0;
char g_tmp_path[4096] = {};
char g_message[4200] = {};  // "error: SPEC: interrupted ...\n", written by the handler
std::size_t g_message_length = 0;

extern "C" void on_signal(int sig) {
  g_signal = sig;
  if (g_writing) {
    ::unlink(g_tmp_path);
    [[maybe_unused]] const ssize_t n = ::write(STDERR_FILENO, g_message, g_message_length);
    ::_exit(2);
  }
}

void install_signal_handlers(const std::string& spec_path) {
  std::snprintf(g_message, sizeof g_message,
                "error: %s: interrupted by a signal: no results written\n", spec_path.c_str());
  g_message_length = std::strlen(g_message);
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &action, nullptr);
}

const char* signal_name(int sig) {
  return sig == SIGINT    ? "SIGINT"
         : sig == SIGTERM ? "SIGTERM"
         : sig == SIGHUP  ? "SIGHUP"
                          : "a signal";
}

// Marks the temporary output file of `path` (path + ".tmp") as being written for the
// scope's life, for the signal handler to remove.
class WritingScope {
 public:
  explicit WritingScope(const std::filesystem::path& path) {
    const std::string tmp = path.string() + ".tmp";
    if (tmp.size() >= sizeof g_tmp_path)
      throw beltcore::InputError("-o", "is too long", path.string());
    std::memcpy(g_tmp_path, tmp.c_str(), tmp.size() + 1);
    g_writing = 1;
    if (g_signal) on_signal(g_signal);  // a signal that came before: stop now
  }
  ~WritingScope() { g_writing = 0; }
  WritingScope(const WritingScope&) = delete;
  WritingScope& operator=(const WritingScope&) = delete;
};

// A positive number from the command line (--memory-limit-mb N), or UsageError.
double positive_number(const std::string& option, const char* text) {
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(text, &end);
  if (end == text || *end != '\0' || errno == ERANGE || !(value > 0.0)) {
    throw UsageError(option + " needs a number > 0, got '" + text + "'");
  }
  return value;
}

// Checks, before any work is done, that an output file can be written at path: its
// folder exists and takes a new file (tried under a name of its own: the writers'
// temporary name, path + ".tmp", existing means the results are being written).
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
  probe += ".probe.tmp";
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
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw beltcore::InputError("-o", "cannot write the output file (" + ec.message() + ")",
                               path.string());
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string spec_path;
  std::string output_path;
  bool layout_only = false;
  nlohmann::json limits = nlohmann::json::object();  // simulation.* overrides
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
      } else if (arg == "--memory-limit-mb" || arg == "--step-limit") {
        if (i + 1 >= argc) throw UsageError(arg + " needs a number");
        limits[arg == "--step-limit" ? "step_limit" : "memory_limit_mb"] =
            positive_number(arg, argv[++i]);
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

  install_signal_handlers(spec_path);
  try {
    if (!output_path.empty()) check_output_path(output_path);
    std::ifstream in(spec_path, std::ios::binary);
    if (!in) throw beltcore::InputError("", "cannot read the file");
    std::ostringstream text;
    text << in.rdbuf();
    nlohmann::json root = beltcore::parse_spec_json(text.str());
    if (!limits.empty() && root.is_object() && root.contains("simulation") &&
        root["simulation"].is_object()) {
      root["simulation"].update(limits);
    }
    const beltcore::ModelSpec spec = beltcore::spec_from_json(root);
    if (layout_only) {
      const beltcore::LayoutReport report = beltcore::analyze_layout(spec);
      const std::string out = beltcore::layout_report_to_json(spec, report).dump(2) + "\n";
      if (g_signal) throw std::runtime_error("interrupted");  // reported as such below
      if (output_path.empty()) {
        std::cout << out;
      } else {
        const WritingScope writing(output_path);
        write_atomically(output_path, out);
      }
      return 0;
    }
    // The same spec text the Python path stores: the resolved spec, re-serialised.
    const std::string spec_json = beltcore::spec_to_json(spec).dump();
    const beltcore::RunResult run = beltcore::run(spec, {{}, [](double) { return g_signal != 0; }});
    const beltcore::SimulationResult& result = run.result;
    std::vector<std::string> names;
    for (const auto& p : spec.pulleys) names.push_back(p.name);
    {
      const WritingScope writing(output_path);
      beltcore::write_results_h5(output_path, result, run.spans,
                                 spec.acoustics.analysis_frequencies_hz, names, spec_json, "",
                                 run.model->static_tension_n);
    }
    std::cerr << "wrote " << output_path << " (" << result.time_s.size() << " samples, "
              << result.stats.steps << " steps, " << beltcore::format_number(result.stats.wall_s)
              << " s)\n";
    return 0;
  } catch (const beltcore::InputError& e) {
    std::cerr << "error: " << spec_path << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    if (g_signal) {
      std::cerr << "error: " << spec_path << ": interrupted (" << signal_name(g_signal)
                << "): no results written\n";
      return 2;
    }
    std::cerr << "error: " << spec_path << ": " << e.what() << "\n";
    return 1;
  }
}
