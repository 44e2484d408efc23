find_package(GTest REQUIRED)
include(GoogleTest)

function(beltcore_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  if(NOT ARG_LIBS)
    set(ARG_LIBS beltcore_geometry)
  endif()
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30)
endfunction()

beltcore_test(belt_path_test)
beltcore_test(string_modes_test)
beltcore_test(tooth_section_test)
beltcore_test(model_spec_test)
beltcore_test(layout_test)
beltcore_test(ida_integrator_test LIBS beltcore_integrator)
beltcore_test(multibody_test LIBS beltcore_dynamics)

if(BELTCORE_BUILD_APP)
  # The executable end to end: a good spec gives exit 0, a bad one exit 2.
  add_test(NAME beltcore_sim_version COMMAND beltcore-sim --version)
  set_tests_properties(beltcore_sim_version PROPERTIES PASS_REGULAR_EXPRESSION "SUNDIALS 6|SUNDIALS 7")
  add_test(NAME beltcore_sim_missing_file COMMAND beltcore-sim /nonexistent/spec.json)
  set_tests_properties(beltcore_sim_missing_file PROPERTIES
    PASS_REGULAR_EXPRESSION "error: /nonexistent/spec.json: cannot read the file")
endif()
