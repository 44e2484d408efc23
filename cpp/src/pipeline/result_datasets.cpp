#include "beltcore/pipeline/result_datasets.hpp"

#include <cstdlib>
#include <sstream>

#include "beltcore/common/error.hpp"

namespace beltcore {

ResultSizes result_sizes(const SimulationResult& result, std::size_t frequencies) {
  ResultSizes sizes;
  sizes.samples = result.time_s.size();
  sizes.teeth = static_cast<std::size_t>(result.teeth);
  sizes.pulleys = static_cast<std::size_t>(result.pulleys);
  sizes.onsets = result.onset_time_s.size();
  sizes.frequencies = frequencies;
  return sizes;
}

std::vector<std::size_t> dataset_shape(const char* axes, const ResultSizes& sizes) {
  std::vector<std::size_t> shape;
  std::stringstream list(axes);
  std::string axis;
  while (std::getline(list, axis, ',')) {
    axis.erase(0, axis.find_first_not_of(' '));
    if (axis == "samples") {
      shape.push_back(sizes.samples);
    } else if (axis == "teeth") {
      shape.push_back(sizes.teeth);
    } else if (axis == "pulleys") {
      shape.push_back(sizes.pulleys);
    } else if (axis == "onsets") {
      shape.push_back(sizes.onsets);
    } else if (axis == "frequencies") {
      shape.push_back(sizes.frequencies);
    } else if (axis == "probes") {
      shape.push_back(sizes.probes);
    } else {
      BELTCORE_DEMAND(!axis.empty() && axis.find_first_not_of("0123456789") == std::string::npos,
                      "dataset_shape: unknown axis");
      shape.push_back(static_cast<std::size_t>(std::stoul(axis)));
    }
  }
  return shape;
}

}  // namespace beltcore
