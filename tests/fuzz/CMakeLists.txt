# Fuzz targets, one per parser (tests/fuzz/README.md). Each fuzz_<name>.cc
# defines LLVMFuzzerTestOneInput. Always built as a plain program over files
# (corpus_driver.cc), which the ctest fuzz.<name>.corpus runs over the seed
# corpus corpus/<name>/; with -DCERES_IK_FUZZ=ON (clang) also as a libFuzzer
# binary fuzz_<name>_libfuzzer for long runs.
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
    target_link_libraries(fuzz_${name}_libfuzzer PRIVATE CeresIk::ceres_ik)
    target_link_options(fuzz_${name}_libfuzzer PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
