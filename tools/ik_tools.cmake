# ik_tool (the CLI) and ik_micro_bench (Google Benchmark of FK, residual and
# local solve).
add_executable(ik_tool ${CMAKE_CURRENT_LIST_DIR}/ik_tool.cc
                       ${CMAKE_CURRENT_LIST_DIR}/cli_flags.cc
                       ${CMAKE_CURRENT_LIST_DIR}/ik_run_summary.cc
                       ${CMAKE_CURRENT_LIST_DIR}/pose_file.cc
                       ${CMAKE_CURRENT_LIST_DIR}/ik_output.cc
                       ${CMAKE_CURRENT_LIST_DIR}/ik_sequence.cc
                       ${CMAKE_CURRENT_LIST_DIR}/sdp_ik_flags.cc
                       ${CMAKE_CURRENT_LIST_DIR}/svg.cc)
target_link_libraries(ik_tool PRIVATE ceres_ik gflags nlohmann_json::nlohmann_json)
install(TARGETS ik_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(ik_micro_bench ${CMAKE_CURRENT_LIST_DIR}/ik_micro_bench.cc)
  target_link_libraries(ik_micro_bench PRIVATE ceres_ik benchmark::benchmark)
  target_compile_definitions(ik_micro_bench PRIVATE
    CERES_IK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# ik_bench: the paper's experiments and the issue-4 comparisons.
if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/svg.cc)
  add_executable(ik_bench ${CMAKE_CURRENT_LIST_DIR}/ik_bench.cc
                          ${CMAKE_CURRENT_LIST_DIR}/sdp_ik_flags.cc
                          ${CMAKE_CURRENT_LIST_DIR}/svg.cc)
  target_link_libraries(ik_bench PRIVATE ceres_ik gflags)
endif()
