# One target per module; each links only to the modules upstream of it, so a
# dependency pointing the wrong way fails to build (docs/code-layout.md, "Conventions").
#   common <- spec <- geometry <- (bindings, app)
#   common <- integrator <- dynamics
#   (geometry, dynamics) <- model <- march (the time march) <- sampling <- pipeline (run())
#   sampling <- io (HDF5, executable only)
#   common <- acoustics (BEM; OpenMP, and OpenBLAS for the dense LU when found)

# A module's library is beltcore_<name> here and beltcore::<name> to an installed
# tree's users (cmake/beltcoreConfig.cmake.in); the list of modules feeds the install.
function(beltcore_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(beltcore_${name} STATIC ${ARG_SOURCES})
  target_include_directories(beltcore_${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(beltcore_${name} PUBLIC ${ARG_DEPS})
  target_compile_options(beltcore_${name} PRIVATE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow>)
  set_target_properties(beltcore_${name} PROPERTIES EXPORT_NAME ${name})
  set_property(GLOBAL APPEND PROPERTY BELTCORE_MODULES beltcore_${name})
endfunction()

beltcore_module(common
  SOURCES src/common/error.cpp src/common/build_info.cpp
  DEPS Eigen3::Eigen SUNDIALS::generic)
set_source_files_properties(src/common/build_info.cpp PROPERTIES
  COMPILE_DEFINITIONS "BELTCORE_VERSION=\"${PROJECT_VERSION}\"")
beltcore_module(spec
  SOURCES src/spec/model_spec.cpp
  DEPS beltcore_common nlohmann_json::nlohmann_json)
beltcore_module(geometry
  SOURCES src/geometry/belt_path.cpp src/geometry/string_modes.cpp
          src/geometry/tooth_section.cpp src/geometry/layout.cpp
          src/geometry/layout_json.cpp
  DEPS beltcore_spec)

beltcore_module(integrator
  SOURCES src/integrator/ida_integrator.cpp src/integrator/klu_solver.cpp
          src/integrator/chain_factor.cpp
          src/integrator/serial_vector_ops.cpp
  DEPS beltcore_common SUNDIALS::ida SUNDIALS::KLU SUNDIALS::sunmatrixsparse
       SUNDIALS::nvecserial)

beltcore_module(dynamics
  SOURCES src/dynamics/multibody.cpp src/dynamics/force_elements.cpp
          src/dynamics/tooth_contact.cpp
  DEPS beltcore_integrator beltcore_spec)

beltcore_module(model
  SOURCES src/model/chain_placement.cpp src/model/belt_model.cpp
  DEPS beltcore_geometry beltcore_dynamics)

beltcore_module(march
  SOURCES src/march/simulate.cpp
  DEPS beltcore_model)

beltcore_module(sampling
  SOURCES src/sampling/harmonics.cpp src/sampling/span_probes.cpp
  DEPS beltcore_march)

# The stages of a simulation in order, one call (run()): the bindings and the executable.
beltcore_module(pipeline
  SOURCES src/pipeline/run.cpp src/pipeline/result_datasets.cpp
  DEPS beltcore_sampling)

# Boundary element acoustics: math only (no belt model). OpenMP for the assembly; the
# dense LU goes through BLAS when OpenBLAS is found (src/acoustics/dense_lu.hpp says why).
find_package(OpenMP REQUIRED COMPONENTS CXX)
set(BLA_VENDOR OpenBLAS)
find_package(BLAS)
beltcore_module(acoustics
  SOURCES src/acoustics/surface_mesh.cpp src/acoustics/mesh_shapes.cpp
          src/acoustics/helmholtz_integrals.cpp
          src/acoustics/dense_lu.cpp src/acoustics/radiation_solver.cpp
  DEPS beltcore_common)
target_link_libraries(beltcore_acoustics PRIVATE OpenMP::OpenMP_CXX)
if(BLAS_FOUND)
  set_source_files_properties(src/acoustics/dense_lu.cpp PROPERTIES
    COMPILE_DEFINITIONS EIGEN_USE_BLAS)
  target_link_libraries(beltcore_acoustics PRIVATE BLAS::BLAS)
  message(STATUS "beltcore: acoustics LU through BLAS (${BLAS_LIBRARIES})")
else()
  message(STATUS "beltcore: acoustics LU by Eigen alone (no OpenBLAS found; slower)")
endif()

if(BELTCORE_BUILD_APP)
  # HDF5 results file: only the executable writes it from C++ (Python uses h5py).
  find_package(HDF5 REQUIRED COMPONENTS C)
  beltcore_module(io
    SOURCES src/io/results_h5.cpp
    DEPS beltcore_pipeline)
  target_link_libraries(beltcore_io PRIVATE hdf5::hdf5)
  add_executable(beltcore-sim app/beltcore_sim.cpp)
  target_link_libraries(beltcore-sim PRIVATE beltcore_io beltcore_pipeline)
endif()

# Install. The wheel takes only beltcore-sim, into its scripts folder (the environment's
# bin/, beside `beltcore`); a plain build installs the engine for C++ programs too.
if(DEFINED SKBUILD)
  if(BELTCORE_BUILD_APP)
    install(TARGETS beltcore-sim RUNTIME DESTINATION ${SKBUILD_SCRIPTS_DIR})
  endif()
  return()
endif()
get_property(modules GLOBAL PROPERTY BELTCORE_MODULES)
install(TARGETS ${modules} EXPORT beltcoreTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
set(header_filter)
if(NOT BELTCORE_BUILD_APP)
  set(header_filter PATTERN io EXCLUDE)  # no io library without the executable
endif()
install(DIRECTORY include/beltcore DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} ${header_filter})
if(BELTCORE_BUILD_APP)
  install(TARGETS beltcore-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

include(CMakePackageConfigHelpers)
set(config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/beltcore)
install(EXPORT beltcoreTargets NAMESPACE beltcore:: DESTINATION ${config_dir})
set(BELTCORE_HAS_BLAS OFF)
if(BLAS_FOUND)
  set(BELTCORE_HAS_BLAS ON)
endif()
set(BELTCORE_HAS_IO ${BELTCORE_BUILD_APP})
configure_package_config_file(cmake/beltcoreConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/beltcoreConfig.cmake INSTALL_DESTINATION ${config_dir})
# 0.x: a minor version may change the API.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/beltcoreConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/beltcoreConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/beltcoreConfigVersion.cmake
        DESTINATION ${config_dir})
