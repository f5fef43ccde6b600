# SPDX-License-Identifier: MIT
# rodem_parallel: the parallel room (rodem/parallel/), the only code that sees MPI and Zoltan.
# Its headers are the same in both builds; the sources are the serial ones or the MPI ones.
# Position-independent: it is linked into the Python module too.
if(RODEM_MPI)
  add_library(rodem_parallel STATIC rodem/parallel/comm_mpi.cpp rodem/parallel/partition_zoltan.cpp)
  target_include_directories(rodem_parallel PRIVATE ${ZOLTAN_INCLUDE_DIR})
  target_link_libraries(rodem_parallel PRIVATE MPI::MPI_CXX ${ZOLTAN_LIBRARY})
else()
  add_library(rodem_parallel STATIC rodem/parallel/comm_serial.cpp rodem/parallel/partition_serial.cpp)
endif()
add_library(rodem::parallel ALIAS rodem_parallel)
target_compile_features(rodem_parallel PUBLIC cxx_std_20)
set_target_properties(rodem_parallel PROPERTIES EXPORT_NAME parallel POSITION_INDEPENDENT_CODE ON)
target_include_directories(rodem_parallel PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(rodem_parallel PRIVATE $<BUILD_INTERFACE:rodem_warnings>)

# rodem_core: one room per folder of src/rodem/, each with its public headers and their
# implementation side by side; detail/ folders hold what only the library itself includes.
add_library(rodem_core
  rodem/mass_properties.cpp
  rodem/instantiate_2d.cpp
  rodem/instantiate_3d.cpp
  rodem/contact/laws.cpp
  rodem/neighbor/neighbor_list.cpp
  rodem/scene/scene_toml.cpp
  rodem/scene/scene_tables.cpp
  rodem/scene/scene_keys.cpp
  rodem/scene/scene_box.cpp
  rodem/mesh/mesh_file.cpp
  rodem/run/run.cpp
  rodem/run/run_outputs.cpp
  rodem/run/simulation.cpp
  rodem/run/run_checks.cpp
  rodem/run/restart.cpp
  rodem/run/run_state.cpp
  rodem/io/stress_csv.cpp
  rodem/io/csv_series.cpp
  rodem/io/output.cpp
  rodem/io/checkpoint.cpp
  rodem/io/out_dir.cpp
  rodem/io/run_files.cpp
  rodem/io/vtk.cpp
  rodem/io/wall_forces_csv.cpp)
add_library(rodem::core ALIAS rodem_core)
# Its headers are C++20 (std::numbers, concepts): a consumer gets the standard with the target.
target_compile_features(rodem_core PUBLIC cxx_std_20)
set_target_properties(rodem_core PROPERTIES EXPORT_NAME core)
target_include_directories(rodem_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The warning flags are for this tree only (BUILD_INTERFACE: not part of the installed package).
target_link_libraries(rodem_core PUBLIC Eigen3::Eigen fmt::fmt PkgConfig::TOMLPP rodem_parallel
                      PRIVATE ZLIB::ZLIB assimp::assimp $<BUILD_INTERFACE:rodem_warnings>)
if(TARGET pybind11::module)
  # Linked into the Python module too. Without semantic interposition the compiler may inline
  # and call directly as in code that is not position-independent.
  set_target_properties(rodem_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(rodem_core PRIVATE -fno-semantic-interposition)
endif()
if(OpenMP_CXX_FOUND)
  target_link_libraries(rodem_core PUBLIC OpenMP::OpenMP_CXX)
endif()

add_executable(rodem cli/main.cpp)
target_link_libraries(rodem PRIVATE rodem::core CLI11::CLI11 rodem_warnings)
target_compile_definitions(rodem PRIVATE RODEM_VERSION="${PROJECT_VERSION}" RODEM_SIMD_NAME="${RODEM_SIMD}"
                          RODEM_FMA_ON=$<BOOL:${RODEM_FMA}>)
set_target_properties(rodem PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
