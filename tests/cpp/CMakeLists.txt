find_package(GTest REQUIRED)
include(GoogleTest)

# Every test has the label "fast", or "slow" if it takes more than a second or so (SLOW:
# gtest filter patterns, "Suite.Name:Suite.*"); the sanitizer build runs the fast ones
# (ctest -L fast).
function(beltcore_test name)
  cmake_parse_arguments(ARG "" "SLOW" "LIBS" ${ARGN})
  if(NOT ARG_LIBS)
    set(ARG_LIBS beltcore_geometry)
  endif()
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  if(ARG_SLOW)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 TEST_FILTER "-${ARG_SLOW}"
                         PROPERTIES LABELS fast)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 TEST_FILTER "${ARG_SLOW}"
                         PROPERTIES LABELS slow)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES LABELS fast)
  endif()
endfunction()

beltcore_test(belt_path_test)
beltcore_test(string_modes_test)
beltcore_test(tooth_section_test)
beltcore_test(model_spec_test)
beltcore_test(layout_test)
beltcore_test(ida_integrator_test LIBS beltcore_integrator)
beltcore_test(serial_vector_ops_test LIBS beltcore_integrator)
# The kernels are internal to the integrator module.
target_include_directories(serial_vector_ops_test PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src/integrator)
beltcore_test(klu_solver_test LIBS beltcore_integrator)
target_include_directories(klu_solver_test PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src/integrator)
beltcore_test(multibody_test LIBS beltcore_dynamics)
beltcore_test(tooth_contact_test LIBS beltcore_dynamics)
beltcore_test(belt_model_test LIBS beltcore_sampling
  SLOW "*SpanRingsAt*:*SynchronousKinematics:*EnergyAtTolerance*:*TorqueTransferAtLowSpeed:*ReusedJacobianCostsNoConvergence:*WatchingOnlyNearbyContactsChangesNothing:*PreloadAdjusterMeetsThePreloadOnTheRelaxedChain")
beltcore_test(span_probes_test LIBS beltcore_sampling)
beltcore_test(land_model_test LIBS beltcore_sampling
  SLOW "LandModel.StringDepartsAndArrivesAsAContinuousCord")
beltcore_test(pipeline_test LIBS beltcore_pipeline)
beltcore_test(bem_test LIBS beltcore_acoustics OpenMP::OpenMP_CXX
  SLOW "SphereTest.*:StripTest.PowerConvergesUnderRefinement:RigidPlaneTest.MonopoleAbovePlaneAgainstImageSource")

if(BELTCORE_BUILD_APP)
  # The executable end to end: a good spec gives exit 0, a bad one exit 2.
  add_test(NAME beltcore_sim_version COMMAND beltcore-sim --version)
  set_tests_properties(beltcore_sim_version PROPERTIES LABELS fast)
  set_tests_properties(beltcore_sim_version PROPERTIES PASS_REGULAR_EXPRESSION "SUNDIALS 6|SUNDIALS 7")
  add_test(NAME beltcore_sim_missing_file COMMAND beltcore-sim --layout /nonexistent/spec.json)
  set_tests_properties(beltcore_sim_missing_file PROPERTIES LABELS fast
    PASS_REGULAR_EXPRESSION "error: /nonexistent/spec.json: cannot read the file")
endif()

# An installed tree builds and runs a program of its own (consumer.cmake): the package
# file, the exported targets and their dependencies, the headers and the libraries.
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
          -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DGENERATOR=${CMAKE_GENERATOR} -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 120 LABELS slow)
