# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.25)
project(rodem VERSION 0.1 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# No program here reads errno after a math function: without it, std::sqrt is one instruction
# (no test and library call for a negative argument, which gives NaN either way). The same bits
# come out (the silo discharge and the verification harness compared), ~4 % faster.
add_compile_options(-fno-math-errno)

option(RODEM_BUILD_TESTS "Build the unit tests" ${PROJECT_IS_TOP_LEVEL})
option(RODEM_BUILD_VERIFICATION "Build the verification harness" ${PROJECT_IS_TOP_LEVEL})
option(RODEM_BUILD_PERF "Build the benchmarks (bench/; run by bench/bench*.sh)" ${PROJECT_IS_TOP_LEVEL})
option(RODEM_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(RODEM_BUILD_PYTHON "Build the Python module (python/) when pybind11 and NumPy are found" ON)
option(RODEM_PASS_CYCLES "Measurement build: count the force blocks' cycles (one thread), printed at exit" OFF)
option(RODEM_MPI "Build the distributed (MPI) engine" OFF)

# The instruction set, chosen at configure time (docs/performance.md#instruction-sets):
# "generic" (the default: x86-64 with SSE2, the code Debian's LAMMPS and LIGGGHTS are built
# as), "native" (this machine's, as detected by the compiler), or any -march level
# (x86-64-v3: AVX2 and FMA; x86-64-v4: AVX-512). Each build is deterministic, but a wider one
# moves results in the last bits (Eigen's 3x3 matrix-vector products round in another order
# with wider packets), as does RODEM_FMA (a fused product rounds once); bench/bench_simd.sh measures
# by how much.
set(RODEM_SIMD "generic" CACHE STRING "Instruction set: generic, native, or a -march level (x86-64-v3, x86-64-v4)")
option(RODEM_FMA "Let the compiler fuse products and sums into FMA instructions (moves the last bits)" OFF)
if(NOT RODEM_SIMD STREQUAL "generic")
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag("-march=${RODEM_SIMD}" RODEM_SIMD_OK)
  if(NOT RODEM_SIMD_OK)
    message(FATAL_ERROR "RODEM_SIMD=${RODEM_SIMD}: the compiler does not take -march=${RODEM_SIMD}")
  endif()
  add_compile_options(-march=${RODEM_SIMD})
endif()
if(NOT RODEM_FMA)
  add_compile_options(-ffp-contract=off)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(CLI11 CONFIG REQUIRED)
find_package(OpenMP)
find_package(ZLIB REQUIRED)  # the checkpoints' CRC-32
find_package(assimp REQUIRED)  # mesh walls (STL, OBJ)
if(RODEM_MPI)
  # The parallel room (src/rodem/parallel): MPI, and Zoltan's recursive coordinate bisection.
  # Debian's Zoltan (libtrilinos-zoltan-dev) is found by its header and library alone.
  set(MPI_CXX_SKIP_MPICXX ON)  # mpi.h without the deprecated C++ bindings: the C API is used
  find_package(MPI REQUIRED COMPONENTS CXX)
  find_path(ZOLTAN_INCLUDE_DIR zoltan.h PATH_SUFFIXES trilinos REQUIRED)
  find_library(ZOLTAN_LIBRARY NAMES trilinos_zoltan zoltan REQUIRED)
endif()

# The Python module needs an interpreter with NumPy: Debian's (/usr/bin/python3, where
# python3-numpy and python3-pybind11 install) unless Python3_EXECUTABLE names another.
# (Not under the sanitizers: an instrumented module cannot load into an uninstrumented python3.)
if(RODEM_BUILD_PYTHON AND NOT RODEM_SANITIZE)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
  if(Python3_FOUND AND Python3_NumPy_FOUND)
    find_package(pybind11 2.10 CONFIG)
  endif()
  if(NOT pybind11_FOUND)
    message(STATUS "rodem: no pybind11 or NumPy for ${Python3_EXECUTABLE}: the Python module is not built")
  endif()
endif()

add_library(rodem_warnings INTERFACE)
target_compile_options(rodem_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(RODEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(RODEM_PASS_CYCLES)
  add_compile_definitions(RODEM_PASS_CYCLES)
endif()

include(GNUInstallDirs)
add_subdirectory(src)
if(RODEM_BUILD_PYTHON AND NOT RODEM_SANITIZE AND pybind11_FOUND)
  add_subdirectory(python)
endif()
if(RODEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RODEM_BUILD_VERIFICATION)
  # Each study folder with a CMakeLists.txt builds its own programs.
  foreach(dir verification verification/friction verification/stability verification/hopper)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endif()
if(RODEM_BUILD_PERF)
  add_subdirectory(bench)
endif()

# `cmake --install BUILD --prefix P`: the rodem binary, rodem_core, its headers and a CMake
# package, so that find_package(rodem CONFIG) gives rodem::core.
include(CMakePackageConfigHelpers)
set(RODEM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/rodem)
install(TARGETS rodem_core rodem_parallel EXPORT rodemTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS rodem RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY src/rodem DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp" PATTERN "detail" EXCLUDE)
install(EXPORT rodemTargets NAMESPACE rodem:: DESTINATION ${RODEM_INSTALL_CMAKEDIR})
set(RODEM_WITH_OPENMP ${OpenMP_CXX_FOUND})
set(RODEM_WITH_MPI ${RODEM_MPI})
configure_package_config_file(cmake/rodemConfig.cmake.in ${PROJECT_BINARY_DIR}/rodemConfig.cmake
                              INSTALL_DESTINATION ${RODEM_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/rodemConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/rodemConfig.cmake ${PROJECT_BINARY_DIR}/rodemConfigVersion.cmake
        DESTINATION ${RODEM_INSTALL_CMAKEDIR})
