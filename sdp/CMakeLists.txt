# sdp/: a general low-rank (Burer-Monteiro) SDP solver. Needs Eigen and the
# logging header only; knows nothing about skeletons.
# Public headers: sdp/*.h. Implementation: sdp/*.cc and sdp/internal/*.{h,cc}
# (namespace ceres_ik::sdp::internal); of the internal headers only
# logging.h is installed, as before (the one logging header, used by ceres_ik/).
file(GLOB CERES_IK_SDP_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/internal/*.cc)
file(GLOB CERES_IK_SDP_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
file(GLOB CERES_IK_SDP_INTERNAL_HEADERS CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/internal/*.h)
add_library(ceres_ik_sdp ${CERES_IK_SDP_SOURCES} ${CERES_IK_SDP_HEADERS}
  ${CERES_IK_SDP_INTERNAL_HEADERS})
add_library(CeresIk::sdp ALIAS ceres_ik_sdp)
set_target_properties(ceres_ik_sdp PROPERTIES EXPORT_NAME sdp LINKER_LANGUAGE CXX)
target_include_directories(ceres_ik_sdp PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CERES_IK_INSTALL_INCLUDEDIR}>)
target_link_libraries(ceres_ik_sdp PUBLIC Eigen3::Eigen glog::glog)
target_compile_features(ceres_ik_sdp PUBLIC cxx_std_17)
install(TARGETS ceres_ik_sdp EXPORT CeresIkTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${CERES_IK_SDP_HEADERS} DESTINATION ${CERES_IK_INSTALL_INCLUDEDIR}/sdp)
install(FILES internal/logging.h DESTINATION ${CERES_IK_INSTALL_INCLUDEDIR}/sdp/internal)
