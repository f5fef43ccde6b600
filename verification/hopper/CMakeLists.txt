# SPDX-License-Identifier: MIT
# Hopper study: the Beverloo fit used by scripts/beverloo.sh.
find_package(GSL REQUIRED)
add_executable(rodem_beverloo_fit beverloo_fit.cpp)
target_link_libraries(rodem_beverloo_fit PRIVATE GSL::gsl)
set_target_properties(rodem_beverloo_fit PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

if(RODEM_BUILD_TESTS)
  # The main job's hopper check (check_discharge.py) on discharge.csv files of an emptied and an
  # arched hopper.
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME verify.hopper_check COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_discharge_test.py)
    set_tests_properties(verify.hopper_check PROPERTIES LABELS verify TIMEOUT 30)
  endif()
endif()
