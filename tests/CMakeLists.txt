include(GoogleTest)

# Shared, read-only test data (../shared next to the checkout). Tests that use
# it skip with a printed reason when the folder is absent.
get_filename_component(CERES_IK_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)

# ceres_ik_test(NAME SOURCES a.cc b.cc LIBS lib...)
function(ceres_ik_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    CERES_IK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CERES_IK_SHARED_DIR="${CERES_IK_SHARED_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "CERES_IK_BINARY_DIR=${PROJECT_BINARY_DIR}")
endfunction()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sdp/CMakeLists.txt)
  add_subdirectory(sdp)
endif()
include(${CMAKE_CURRENT_SOURCE_DIR}/ceres_ik_tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/sdp_ik_tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/sequence_tests.cmake OPTIONAL)

# The exported package works for another project: install, build
# examples/consumer against it, run it.
add_test(NAME install_consumer
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer_test.sh
          ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
# The script fails (set -e) unless the consumer prints its "Local IK: cost"
# line and the installed ik_tool runs the demos from share/ceres_ik.
set_tests_properties(install_consumer PROPERTIES TIMEOUT 300)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/io/CMakeLists.txt)
  add_subdirectory(io)
endif()
add_subdirectory(fuzz)
include(${CMAKE_CURRENT_SOURCE_DIR}/examples_tests.cmake OPTIONAL)
