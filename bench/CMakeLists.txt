# SPDX-License-Identifier: MIT
# Benchmark programs (docs/performance.md): not part of the test run; bench/bench*.sh build and
# run them. The chute programs look for LAMMPS's data beside the source tree as a last resort.
# LAMMPS's chute data ships compressed (bench/lammps_chute/data.chute.gz): unpacked here once.
set(RODEM_CHUTE_DATA ${CMAKE_CURRENT_BINARY_DIR}/lammps_chute/data.chute)
set(chute_gz ${CMAKE_CURRENT_SOURCE_DIR}/lammps_chute/data.chute.gz)
if(NOT EXISTS ${RODEM_CHUTE_DATA} OR ${chute_gz} IS_NEWER_THAN ${RODEM_CHUTE_DATA})
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/lammps_chute)
  execute_process(COMMAND gzip -dc ${chute_gz} OUTPUT_FILE ${RODEM_CHUTE_DATA} RESULT_VARIABLE gz_rc)
  if(NOT gz_rc EQUAL 0)
    message(WARNING "rodem: could not unpack ${chute_gz}: the chute benchmarks need data=PATH")
  endif()
endif()
add_executable(bench_chute chute.cpp)
target_link_libraries(bench_chute PRIVATE rodem::core rodem_warnings)
target_compile_definitions(bench_chute PRIVATE RODEM_CHUTE_DATA="${RODEM_CHUTE_DATA}")

# A probe of the chute target: the chute stepped by a kernel for single spheres only, with
# rodem's contact laws (not the solver; bench/README.md).
add_executable(bench_chute_kernel chute_kernel.cpp)
target_link_libraries(bench_chute_kernel PRIVATE rodem::core rodem_warnings)
target_compile_definitions(bench_chute_kernel PRIVATE RODEM_CHUTE_DATA="${RODEM_CHUTE_DATA}")

add_executable(bench_scaling scaling.cpp)
target_link_libraries(bench_scaling PRIVATE rodem::core rodem_warnings)

# The packed 3D hopper (hopper_scene.hpp) reads data/hopper_3d.toml from the source tree by default.
add_executable(bench_hopper hopper.cpp)
target_link_libraries(bench_hopper PRIVATE rodem::core rodem_warnings)
target_compile_definitions(bench_hopper PRIVATE RODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The CPU cost of an OpenMP thread's wait under the environment's wait policy.
add_executable(bench_wait_cost wait_cost.cpp)
target_link_libraries(bench_wait_cost PRIVATE rodem::core rodem_warnings)

# A Lees-Edwards shear box of spheres against the packed hopper bed, cost per sphere-step.
add_executable(bench_shear shear.cpp)
target_link_libraries(bench_shear PRIVATE rodem::core rodem_warnings)
target_compile_definitions(bench_shear PRIVATE RODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# A wall contact on a flat mesh of 1e5 triangles against one on a plane (docs/walls.md).
add_executable(bench_mesh mesh.cpp)
target_link_libraries(bench_mesh PRIVATE rodem::core rodem_warnings)

set(rodem_bench_targets bench_mesh bench_chute bench_chute_kernel bench_scaling bench_hopper bench_wait_cost bench_shear)

# Google Benchmark micro-benchmarks (Debian: libbenchmark-dev); skipped when it is missing.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(bench_micro micro.cpp)
  target_link_libraries(bench_micro PRIVATE rodem::core benchmark::benchmark rodem_warnings)
  target_compile_definitions(bench_micro PRIVATE RODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  list(APPEND rodem_bench_targets bench_micro)
else()
  message(STATUS "Google Benchmark not found: bench_micro is not built (apt-get install libbenchmark-dev)")
endif()

set_target_properties(${rodem_bench_targets} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
