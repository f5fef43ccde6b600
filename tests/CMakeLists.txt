# SPDX-License-Identifier: MIT
find_package(Boost 1.74 REQUIRED COMPONENTS unit_test_framework)
add_executable(rodem_tests
  test_main.cpp
  mass_properties_test.cpp
  contact/laws_test.cpp
  contact/impact_test.cpp
  integrate/rotation_test.cpp
  scene_toml_test.cpp
  cli_test.cpp)
target_link_libraries(rodem_tests PRIVATE rodem::core Boost::unit_test_framework rodem_warnings)
target_compile_definitions(rodem_tests PRIVATE RODEM_EXE="$<TARGET_FILE:rodem>"
                           RODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(rodem_tests rodem)
# One CTest entry per suite, so the runner's summary names what failed.
foreach(suite mass_properties laws impact rotation scene_toml cli)
  add_test(NAME unit.${suite} COMMAND rodem_tests --run_test=${suite} --report_level=short)
  set_tests_properties(unit.${suite} PROPERTIES LABELS unit)
endforeach()
