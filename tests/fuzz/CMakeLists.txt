# Fuzz targets, one per parser (tests/fuzz/README.md). Each fuzz_<name>.cc
# defines LLVMFuzzerTestOneInput. Always built as a plain program over files
# (corpus_driver.cc), which the ctest fuzz.<name>.corpus runs over the seed
# corpus corpus/<name>/; with -DCERES_IK_FUZZ=ON (clang) also as a libFuzzer
# binary fuzz_<name>_libfuzzer for long runs.
# The libFuzzer binaries link only the readers and what they use (the
# skeleton, observations, SDP problem), not the solvers: a sanitized,
# coverage-instrumented build of the parsers alone is a few minutes.
if(CERES_IK_FUZZ)
  add_library(ceres_ik_parsers STATIC
    ${PROJECT_SOURCE_DIR}/ceres_ik/skeleton.cc
    ${PROJECT_SOURCE_DIR}/ceres_ik/observations.cc
    ${PROJECT_SOURCE_DIR}/ceres_ik/io/asf_amc.cc
    ${PROJECT_SOURCE_DIR}/ceres_ik/io/bvh.cc
    ${PROJECT_SOURCE_DIR}/ceres_ik/io/json_reader.cc
    ${PROJECT_SOURCE_DIR}/ceres_ik/io/limits_file.cc
    ${PROJECT_SOURCE_DIR}/ceres_ik/io/observations_json.cc
    ${PROJECT_SOURCE_DIR}/ceres_ik/io/skeleton_json.cc
    ${PROJECT_SOURCE_DIR}/ceres_ik/io/urdf.cc
    ${PROJECT_SOURCE_DIR}/sdp/problem.cc
    ${PROJECT_SOURCE_DIR}/sdp/sdpa_io.cc)
  target_include_directories(ceres_ik_parsers PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(ceres_ik_parsers PUBLIC Eigen3::Eigen glog::glog
                        Ceres::ceres PRIVATE nlohmann_json::nlohmann_json)
  if(CERES_IK_HAVE_URDFDOM)
    find_package(urdfdom QUIET)
    target_link_libraries(ceres_ik_parsers PRIVATE urdfdom::urdfdom_model)
    set_source_files_properties(${PROJECT_SOURCE_DIR}/ceres_ik/io/urdf.cc
      PROPERTIES COMPILE_DEFINITIONS CERES_IK_HAVE_URDFDOM)
  endif()
endif()
set(CERES_IK_FUZZ_TARGETS sdpa skeleton_json observations_json bvh asf amc
    limits urdf)
foreach(name ${CERES_IK_FUZZ_TARGETS})
  add_executable(fuzz_${name} fuzz_${name}.cc corpus_driver.cc)
  target_link_libraries(fuzz_${name} PRIVATE CeresIk::ceres_ik)
  add_test(NAME fuzz.${name}.corpus
    COMMAND fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz.${name}.corpus PROPERTIES
    PASS_REGULAR_EXPRESSION "ran [1-9][0-9]* inputs" TIMEOUT 120)
  if(CERES_IK_FUZZ)
    add_executable(fuzz_${name}_libfuzzer fuzz_${name}.cc)
    target_link_libraries(fuzz_${name}_libfuzzer PRIVATE ceres_ik_parsers)
    target_link_options(fuzz_${name}_libfuzzer PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
