# Tests of sequences, tracking and bone-length calibration (issue 5, items
# 3-5), and ctest checks of ik_tool's sequence mode (tools/ik_sequence.cc).
# Included by tests/CMakeLists.txt, which defines ceres_ik_test().
#
# Run as `cmake -DIK_TOOL=... -DARGS=a|b -DEXPECT=ok|fail [-DSTDOUT_REGEX=r]
# [-DSTDERR_REGEX=r] [-DJSON=f -DNUM_FRAMES=n] [-DFILES=a|b] -P
# sequence_tests.cmake` it is the checker one CLI test runs.
if(CMAKE_SCRIPT_MODE_FILE)
  include(${CMAKE_CURRENT_LIST_DIR}/ik_tool_check.cmake)
  string(REPLACE "|" ";" files "${FILES}")
  ik_tool_check_run(${JSON} ${files})
  if(EXPECT STREQUAL "fail")
    ik_tool_check_failure("${rc}" "${err}" "${STDERR_REGEX}")
    return()
  endif()
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "expected exit 0, got ${rc}")
  endif()
  if(STDOUT_REGEX AND NOT out MATCHES "${STDOUT_REGEX}")
    message(FATAL_ERROR "stdout does not match '${STDOUT_REGEX}'")
  endif()
  foreach(f ${files})
    if(NOT EXISTS "${f}")
      message(FATAL_ERROR "${f} was not written")
    endif()
  endforeach()
  if(JSON)
    file(READ "${JSON}" json)
    string(JSON n LENGTH "${json}" frames)
    if(NOT n EQUAL NUM_FRAMES)
      message(FATAL_ERROR "${JSON}: ${n} frames, expected ${NUM_FRAMES}")
    endif()
    math(EXPR last "${n} - 1")
    foreach(i RANGE ${last})
      foreach(check "frame;NUMBER" "cost_mm;NUMBER" "status;STRING"
                    "dofs;ARRAY")
        list(GET check 0 key)
        list(GET check 1 want)
        string(JSON type ERROR_VARIABLE e TYPE "${json}" frames ${i} ${key})
        if(e OR NOT type STREQUAL want)
          message(FATAL_ERROR "${JSON}: frames[${i}].${key}: ${type} ${e}")
        endif()
      endforeach()
    endforeach()
  endif()
  return()
endif()

foreach(name sequence_solver bone_calibration)
  if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/${name}_test.cc)
    ceres_ik_test(${name}_test
      SOURCES ${CMAKE_CURRENT_LIST_DIR}/${name}_test.cc
      LIBS ceres_ik)
  endif()
endforeach()

if(NOT TARGET ik_tool OR CMAKE_VERSION VERSION_LESS 3.19)
  return()
endif()
set(_seq_dir ${CMAKE_CURRENT_BINARY_DIR}/sequence_cli)
file(MAKE_DIRECTORY ${_seq_dir})
# A three-bone arm, 6 frames of motion (cm-sized numbers in mm).
file(WRITE ${_seq_dir}/arm.bvh
"HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Shoulder
  {
    OFFSET 0 100 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Elbow
    {
      OFFSET 0 300 0
      CHANNELS 1 Zrotation
      JOINT Wrist
      {
        OFFSET 0 250 0
        CHANNELS 2 Xrotation Zrotation
        End Site
        {
          OFFSET 0 80 0
        }
      }
    }
  }
}
MOTION
Frames: 6
Frame Time: 0.0333333
0 900 0 0 0 0 10 20 5 30 5 10
2 901 1 1 2 0 12 22 6 34 6 11
4 902 2 2 4 1 14 24 7 38 7 12
6 903 3 3 6 1 16 26 8 42 8 13
8 904 4 4 8 2 18 28 9 46 9 14
10 905 5 5 10 2 20 30 10 50 10 15
")

function(ceres_ik_sequence_cli_test name)
  cmake_parse_arguments(C ""
    "EXPECT;ARGS;STDOUT_REGEX;STDERR_REGEX;JSON;NUM_FRAMES;FILES" "" ${ARGN})
  add_test(NAME cli.${name}
    COMMAND ${CMAKE_COMMAND} -DIK_TOOL=$<TARGET_FILE:ik_tool>
      "-DARGS=${C_ARGS}" -DEXPECT=${C_EXPECT}
      "-DSTDOUT_REGEX=${C_STDOUT_REGEX}" "-DSTDERR_REGEX=${C_STDERR_REGEX}"
      "-DJSON=${C_JSON}" "-DNUM_FRAMES=${C_NUM_FRAMES}" "-DFILES=${C_FILES}"
      -P ${CMAKE_CURRENT_FUNCTION_LIST_FILE}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.${name} PROPERTIES TIMEOUT 120)
endfunction()

ceres_ik_sequence_cli_test(SequenceBvhMotion EXPECT ok
  ARGS "--motion=${_seq_dir}/arm.bvh|--noprogress|--threads=2|--chunk_frames=3|--output=${_seq_dir}/arm_fit.json|--output_csv=${_seq_dir}/arm_fit.csv|--output_bvh=${_seq_dir}/arm_fit.bvh"
  STDOUT_REGEX "recovered joints vs recorded: mean.*summary: 6 frame.s. .0 failed.*, 6 exact .*2 SDP-IK, 4 tracked"
  JSON ${_seq_dir}/arm_fit.json NUM_FRAMES 6
  FILES "${_seq_dir}/arm_fit.csv|${_seq_dir}/arm_fit.bvh")
ceres_ik_sequence_cli_test(SequenceFramesAndSdpEveryFrame EXPECT ok
  ARGS "--motion=${_seq_dir}/arm.bvh|--noprogress|--frames=1:6:2|--sdp_every_frame|--observe=end|--output=${_seq_dir}/arm_sdp.json"
  STDOUT_REGEX "summary: 3 frame.s. .0 failed.*3 SDP-IK, 0 tracked"
  JSON ${_seq_dir}/arm_sdp.json NUM_FRAMES 3)
ceres_ik_sequence_cli_test(SequenceCalibrateBones EXPECT ok
  ARGS "--motion=${_seq_dir}/arm.bvh|--noprogress|--calibrate_bones|--calibrated_skeleton=${_seq_dir}/arm_calibrated.json"
  STDOUT_REGEX "Bone calibration: 6 frames, 4 scales"
  FILES "${_seq_dir}/arm_calibrated.json")
ceres_ik_sequence_cli_test(SequenceAmcNeedsAsf EXPECT fail
  ARGS "--motion=${_seq_dir}/walk.amc"
  STDERR_REGEX "needs --skeleton=S.asf")
ceres_ik_sequence_cli_test(SequenceBadFrames EXPECT fail
  ARGS "--motion=${_seq_dir}/arm.bvh|--frames=1:x"
  STDERR_REGEX "--frames: 'x'")
ceres_ik_sequence_cli_test(SequenceEmptySelection EXPECT fail
  ARGS "--motion=${_seq_dir}/arm.bvh|--frames=10:20"
  STDERR_REGEX "selects no frame")
ceres_ik_sequence_cli_test(SequenceCalibratedSkeletonNeedsCalibration
  EXPECT fail
  ARGS "--motion=${_seq_dir}/arm.bvh|--calibrated_skeleton=${_seq_dir}/x.json"
  STDERR_REGEX "needs --calibrate_bones")
