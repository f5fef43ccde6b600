# SPDX-License-Identifier: MIT
# A project that uses an installed rodem: cmake -S . -B b -DCMAKE_PREFIX_PATH=<install prefix>.
# It sets no C++ standard: rodem::core carries the one its headers need.
cmake_minimum_required(VERSION 3.25)
project(rodem_consumer LANGUAGES CXX)
find_package(rodem 0.1 CONFIG REQUIRED)
add_executable(drop_bounce drop_bounce.cpp)
target_link_libraries(drop_bounce PRIVATE rodem::core)

# Every installed header compiles on its own (and twice: include guards): one translation unit
# per header found under the package's include directory.
get_target_property(rodem_includes rodem::core INTERFACE_INCLUDE_DIRECTORIES)
foreach(dir ${rodem_includes})
  if(EXISTS ${dir}/rodem/solver.hpp)
    set(rodem_include ${dir})
  endif()
endforeach()
if(NOT rodem_include)
  message(FATAL_ERROR "rodem::core names no include directory with rodem/solver.hpp: ${rodem_includes}")
endif()
file(GLOB_RECURSE rodem_headers RELATIVE ${rodem_include} ${rodem_include}/rodem/*.hpp)
set(rodem_header_tus "")
foreach(h ${rodem_headers})
  string(MAKE_C_IDENTIFIER ${h} name)
  set(tu ${CMAKE_CURRENT_BINARY_DIR}/headers/${name}.cpp)
  file(CONFIGURE OUTPUT ${tu} CONTENT "#include <${h}>\n#include <${h}>\n")
  list(APPEND rodem_header_tus ${tu})
endforeach()
list(LENGTH rodem_header_tus n)
message(STATUS "rodem_consumer: ${n} installed headers, one translation unit each")
add_library(each_header OBJECT ${rodem_header_tus})
target_link_libraries(each_header PRIVATE rodem::core)
