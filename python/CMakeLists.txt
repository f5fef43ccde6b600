# SPDX-License-Identifier: MIT
# The Python module `rodem` (pybind11): built into BUILD/python (PYTHONPATH=BUILD/python), and
# installed into RODEM_PYTHON_INSTALL_DIR.
pybind11_add_module(rodem_python MODULE NO_EXTRAS module.cpp py_scene.cpp py_sim.cpp)
set_target_properties(rodem_python PROPERTIES OUTPUT_NAME rodem LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(rodem_python PRIVATE rodem::core rodem_warnings)
set(RODEM_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages CACHE STRING
    "where cmake --install puts the Python module (relative to the prefix)")
install(TARGETS rodem_python LIBRARY DESTINATION ${RODEM_PYTHON_INSTALL_DIR})
