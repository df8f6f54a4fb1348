# Tests of the SDP-IK layer (issue 4): relaxation, rounding, SdpIkProblem,
# agreement with csdp on exported instances; and the extension-dispatching
# skeleton loader.
foreach(name relaxation rounding sdp_ik_problem pose_evaluation skeleton_file
             csdp_agreement)
  ceres_ik_test(${name}_test
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/${name}_test.cc
    LIBS ceres_ik)
endforeach()
