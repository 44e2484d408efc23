#pragma once
/// What this build of beltcore was compiled against.

#include <string>

namespace beltcore {

/// Versions of beltcore and of the libraries it links, for reports and bug reports.
struct BuildInfo {
  std::string beltcore_version;  ///< this library
  std::string eigen_version;     ///< Eigen headers compiled against
  std::string sundials_version;  ///< SUNDIALS library linked (queried at run time)
  std::string compiler;          ///< compiler name and version
};

/// Returns the versions of this build.
BuildInfo build_info();

}  // namespace beltcore
