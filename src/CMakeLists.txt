# SPDX-License-Identifier: MIT
add_library(rodem_core
  mass_properties.cpp
  contact/laws.cpp
  scene_toml.cpp
  run.cpp
  io/output.cpp
  io/vtk.cpp
  instantiate_2d.cpp
  instantiate_3d.cpp)
add_library(rodem::core ALIAS rodem_core)
target_include_directories(rodem_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rodem_core PUBLIC Eigen3::Eigen fmt::fmt PkgConfig::TOMLPP GSL::gsl
                      PRIVATE rodem_warnings)
if(OpenMP_CXX_FOUND)
  target_link_libraries(rodem_core PUBLIC OpenMP::OpenMP_CXX)
endif()

add_executable(rodem main.cpp)
target_link_libraries(rodem PRIVATE rodem::core CLI11::CLI11 rodem_warnings)
set_target_properties(rodem PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
