# SPDX-License-Identifier: MIT
add_library(rodem_core
  mass_properties.cpp
  contact/laws.cpp
  scene_toml.cpp
  scene_tables.cpp
  scene_keys.cpp
  scene_box.cpp
  io/stress.cpp
  run.cpp
  run_outputs.cpp
  simulation.cpp
  run_checks.cpp
  restart.cpp
  run_state.cpp
  io/output.cpp
  io/checkpoint.cpp
  io/out_dir.cpp
  io/run_files.cpp
  io/vtk.cpp
  neighbor/neighbor_list.cpp
  instantiate_2d.cpp
  instantiate_3d.cpp)
add_library(rodem::core ALIAS rodem_core)
set_target_properties(rodem_core PROPERTIES EXPORT_NAME core)
target_include_directories(rodem_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The warning flags are for this tree only (BUILD_INTERFACE: not part of the installed package).
target_link_libraries(rodem_core PUBLIC Eigen3::Eigen fmt::fmt PkgConfig::TOMLPP
                      PRIVATE ZLIB::ZLIB $<BUILD_INTERFACE:rodem_warnings>)
if(TARGET pybind11::module)
  # Linked into the Python module too. Without semantic interposition the compiler may inline
  # and call directly as in code that is not position-independent.
  set_target_properties(rodem_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(rodem_core PRIVATE -fno-semantic-interposition)
endif()
if(OpenMP_CXX_FOUND)
  target_link_libraries(rodem_core PUBLIC OpenMP::OpenMP_CXX)
endif()

add_executable(rodem main.cpp)
target_link_libraries(rodem PRIVATE rodem::core CLI11::CLI11 rodem_warnings)
target_compile_definitions(rodem PRIVATE RODEM_VERSION="${PROJECT_VERSION}")
set_target_properties(rodem PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
