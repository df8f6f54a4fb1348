cmake_minimum_required(VERSION 3.16)
project(CeresIk VERSION 0.1.0 LANGUAGES CXX)

# ceres_ik: globally optimal inverse kinematics of tree skeletons by a
# semidefinite relaxation (Burer-Monteiro, sdp/) seeding a Ceres refinement.
# Dependencies point one way: tools -> ceres_ik -> sdp.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CERES_IK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CERES_IK_BUILD_TOOLS "Build ik_tool, sdp_tool and the benchmarks" ON)
option(CERES_IK_BUILD_PYTHON
       "Build the Python module ceres_ik when pybind11 is found (python/)" ON)

include(GNUInstallDirs)

# Sanitizers and fuzzing (clang; .ci/run and tests/fuzz/README.md):
#   -DCERES_IK_SANITIZE=ON  every target with ASan + UBSan (aborting on the
#                           first report);
#   -DCERES_IK_FUZZ=ON      also libFuzzer coverage and the
#                           fuzz_<parser>_libfuzzer binaries (implies the
#                           sanitizers).
option(CERES_IK_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(CERES_IK_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(CERES_IK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CERES_IK_FUZZ needs clang (CXX=clang++)")
  endif()
  set(CERES_IK_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(CERES_IK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(glog REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# Headers are included as "ceres_ik/..." and "sdp/..." from the source root
# and installed under include/CeresIk/ so the two folder names do not pollute
# the system include directory.
set(CERES_IK_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/CeresIk)

add_subdirectory(sdp)
add_subdirectory(ceres_ik)
if(CERES_IK_BUILD_TOOLS)
  find_package(gflags REQUIRED)
  add_subdirectory(tools)
endif()
if(CERES_IK_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(CERES_IK_BUILD_PYTHON)
  get_filename_component(CERES_IK_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)
  add_subdirectory(python)
endif()

# The skeletons, demo flag files and the observation example, for the
# installed ik_tool: it finds "data/NAME" in <prefix>/share/ceres_ik/NAME
# when ./data/NAME does not exist (tools/cli_flags.h).
install(FILES data/README.md data/hand.json data/body.json data/hand.flags
              data/body.flags data/hand_observations.json
        DESTINATION ${CMAKE_INSTALL_DATADIR}/ceres_ik)

# Exported CMake package: find_package(CeresIk) gives CeresIk::ceres_ik and
# CeresIk::sdp.
include(CMakePackageConfigHelpers)
set(CERES_IK_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/CeresIk)
install(EXPORT CeresIkTargets NAMESPACE CeresIk:: DESTINATION ${CERES_IK_CMAKE_DIR})
configure_package_config_file(cmake/CeresIkConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/CeresIkConfig.cmake
  INSTALL_DESTINATION ${CERES_IK_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/CeresIkConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/CeresIkConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/CeresIkConfigVersion.cmake
        DESTINATION ${CERES_IK_CMAKE_DIR})
