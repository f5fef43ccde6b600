# SPDX-License-Identifier: MIT
# The Python package `rodem` (pybind11): the extension rodem/_rodem*.so with rodem/__init__.py,
# its type stubs (__init__.pyi) and the py.typed marker, built into BUILD/python/rodem
# (PYTHONPATH=BUILD/python) and installed into RODEM_PYTHON_INSTALL_DIR/rodem.
set(rodem_py_dir ${PROJECT_BINARY_DIR}/python/rodem)
pybind11_add_module(rodem_python MODULE NO_EXTRAS module.cpp py_scene.cpp py_sim.cpp)
set_target_properties(rodem_python PROPERTIES OUTPUT_NAME _rodem LIBRARY_OUTPUT_DIRECTORY ${rodem_py_dir})
target_compile_definitions(rodem_python PRIVATE RODEM_VERSION="${PROJECT_VERSION}")
target_link_libraries(rodem_python PRIVATE rodem::core rodem_warnings)
set(rodem_py_files __init__.py __init__.pyi py.typed)
foreach(f ${rodem_py_files})
  configure_file(rodem/${f} ${rodem_py_dir}/${f} COPYONLY)
endforeach()
# A BUILD/python/rodem.*.so is no file of this build (the package directory would be imported
# first anyway): removed.
file(GLOB rodem_py_stale ${PROJECT_BINARY_DIR}/python/rodem.*.so)
if(rodem_py_stale)
  file(REMOVE ${rodem_py_stale})
endif()

# Where the interpreter's own scheme puts packages, relative to the prefix: on Debian
# lib/python3.X/dist-packages (its posix_local scheme, minus the local/ it adds: the prefix
# /usr/local gives /usr/local/lib/python3.X/dist-packages, on /usr/bin/python3's path, as is
# /usr/lib/python3.X/dist-packages for the prefix /usr); elsewhere lib/python3.X/site-packages.
execute_process(
  COMMAND ${Python3_EXECUTABLE} -c
          "import sysconfig as s; sch = s.get_default_scheme(); p = s.get_path('platlib', sch, {'base': '/B', 'platbase': '/B'}); p = p[len('/B/'):]; print(p[len('local/'):] if sch == 'posix_local' and p.startswith('local/') else p, end='')"
  OUTPUT_VARIABLE rodem_py_default RESULT_VARIABLE rodem_py_rc)
if(NOT rodem_py_rc EQUAL 0 OR rodem_py_default STREQUAL "")
  set(rodem_py_default ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages)
endif()
set(RODEM_PYTHON_INSTALL_DIR ${rodem_py_default} CACHE STRING
    "where cmake --install puts the Python package rodem/ (relative to the prefix)")
# (Debian's lib/python3/dist-packages is on the path only under the prefix /usr, the scheme's
# directory under /usr and /usr/local alike: the scheme's is taken.)
if(RODEM_PYTHON_INSTALL_DIR STREQUAL "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages")
  set_property(CACHE RODEM_PYTHON_INSTALL_DIR PROPERTY VALUE ${rodem_py_default})
endif()
install(TARGETS rodem_python LIBRARY DESTINATION ${RODEM_PYTHON_INSTALL_DIR}/rodem)
install(FILES rodem/__init__.py rodem/__init__.pyi rodem/py.typed DESTINATION ${RODEM_PYTHON_INSTALL_DIR}/rodem)
