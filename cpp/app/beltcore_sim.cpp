// beltcore-sim: the standalone executable. Reads a resolved model spec (JSON, as
// written by `beltcore spec CONFIG`), runs the pipeline stages built so far and writes
// their results. Today that is the layout stage; the output is the layout report JSON.
//
//   beltcore-sim SPEC.json [-o REPORT.json]
//
// Exit status: 0 on success, 2 on bad input or usage (one line "error: ..."), 1 on an
// internal error.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "beltcore/common/build_info.hpp"
#include "beltcore/common/error.hpp"
#include "beltcore/geometry/layout_json.hpp"
#include "beltcore/spec/model_spec.hpp"

namespace {

constexpr const char* kUsage =
    "usage: beltcore-sim SPEC.json [-o REPORT.json]\n"
    "       beltcore-sim --version\n"
    "Reads a beltcore model spec (JSON, SI units; write one with `beltcore spec CONFIG`),\n"
    "runs the layout stage and writes the layout report as JSON to REPORT.json or stdout.\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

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
  } catch (const UsageError& e) {
    std::cerr << "error: " << e.what() << "\n" << kUsage;
    return 2;
  }

  try {
    std::ifstream in(spec_path, std::ios::binary);
    if (!in) throw beltcore::InputError("", "cannot read the file");
    std::ostringstream text;
    text << in.rdbuf();
    const beltcore::ModelSpec spec = beltcore::spec_from_json_text(text.str());
    const beltcore::LayoutReport report = beltcore::analyze_layout(spec);
    const std::string out = beltcore::layout_report_to_json(spec, report).dump(2) + "\n";
    if (output_path.empty()) {
      std::cout << out;
    } else {
      write_atomically(output_path, out);
    }
    return 0;
  } catch (const beltcore::InputError& e) {
    std::cerr << "error: " << spec_path << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << spec_path << ": " << e.what() << "\n";
    return 1;
  }
}
