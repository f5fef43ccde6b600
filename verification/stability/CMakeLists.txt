# SPDX-License-Identifier: MIT
add_executable(rodem_stability stability.cpp)
target_link_libraries(rodem_stability PRIVATE rodem::core rodem_warnings)
set_target_properties(rodem_stability PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
