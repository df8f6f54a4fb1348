# Tests of the SDP-IK layer (issue 4): relaxation, rounding, SdpIkProblem,
# agreement with csdp on exported instances; and the extension-dispatching
# skeleton loader.
foreach(name relaxation moment_relaxation moment_csdp rounding sdp_ik_problem
        skeleton_file
        csdp_agreement)
  ceres_ik_test(${name}_test
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/${name}_test.cc
    LIBS ceres_ik)
endforeach()

# EvaluatePose (issue 17): any pose against observations, limits and an
# SDP-IK bound.
ceres_ik_test(pose_evaluation_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/pose_evaluation_test.cc
  LIBS ceres_ik)
