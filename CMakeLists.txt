cmake_minimum_required(VERSION 3.20)
# The version is written once, in python/beltcore/version.py (the wheel's metadata reads it
# too: pyproject.toml's regex provider).
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/python/beltcore/version.py" _beltcore_version_line
     REGEX "^__version__ = ")
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" _beltcore_version "${_beltcore_version_line}")
project(beltcore VERSION ${_beltcore_version} LANGUAGES CXX)

# Options. The Python wheel (scikit-build-core) builds the extension and beltcore-sim,
# which it installs beside the `beltcore` command; the developer build (scripts/test.sh)
# builds the executable and the C++ tests, and `cmake --install` of it installs the
# engine's libraries, headers, beltcore-sim and a CMake package (find_package(beltcore)).
option(BELTCORE_BUILD_TESTS "Build the ctest suite" ON)
option(BELTCORE_BUILD_APP "Build the beltcore-sim executable" ON)
option(BELTCORE_BUILD_PYTHON "Build the pybind11 extension beltcore._core" OFF)
# Checking builds, each in a build folder of its own (scripts/test.sh: build/sanitize):
# AddressSanitizer and UndefinedBehaviorSanitizer on every target, any finding fatal; and
# the spec reader's libFuzzer target tests/fuzz (clang only), with coverage on every target.
option(BELTCORE_SANITIZE "Build with ASan and UBSan (developer checks)" OFF)
option(BELTCORE_FUZZ "Build the spec reader's fuzz target (clang's libFuzzer)" OFF)
if(DEFINED SKBUILD)
  # scikit-build-core sets SKBUILD=2: test for definition, not for a value.
  set(BELTCORE_BUILD_PYTHON ON)
  set(BELTCORE_BUILD_TESTS OFF)
  set(BELTCORE_BUILD_APP ON)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Third-party libraries, all from Debian packages (scripts/bootstrap.sh).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.9 REQUIRED)
# No version in the call: SUNDIALS' version file rejects other majors; check after.
find_package(SUNDIALS REQUIRED)
if(SUNDIALS_VERSION VERSION_LESS 6.0)
  message(FATAL_ERROR "beltcore needs SUNDIALS 6 or 7, found ${SUNDIALS_VERSION}")
endif()
message(STATUS "beltcore: SUNDIALS ${SUNDIALS_VERSION}, Eigen ${Eigen3_VERSION}")

if(BELTCORE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(BELTCORE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "BELTCORE_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Executables (beltcore-sim, the test programs) in one folder: build/cpp/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

include(GNUInstallDirs)
add_subdirectory(cpp)

if(BELTCORE_BUILD_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  add_subdirectory(bindings)
endif()

if(BELTCORE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
if(BELTCORE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
