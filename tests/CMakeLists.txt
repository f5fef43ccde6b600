# SPDX-License-Identifier: MIT
# Every tests/**/NAME_test.cpp holds the Boost.Test suite NAME; each suite is one CTest entry, so
# the runner's summary names what failed. New tests need no edit here.
# Header-only Boost.Test (test_main.cpp includes boost/test/included/unit_test.hpp): linking the
# shared library as well would define its globals twice (a double free at exit under ASan).
find_package(Boost 1.74 REQUIRED)
find_package(GSL REQUIRED)  # the rotation test's Jacobi elliptic functions; rodem_core needs no GSL
file(GLOB_RECURSE test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(FILTER test_sources EXCLUDE REGEX "/parallel_test\\.cpp$")  # its own program, below
add_executable(rodem_tests test_main.cpp ${test_sources})
target_link_libraries(rodem_tests PRIVATE rodem::core Boost::headers GSL::gsl ZLIB::ZLIB rodem_warnings)
target_compile_definitions(rodem_tests PRIVATE RODEM_EXE="$<TARGET_FILE:rodem>"
                           RODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(rodem_tests rodem)
foreach(src ${test_sources})
  get_filename_component(suite ${src} NAME_WE)
  string(REGEX REPLACE "_test$" "" suite ${suite})
  add_test(NAME unit.${suite} COMMAND rodem_tests --run_test=${suite} --report_level=short)
  set_tests_properties(unit.${suite} PROPERTIES LABELS unit)
endforeach()

# The parallel room: a program of its own, whose main starts MPI before Boost.Test runs, on
# rodem_parallel alone. unit.parallel runs it as one process (in the MPI build: MPI without
# mpirun); the MPI build also runs it on 2 and 3 ranks (more ranks than cores: --oversubscribe,
# an Open MPI flag) and checks, quickly, that a program started without mpirun is one MPI rank.
# RODEM_EXPECT_RANKS is the number of ranks the test must see.
add_executable(parallel_test parallel_test.cpp)
target_link_libraries(parallel_test PRIVATE rodem::parallel Boost::headers rodem_warnings)
target_compile_definitions(parallel_test PRIVATE RODEM_PARALLEL_MPI=$<BOOL:${RODEM_MPI}>)
add_test(NAME unit.parallel COMMAND parallel_test --report_level=short)
set_tests_properties(unit.parallel PROPERTIES LABELS unit TIMEOUT 120 ENVIRONMENT RODEM_EXPECT_RANKS=1)
# Comm::abort ends the run (its exit code is not 0) rather than leave ranks waiting (a time-out
# fails whatever WILL_FAIL says).
add_test(NAME unit.parallel_abort COMMAND parallel_test)
set_tests_properties(unit.parallel_abort PROPERTIES LABELS unit TIMEOUT 60 WILL_FAIL ON ENVIRONMENT RODEM_TEST_ABORT=3)
if(RODEM_MPI)
  set(rodem_mpi_env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1)
  foreach(np 2 3)
    add_test(NAME mpi.parallel_np${np}
             COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe ${MPIEXEC_NUMPROC_FLAG} ${np} ${MPIEXEC_PREFLAGS}
                     $<TARGET_FILE:parallel_test> ${MPIEXEC_POSTFLAGS} --report_level=short)
    set_tests_properties(mpi.parallel_np${np} PROPERTIES LABELS mpi TIMEOUT 300 PROCESSORS ${np}
                         ENVIRONMENT "${rodem_mpi_env};RODEM_EXPECT_RANKS=${np}")
  endforeach()
  add_test(NAME mpi.singleton COMMAND parallel_test --run_test=comm/world --report_level=short)
  set_tests_properties(mpi.singleton PROPERTIES LABELS mpi TIMEOUT 60 ENVIRONMENT RODEM_EXPECT_RANKS=1)
  add_test(NAME mpi.abort_np3 COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe ${MPIEXEC_NUMPROC_FLAG} 3
                                      ${MPIEXEC_PREFLAGS} $<TARGET_FILE:parallel_test> ${MPIEXEC_POSTFLAGS})
  set_tests_properties(mpi.abort_np3 PROPERTIES LABELS mpi TIMEOUT 60 WILL_FAIL ON PROCESSORS 3
                       ENVIRONMENT "${rodem_mpi_env};RODEM_TEST_ABORT=3")
  # `rodem run` on 1, 2 and 3 processes: the serial run's bytes; bad input and a thin cut refused.
  add_test(NAME mpi.run COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/run_mpi.sh $<TARGET_FILE:rodem> ${MPIEXEC_EXECUTABLE}
                                ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/mpi_run)
  set_tests_properties(mpi.run PROPERTIES LABELS mpi TIMEOUT 600 PROCESSORS 3)
endif()

# The fuzzers (label long: building one with clang takes minutes; scripts/test.sh leaves them to
# `ctest -L long`, which CI runs). The scene loader under libFuzzer (clang, ASan, UBSan) for
# 20 s; skipped without clang.
add_test(NAME fuzz.scene_loader
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz.sh ${CMAKE_CURRENT_BINARY_DIR}/fuzz 20)
set_tests_properties(fuzz.scene_loader PROPERTIES LABELS "fuzz;long" SKIP_RETURN_CODE 77 TIMEOUT 600)
# The checkpoint's state checks and the solver's load under libFuzzer for 20 s (inputs that pass
# the checksums: a hand-made file); skipped without clang.
add_test(NAME fuzz.checkpoint_loader
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz.sh ${CMAKE_CURRENT_BINARY_DIR}/fuzz 20 checkpoint)
# Each accepted input is also stepped, so states the checks let through must not crash the solver.
set_tests_properties(fuzz.checkpoint_loader PROPERTIES LABELS "fuzz;long" SKIP_RETURN_CODE 77 TIMEOUT 1800)

# SIGKILL at a random moment, then --restart: outputs whole, final state bit for bit.
add_test(NAME unit.kill_restart COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/kill_restart.sh $<TARGET_FILE:rodem> ${PROJECT_SOURCE_DIR})
set_tests_properties(unit.kill_restart PROPERTIES LABELS unit TIMEOUT 300)

# The installed package: `cmake --install` of this build into a scratch prefix, then a small
# project (install_consumer/, no C++ standard of its own) found through find_package(rodem CONFIG)
# runs a drop-and-bounce; install.headers also compiles each installed header on its own (label
# long: a few minutes).
set(consumer_flags "")
if(RODEM_SANITIZE)
  set(consumer_flags "-fsanitize=address,undefined -fno-omit-frame-pointer")
endif()
foreach(what consumer headers)
  add_test(NAME install.${what}
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_${what} -DCXX=${CMAKE_CXX_COMPILER}
                   -DBUILD_TYPE=${CMAKE_BUILD_TYPE} "-DEXTRA_FLAGS=${consumer_flags}"
                   -DEACH_HEADER=$<STREQUAL:${what},headers>
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer/run.cmake)
endforeach()
set_tests_properties(install.consumer PROPERTIES LABELS install TIMEOUT 900)
set_tests_properties(install.headers PROPERTIES LABELS "install;long" TIMEOUT 1800)

# The Python module (python/): the pytest suites of tests/python, one CTest entry per file, and
# the examples of examples/python in their quick form, with the interpreter the module was built for.
if(TARGET rodem_python)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest" RESULT_VARIABLE rodem_no_pytest OUTPUT_QUIET ERROR_QUIET)
  set(rodem_py_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "RODEM_EXE=$<TARGET_FILE:rodem>" "MPLBACKEND=Agg"
                   "RODEM_BUILD_DIR=${PROJECT_BINARY_DIR}" "RODEM_CMAKE=${CMAKE_COMMAND}" "PYTHONDONTWRITEBYTECODE=1"
                   "RODEM_PYTHON_INSTALL_DIR=${RODEM_PYTHON_INSTALL_DIR}")
  if(rodem_no_pytest)
    message(STATUS "rodem: no pytest for ${Python3_EXECUTABLE}: the Python tests are not registered")
  else()
    file(GLOB rodem_py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
    foreach(src ${rodem_py_tests})
      get_filename_component(name ${src} NAME_WE)
      string(REGEX REPLACE "^test_" "" name ${name})
      add_test(NAME python.${name}
               COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${src}
               WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
      set_tests_properties(python.${name} PROPERTIES LABELS python ENVIRONMENT "${rodem_py_env}" TIMEOUT 300)
    endforeach()
  endif()
  file(GLOB rodem_py_examples CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/python/*.py)
  foreach(src ${rodem_py_examples})
    get_filename_component(name ${src} NAME_WE)
    add_test(NAME python.example.${name}
             COMMAND ${Python3_EXECUTABLE} ${src} --quick --out ${CMAKE_CURRENT_BINARY_DIR}/python_examples/${name})
    set_tests_properties(python.example.${name} PROPERTIES LABELS python ENVIRONMENT "${rodem_py_env}" TIMEOUT 300)
  endforeach()
endif()
