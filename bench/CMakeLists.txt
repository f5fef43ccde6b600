# SPDX-License-Identifier: MIT
# Benchmark programs (issue 7): not part of the test run; scripts/bench.sh builds and runs them.
add_executable(bench_chute chute.cpp)
target_link_libraries(bench_chute PRIVATE rodem::core rodem_warnings)

add_executable(bench_scaling scaling.cpp)
target_link_libraries(bench_scaling PRIVATE rodem::core rodem_warnings)

set_target_properties(bench_chute bench_scaling PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
