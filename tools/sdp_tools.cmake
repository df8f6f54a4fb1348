# sdp_tool: solve an SDPA file; sdp_bench: sdp/ vs csdp on the same files.
add_executable(sdp_tool ${CMAKE_CURRENT_LIST_DIR}/sdp_tool.cc
               ${CMAKE_CURRENT_LIST_DIR}/sdp_solver_flags.cc)
target_link_libraries(sdp_tool PRIVATE CeresIk::sdp gflags glog::glog)
add_executable(sdp_bench ${CMAKE_CURRENT_LIST_DIR}/sdp_bench.cc
               ${CMAKE_CURRENT_LIST_DIR}/sdp_solver_flags.cc)
target_link_libraries(sdp_bench PRIVATE CeresIk::sdp gflags glog::glog)
install(TARGETS sdp_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
get_filename_component(CERES_IK_SHARED_SDPLIB ${PROJECT_SOURCE_DIR}/../shared/sdplib ABSOLUTE)
target_compile_definitions(sdp_bench PRIVATE CERES_IK_SHARED_SDPLIB="${CERES_IK_SHARED_SDPLIB}")
