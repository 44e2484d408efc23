// A C++ program outside the source tree, built against an installed beltcore
// (find_package(beltcore)): assembles the model of a spec and checks what it knows.
//
//   beltcore_consumer SPEC.json    exit 0 when the model is the drive the spec describes

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "beltcore/model/belt_model.hpp"
#include "beltcore/spec/model_spec.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: beltcore_consumer SPEC.json\n";
    return 2;
  }
  std::ifstream in(argv[1]);
  std::ostringstream text;
  text << in.rdbuf();
  const beltcore::ModelSpec spec = beltcore::spec_from_json_text(text.str());
  const auto model = beltcore::assemble(spec);

  // two_pulleys.json: 100 teeth of 9.525 mm, set by the adjuster to 300 N static tension.
  const double belt_length_m = 100 * 9.525e-3;
  const double tension_n = 300.0;
  bool ok = model->teeth == 100 && model->pulleys == 2;
  ok = ok && std::abs(model->layout.belt_length_m - belt_length_m) <= 1e-12;
  ok = ok &&
       std::abs(model->static_tension_n - tension_n) <= beltcore::kPreloadTolerance * tension_n;
  std::cout << "teeth " << model->teeth << ", belt length " << model->layout.belt_length_m
            << " m, static tension " << model->static_tension_n << " N\n";
  return ok ? 0 : 1;
}
