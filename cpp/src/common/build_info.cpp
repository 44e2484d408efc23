#include "beltcore/common/build_info.hpp"

#include <sundials/sundials_version.h>

#include <Eigen/Core>

#ifndef BELTCORE_VERSION
#error "BELTCORE_VERSION is defined by CMake from python/beltcore/version.py"
#endif

namespace beltcore {

BuildInfo build_info() {
  BuildInfo info;
  info.beltcore_version = BELTCORE_VERSION;
  info.eigen_version = std::to_string(EIGEN_WORLD_VERSION) + "." +
                       std::to_string(EIGEN_MAJOR_VERSION) + "." +
                       std::to_string(EIGEN_MINOR_VERSION);
  char version[64] = {0};
  if (SUNDIALSGetVersion(version, sizeof version) == 0) {
    info.sundials_version = version;
  } else {
    info.sundials_version = "unknown";
  }
#if defined(__clang__)
  info.compiler = "clang " __clang_version__;
#elif defined(__GNUC__)
  info.compiler = "gcc " __VERSION__;
#else
  info.compiler = "unknown";
#endif
  return info;
}

}  // namespace beltcore
