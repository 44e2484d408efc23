# One target per module; each links only to the modules upstream of it, so a
# dependency pointing the wrong way fails to build (../shared/STYLE.md item 1).
#   common <- spec <- geometry <- (bindings, app)
#   common <- integrator <- dynamics
#   (geometry, dynamics) <- model <- pipeline <- sampling <- io (HDF5, executable only)
#   common <- acoustics (BEM; OpenMP, and OpenBLAS for the dense LU when found)

function(beltcore_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(beltcore_${name} STATIC ${ARG_SOURCES})
  target_include_directories(beltcore_${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(beltcore_${name} PUBLIC ${ARG_DEPS})
  target_compile_options(beltcore_${name} PRIVATE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow>)
endfunction()

beltcore_module(common
  SOURCES src/common/error.cpp src/common/build_info.cpp
  DEPS Eigen3::Eigen SUNDIALS::generic)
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
  SOURCES src/dynamics/multibody.cpp src/dynamics/tooth_contact.cpp
  DEPS beltcore_integrator)

beltcore_module(model
  SOURCES src/model/chain_placement.cpp src/model/belt_model.cpp
  DEPS beltcore_geometry beltcore_dynamics)

beltcore_module(pipeline
  SOURCES src/pipeline/simulate.cpp
  DEPS beltcore_model)

beltcore_module(sampling
  SOURCES src/sampling/harmonics.cpp src/sampling/span_probes.cpp
  DEPS beltcore_pipeline)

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
    DEPS beltcore_sampling)
  target_include_directories(beltcore_io PRIVATE ${HDF5_INCLUDE_DIRS})
  target_link_libraries(beltcore_io PRIVATE ${HDF5_C_LIBRARIES})
  add_executable(beltcore-sim app/beltcore_sim.cpp)
  target_link_libraries(beltcore-sim PRIVATE beltcore_io)
endif()

# The wheel installs beltcore-sim into its scripts folder: the environment's bin/, beside
# the `beltcore` command.
if(DEFINED SKBUILD AND BELTCORE_BUILD_APP)
  install(TARGETS beltcore-sim RUNTIME DESTINATION ${SKBUILD_SCRIPTS_DIR})
endif()
