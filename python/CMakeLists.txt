# The Python module `ceres_ik` (docs/python.md): pybind11 bindings over the
# library (src/), the pure-Python package around them (ceres_ik/: batch
# fitting on Dask) and its pytest suite (tests/), run by ctest.
#
# The interpreter is Debian's /usr/bin/python3 unless -DPython3_EXECUTABLE
# says otherwise: its dist-packages hold python3-numpy, python3-pybind11,
# python3-pytest and python3-dask, which a pyenv or venv python earlier on
# PATH would not see. Without pybind11 (or numpy) the module is skipped with
# the reason printed, and the ctest entry python_tests reports it as skipped.

set(CERES_IK_PYTHON_SKIP_REASON "")
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH
      "Python interpreter of the ceres_ik module (Debian's by default)")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(NOT Python3_FOUND)
  set(CERES_IK_PYTHON_SKIP_REASON
      "no Python 3 interpreter with development headers (Debian: python3-dev)")
else()
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy"
                  RESULT_VARIABLE numpy_rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT numpy_rc EQUAL 0)
    set(CERES_IK_PYTHON_SKIP_REASON
        "${Python3_EXECUTABLE} cannot import numpy (Debian: python3-numpy)")
  else()
    find_package(pybind11 2.6 CONFIG QUIET)
    if(NOT pybind11_FOUND)
      set(CERES_IK_PYTHON_SKIP_REASON
          "pybind11 not found (Debian: pybind11-dev python3-pybind11)")
    endif()
  endif()
endif()

if(CERES_IK_PYTHON_SKIP_REASON)
  message(STATUS "ceres_ik: Python module skipped: ${CERES_IK_PYTHON_SKIP_REASON}")
  if(CERES_IK_BUILD_TESTS)
    add_test(NAME python_tests COMMAND ${CMAKE_COMMAND} -E echo
             "python_tests skipped: ${CERES_IK_PYTHON_SKIP_REASON}")
    set_tests_properties(python_tests PROPERTIES
      SKIP_REGULAR_EXPRESSION "python_tests skipped")
  endif()
  return()
endif()
message(STATUS "ceres_ik: Python module for ${Python3_EXECUTABLE} "
               "(${Python3_VERSION}), pybind11 ${pybind11_VERSION}")

# The package is assembled in the build tree so that
# PYTHONPATH=build/python works without installing.
set(CERES_IK_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python)
pybind11_add_module(ceres_ik_python NO_EXTRAS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/module.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/options.cc
  ${PROJECT_SOURCE_DIR}/tools/ik_output.cc)
set_target_properties(ceres_ik_python PROPERTIES
  OUTPUT_NAME _ceres_ik
  LIBRARY_OUTPUT_DIRECTORY ${CERES_IK_PYTHON_BUILD_DIR}/ceres_ik)
target_include_directories(ceres_ik_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(ceres_ik_python PRIVATE ceres_ik
                      nlohmann_json::nlohmann_json)

file(GLOB CERES_IK_PYTHON_FILES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/ceres_ik/*.py)
set(copied "")
foreach(f ${CERES_IK_PYTHON_FILES})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${CERES_IK_PYTHON_BUILD_DIR}/ceres_ik/${name}
    COMMAND ${CMAKE_COMMAND} -E copy ${f} ${CERES_IK_PYTHON_BUILD_DIR}/ceres_ik/${name}
    DEPENDS ${f})
  list(APPEND copied ${CERES_IK_PYTHON_BUILD_DIR}/ceres_ik/${name})
endforeach()
add_custom_target(ceres_ik_python_files ALL DEPENDS ${copied})

# Install into the interpreter's site-packages under CMAKE_INSTALL_PREFIX:
# Debian's python3 gives lib/python3.11/dist-packages, so the default prefix
# /usr/local lands on its sys.path.
execute_process(COMMAND ${Python3_EXECUTABLE} -c
  "import os, sys, sysconfig
p = sysconfig.get_path('platlib')
for base in ('/usr/local', sysconfig.get_config_var('platbase'), sys.prefix):
    if base and p.startswith(base.rstrip('/') + '/'):
        print(os.path.relpath(p, base)); break
else:
    print('lib/python%d.%d/site-packages' % sys.version_info[:2])"
  OUTPUT_VARIABLE site_dir OUTPUT_STRIP_TRAILING_WHITESPACE)
set(CERES_IK_PYTHON_INSTALL_DIR ${site_dir} CACHE STRING
    "Install folder of the ceres_ik Python package, relative to CMAKE_INSTALL_PREFIX")
message(STATUS "ceres_ik: Python package installs to "
               "${CMAKE_INSTALL_PREFIX}/${CERES_IK_PYTHON_INSTALL_DIR}/ceres_ik")
install(TARGETS ceres_ik_python
        LIBRARY DESTINATION ${CERES_IK_PYTHON_INSTALL_DIR}/ceres_ik)
install(FILES ${CERES_IK_PYTHON_FILES}
        DESTINATION ${CERES_IK_PYTHON_INSTALL_DIR}/ceres_ik)

if(CERES_IK_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest"
                  RESULT_VARIABLE pytest_rc OUTPUT_QUIET ERROR_QUIET)
  if(pytest_rc EQUAL 0)
    # -p no:cacheprovider: nothing is written into the source tree.
    add_test(NAME python_tests
      COMMAND ${Python3_EXECUTABLE} -m pytest -v -rs -p no:cacheprovider
              ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python_tests PROPERTIES
      ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${CERES_IK_PYTHON_BUILD_DIR};CERES_IK_BINARY_DIR=${PROJECT_BINARY_DIR};CERES_IK_SOURCE_DIR=${PROJECT_SOURCE_DIR};CERES_IK_SHARED_DIR=${CERES_IK_SHARED_DIR}"
      TIMEOUT 1200)
  else()
    add_test(NAME python_tests COMMAND ${CMAKE_COMMAND} -E echo
             "python_tests skipped: ${Python3_EXECUTABLE} cannot import pytest (Debian: python3-pytest)")
    set_tests_properties(python_tests PROPERTIES
      SKIP_REGULAR_EXPRESSION "python_tests skipped")
  endif()
endif()
