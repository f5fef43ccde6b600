# SPDX-License-Identifier: MIT
add_executable(rodem_stability stability.cpp)
target_link_libraries(rodem_stability PRIVATE rodem::core rodem_warnings)
set_target_properties(rodem_stability PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
add_executable(rodem_conservation conservation.cpp)
target_link_libraries(rodem_conservation PRIVATE rodem::core rodem_warnings)
set_target_properties(rodem_conservation PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# Reduced conservation check (the full 1e6-step study runs in the main job with --full).
add_test(NAME verify.conservation COMMAND rodem_conservation ${CMAKE_BINARY_DIR}/conservation_check 100000)
set_tests_properties(verify.conservation PROPERTIES LABELS verify)
