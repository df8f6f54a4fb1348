# ctest checks of ik_tool: bad input exits non-zero with a one-line
# "ik_tool: <reason>" on stderr; good input exits 0, prints a BriefReport
# style summary and --output writes JSON with top-level cost_mm (number),
# status (string) and timings_ms (object).
#
# The file has two roles. Included from ceres_ik_tests.cmake it registers the
# tests; run as `cmake -DIK_TOOL=... -DARGS=a|b|c -DEXPECT=fail|ok ... -P
# cli_tests.cmake` it is the checker one test runs (ARGS separated by '|',
# since ';' would split the add_test argument).
#
#   EXPECT=fail  STDERR_REGEX: regex the single stderr line must match.
#   EXPECT=ok    stdout must have a "...: cost <x> mm" summary line (or,
#                with --quiet, the run summary's "cost median <x>");
#                STDOUT_REGEX: regex stdout must match too (optional);
#                STDOUT_NOT_REGEX: regex stdout must not match (optional);
#                OUTPUT: JSON file ik_tool was told to write (optional);
#                OUTPUT_REGEX: regex that file's text must match (optional).

if(CMAKE_SCRIPT_MODE_FILE)
  include(${CMAKE_CURRENT_LIST_DIR}/ik_tool_check.cmake)
  ik_tool_check_run(${OUTPUT})
  if(EXPECT STREQUAL "fail")
    ik_tool_check_failure("${rc}" "${err}" "${STDERR_REGEX}")
    # E.g. "^$": the run failed before printing (and solving) anything.
    if(STDOUT_REGEX AND NOT out MATCHES "${STDOUT_REGEX}")
      message(FATAL_ERROR "stdout does not match '${STDOUT_REGEX}'")
    endif()
  elseif(EXPECT STREQUAL "ok")
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "expected exit 0, got ${rc}")
    endif()
    # The BriefReport-style line of any --method: "...: cost <x> mm" (local)
    # or "..., cost <x> mm" (sdp_ik, after the status).
    if(NOT out MATCHES "([:,] cost [0-9.e+-]+ mm|cost median [0-9.e+-]+)")
      message(FATAL_ERROR "stdout has no 'cost ... mm' summary line")
    endif()
    if(STDOUT_REGEX AND NOT out MATCHES "${STDOUT_REGEX}")
      message(FATAL_ERROR "stdout does not match '${STDOUT_REGEX}'")
    endif()
    if(STDOUT_NOT_REGEX AND out MATCHES "${STDOUT_NOT_REGEX}")
      message(FATAL_ERROR "stdout matches '${STDOUT_NOT_REGEX}'")
    endif()
    if(OUTPUT)
      if(NOT EXISTS "${OUTPUT}")
        message(FATAL_ERROR "--output file ${OUTPUT} was not written")
      endif()
      file(READ "${OUTPUT}" json)
      # Several frames: the fields are checked on the first.
      set(at "")
      string(JSON num_frames ERROR_VARIABLE no_frames LENGTH "${json}" frames)
      if(NOT no_frames)
        set(at frames 0)
      endif()
      foreach(check "cost_mm;NUMBER" "status;STRING" "timings_ms;OBJECT")
        list(GET check 0 key)
        list(GET check 1 want)
        string(JSON type ERROR_VARIABLE json_error TYPE "${json}" ${at} ${key})
        if(json_error)
          message(FATAL_ERROR "${OUTPUT}: '${key}': ${json_error}")
        endif()
        if(NOT type STREQUAL want)
          message(FATAL_ERROR "${OUTPUT}: '${key}' is ${type}, expected ${want}")
        endif()
      endforeach()
      string(JSON cost GET "${json}" ${at} cost_mm)
      if(cost LESS 0)
        message(FATAL_ERROR "${OUTPUT}: cost_mm = ${cost} < 0")
      endif()
      string(JSON num_timings LENGTH "${json}" ${at} timings_ms)
      if(num_timings LESS 1)
        message(FATAL_ERROR "${OUTPUT}: timings_ms is empty")
      endif()
      if(OUTPUT_REGEX AND NOT json MATCHES "${OUTPUT_REGEX}")
        message(FATAL_ERROR "${OUTPUT} does not match '${OUTPUT_REGEX}'")
      endif()
    endif()
  else()
    message(FATAL_ERROR "EXPECT must be 'fail' or 'ok', got '${EXPECT}'")
  endif()
  return()
endif()

if(NOT TARGET ik_tool)
  return()
endif()
# string(JSON) in the checker needs CMake 3.19.
if(CMAKE_VERSION VERSION_LESS 3.19)
  message(STATUS "ik_tool CLI tests need CMake >= 3.19; skipped")
  return()
endif()

set(_cli_dir ${CMAKE_CURRENT_BINARY_DIR}/cli)
file(MAKE_DIRECTORY ${_cli_dir})
# Inputs the tests need: a skeleton with a syntax error on line 3, and
# observation files for data/hand.json (one good, one with an unknown joint).
file(WRITE ${_cli_dir}/bad_syntax_skeleton.json
  "{\n  \"joints\": [\n    {\"name\": \"root\",, }\n  ]\n}\n")
file(WRITE ${_cli_dir}/hand_observations.json
  "{\"format\": \"ceres_ik/observations\", \"version\": 1,\n"
  " \"joints\": [{\"name\": \"wrist\", \"position\": [0, 0, 0]},\n"
  "            {\"name\": \"index_tip\", \"position\": [20, 170, 30]},\n"
  "            {\"name\": \"middle_tip\", \"position\": [0, 180, 35]},\n"
  "            {\"name\": \"thumb_tip\", \"position\": [60, 80, 40]}]}\n")
file(WRITE ${_cli_dir}/unknown_joint_observations.json
  "{\"joints\": [{\"name\": \"wrist\", \"position\": [0, 0, 0]},\n"
  "            {\"name\": \"elbow\", \"position\": [1, 2, 3]}]}\n")

# A two-frame BVH whose second frame puts the root at 1e300 mm.
file(WRITE ${_cli_dir}/far_frame.bvh
  "HIERARCHY\nROOT hips\n{\n  OFFSET 0 0 0\n"
  "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
  "  JOINT knee\n  {\n    OFFSET 0 -40 0\n    CHANNELS 1 Xrotation\n"
  "    End Site\n    {\n      OFFSET 0 -40 0\n    }\n  }\n}\n"
  "MOTION\nFrames: 2\nFrame Time: 0.033333\n0 0 0 0 0 0 10\n"
  "1e300 0 0 0 0 0 20\n")

# Issue 19's bad inputs (a file each test writes).
file(WRITE ${_cli_dir}/huge_root.bvh
  "HIERARCHY\nROOT hips\n{\n  OFFSET 1e308 0 0\n"
  "  CHANNELS 4 Xposition Yposition Zposition Xrotation\n"
  "  End Site\n  {\n    OFFSET 0 -40 0\n  }\n}\n"
  "MOTION\nFrames: 1\nFrame Time: 0.033333\n1e308 0 0 0\n")
file(WRITE ${_cli_dir}/no_channels.bvh
  "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n}\nMOTION\nFrames: 30000000\n"
  "Frame Time: 0.1\n")
file(WRITE ${_cli_dir}/small.asf
  ":units\n  length 1.0\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n"
  "  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n:bonedata\n"
  "  begin\n    name upper\n    direction 1 0 0\n    length 2\n"
  "    axis 0 0 0 XYZ\n    dof rx\n  end\n:hierarchy\n  begin\n"
  "    root upper\n  end\n")
file(WRITE ${_cli_dir}/huge_root.amc "1\nroot 1e308 0 0 0 0 0\nupper 0\n")
file(MAKE_DIRECTORY ${_cli_dir}/dir.json)

set(_hand ${PROJECT_SOURCE_DIR}/data/hand.json)
set(_body ${PROJECT_SOURCE_DIR}/data/body.json)

# ceres_ik_cli_test(NAME EXPECT fail|ok ARGS a|b|c [STDERR_REGEX r]
#                   [STDOUT_REGEX r] [OUTPUT file])
function(ceres_ik_cli_test name)
  cmake_parse_arguments(C ""
    "EXPECT;ARGS;STDERR_REGEX;STDOUT_REGEX;STDOUT_NOT_REGEX;OUTPUT;OUTPUT_REGEX"
    "" ${ARGN})
  add_test(NAME cli.${name}
    COMMAND ${CMAKE_COMMAND}
      -DIK_TOOL=$<TARGET_FILE:ik_tool>
      "-DARGS=${C_ARGS}"
      -DEXPECT=${C_EXPECT}
      "-DSTDERR_REGEX=${C_STDERR_REGEX}"
      "-DSTDOUT_REGEX=${C_STDOUT_REGEX}"
      "-DSTDOUT_NOT_REGEX=${C_STDOUT_NOT_REGEX}"
      "-DOUTPUT=${C_OUTPUT}"
      "-DOUTPUT_REGEX=${C_OUTPUT_REGEX}"
      -P ${CMAKE_CURRENT_FUNCTION_LIST_FILE}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.${name} PROPERTIES TIMEOUT 60)
endfunction()

# ---- Bad input: non-zero exit and one line naming the problem. ----
ceres_ik_cli_test(NoSkeleton EXPECT fail ARGS "--synthetic_seed=1"
  STDERR_REGEX "--skeleton is required")
ceres_ik_cli_test(MissingSkeletonFile EXPECT fail
  ARGS "--skeleton=${_cli_dir}/no_such_file.json|--synthetic_seed=1"
  STDERR_REGEX "no_such_file.json: cannot open")
ceres_ik_cli_test(SkeletonSyntaxError EXPECT fail
  ARGS "--skeleton=${_cli_dir}/bad_syntax_skeleton.json|--synthetic_seed=1"
  STDERR_REGEX "bad_syntax_skeleton.json:3:[0-9]+: JSON syntax error")
ceres_ik_cli_test(UnknownMethod EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--method=newton"
  STDERR_REGEX "--method.*newton")
ceres_ik_cli_test(UnknownLocalMethod EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--method=local|--local_method=gauss"
  STDERR_REGEX "--local_method.*gauss")
ceres_ik_cli_test(ZeroStarts EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--num_starts=0"
  STDERR_REGEX "num_starts")
# Messages name the CLI flag, not the library option (limit_weight).
ceres_ik_cli_test(NegativeLambda EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--method=local|--limits=penalty|--lambda=-1"
  STDERR_REGEX "--lambda must be finite and >= 0")
ceres_ik_cli_test(NoObservations EXPECT fail ARGS "--skeleton=${_hand}"
  STDERR_REGEX "--observations=FILE or --synthetic_seed")
ceres_ik_cli_test(BadObservedSet EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--observe=some"
  STDERR_REGEX "--observe.*some")
ceres_ik_cli_test(NegativeNoise EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--noise_mm=-2"
  STDERR_REGEX "--noise_mm")
ceres_ik_cli_test(MissingObservationsFile EXPECT fail
  ARGS "--skeleton=${_hand}|--observations=${_cli_dir}/no_such_obs.json"
  STDERR_REGEX "no_such_obs.json: cannot open")
ceres_ik_cli_test(UnknownObservedJoint EXPECT fail
  ARGS "--skeleton=${_hand}|--observations=${_cli_dir}/unknown_joint_observations.json"
  STDERR_REGEX "unknown_joint_observations.json: /joints/1/name: unknown joint 'elbow'")
ceres_ik_cli_test(UnexpectedArgument EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|stray"
  STDERR_REGEX "unexpected argument 'stray'")
# A NaN or out-of-range number is an error, never a silent default (the
# -1 of the sdp_ik flags is the only "default" value).
ceres_ik_cli_test(NanSdpTimeLimit EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--sdp_max_time_s=nan"
  STDERR_REGEX "--sdp_max_time_s must be > 0")
ceres_ik_cli_test(NegativeFallbackStarts EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--fallback_starts=-4"
  STDERR_REGEX "--fallback_starts must be >= 0, or -1 for the default .got -4.")
ceres_ik_cli_test(ZeroSdpIterations EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--sdp_max_iterations=0"
  STDERR_REGEX "--sdp_max_iterations must be >= 1")
ceres_ik_cli_test(NanBvhUnit EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--bvh_mm_per_unit=nan"
  STDERR_REGEX "--bvh_mm_per_unit must be finite and > 0")
ceres_ik_cli_test(NanCalibrationPrior EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--calibration_prior=nan"
  STDERR_REGEX "--calibration_prior must be finite and >= 0")
# The out-of-range frame fails by name; the run exits non-zero.
# The out-of-range frame is rejected when the file is read, naming its line
# (it used to fail later as "1 frame(s) failed").
ceres_ik_cli_test(MotionFrameOutOfRange EXPECT fail
  ARGS "--motion=${_cli_dir}/far_frame.bvh|--observe=all|--noprogress"
  STDERR_REGEX "far_frame.bvh:20: frame 1: the root position .* is out of range")
# Issue 19: OFFSET 1e308 plus Xposition 1e308 overflowed to inf and
# --motion aborted on Check failed: pose.IsValidFor(skeleton).
ceres_ik_cli_test(MotionHugeRootPosition EXPECT fail
  ARGS "--motion=${_cli_dir}/huge_root.bvh|--observe=all|--noprogress"
  STDERR_REGEX "huge_root.bvh:14: frame 0: the root position .* is out of range")
ceres_ik_cli_test(MotionHugeAmcRootPosition EXPECT fail
  ARGS "--motion=${_cli_dir}/huge_root.amc|--skeleton=${_cli_dir}/small.asf|--observe=all|--noprogress"
  STDERR_REGEX "huge_root.amc:1: frame 1: the root position .* is out of range")
# Issue 19: a 69-byte BVH without channels and 'Frames: 30000000' aborted
# (bad_alloc after 2.8 GB).
ceres_ik_cli_test(BvhNoChannelsHugeFrames EXPECT fail
  ARGS "--skeleton=${_cli_dir}/no_channels.bvh|--synthetic_seed=1"
  STDERR_REGEX "no_channels.bvh:7: 'Frames: 30000000' but the hierarchy has no channels")
# Issue 19: a directory read as an empty file.
ceres_ik_cli_test(SkeletonIsADirectory EXPECT fail
  ARGS "--skeleton=${_cli_dir}/dir.json|--synthetic_seed=1"
  STDERR_REGEX "dir.json: is a directory, not a file")
# Issue 19: --output into a missing directory failed only after the solve,
# with no reason; now before anything is solved (stdout empty).
ceres_ik_cli_test(UnwritableOutput EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--method=local|--num_starts=1|--output=${_cli_dir}/no_such_dir/out.json"
  STDERR_REGEX "--output=.*/no_such_dir/out.json: directory '.*/no_such_dir' does not exist"
  STDOUT_REGEX "^$")
ceres_ik_cli_test(UnwritableSequenceCsv EXPECT fail
  ARGS "--motion=${_cli_dir}/far_frame.bvh|--noprogress|--output_csv=${_cli_dir}/no_such_dir/fit.csv"
  STDERR_REGEX "--output_csv=.*: directory '.*/no_such_dir' does not exist"
  STDOUT_REGEX "^$")

# ---- Good input. ----
if(EXISTS ${PROJECT_SOURCE_DIR}/data/hand.flags)
  set(_hand_demo_args "--flagfile=data/hand.flags")
else()
  # data/hand.flags does not exist yet: the same demo with explicit flags.
  set(_hand_demo_args
      "--skeleton=data/hand.json|--synthetic_seed=1|--observe=all|--method=local|--num_starts=5")
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/data/body.flags)
  ceres_ik_cli_test(BodyDemo EXPECT ok
    ARGS "--flagfile=data/body.flags|--output=${_cli_dir}/body_demo.json"
    OUTPUT ${_cli_dir}/body_demo.json)
endif()
ceres_ik_cli_test(HandDemo EXPECT ok
  ARGS "${_hand_demo_args}|--output=${_cli_dir}/hand_demo.json"
  OUTPUT ${_cli_dir}/hand_demo.json)
# The "Done when" command: best cost and how many of the 20 starts fitted.
ceres_ik_cli_test(HandTwentyStarts EXPECT ok
  ARGS "--skeleton=data/hand.json|--synthetic_seed=7|--observe=all|--method=local|--num_starts=20"
  STDOUT_REGEX "Local IK: cost [0-9.e+-]+ mm, 20 start\\(s\\), [0-9]+ exact")
# SDP-IK (the default method): the summary has the bound, gap and stages.
ceres_ik_cli_test(HandSdpIk EXPECT ok
  ARGS "--skeleton=data/hand.json|--synthetic_seed=2|--observe=all|--output=${_cli_dir}/hand_sdp_ik.json"
  STDOUT_REGEX "SDP-IK: [a-z_]+, cost [0-9.e+-]+ mm, f [0-9.e+-]+ mm\\^2, lower bound [-0-9.e+inf]+ mm\\^2, gap .* \\(sdp [0-9.]+, rounding [0-9.]+, refinement [0-9.]+\\)"
  OUTPUT ${_cli_dir}/hand_sdp_ik.json)
ceres_ik_cli_test(BodyEndNoisy EXPECT ok
  ARGS "--skeleton=data/body.json|--synthetic_seed=3|--observe=end|--noise_mm=5|--method=local|--num_starts=3|--output=${_cli_dir}/body_end.json"
  OUTPUT ${_cli_dir}/body_end.json)
ceres_ik_cli_test(HandObservationsFile EXPECT ok
  ARGS "--skeleton=${_hand}|--observations=${_cli_dir}/hand_observations.json|--method=local|--num_starts=2|--output=${_cli_dir}/hand_file.json"
  OUTPUT ${_cli_dir}/hand_file.json)

# ---- Issue 17: flags that do not apply are errors naming flag and mode ----
# (on main every one of these ran, ignoring the flag).
ceres_ik_cli_test(FramesNeedAFileOrMotion EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--frames=0:2"
  STDERR_REGEX "--frames does not apply to single frames with --method=sdp_ik on a synthetic pose")
ceres_ik_cli_test(NumStartsNotForSdpIk EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--num_starts=5"
  STDERR_REGEX "--num_starts does not apply to single frames with --method=sdp_ik")
ceres_ik_cli_test(ExportSdpaNotForLocal EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--method=local|--export_sdpa=${_cli_dir}/x.dat-s"
  STDERR_REGEX "--export_sdpa does not apply to single frames with --method=local")
# The relaxation (docs/sdp_ik.md Sec. 8): a noisy hand with every joint
# observed, which the Gram relaxation does not certify (its gap is 0.785 mm^2
# here), certified by the moment relaxation; bad values and misplaced
# family lists are errors.
ceres_ik_cli_test(MomentRelaxationCertifiesANoisyHand EXPECT ok
  ARGS "--skeleton=${_hand}|--synthetic_seed=2|--noise_mm=2|--observe=all|--relaxation=moment"
  STDOUT_REGEX "certified_global_optimum")
ceres_ik_cli_test(GramRelaxationDoesNotCertifyIt EXPECT ok
  ARGS "--skeleton=${_hand}|--synthetic_seed=2|--noise_mm=2|--observe=all"
  STDOUT_REGEX "not_certified")
ceres_ik_cli_test(UnknownRelaxation EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--relaxation=shor"
  STDERR_REGEX "--relaxation must be gram or moment")
ceres_ik_cli_test(UnknownMomentFamily EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--relaxation=moment|--moment_families=O2,Q"
  STDERR_REGEX "--moment_families: unknown family 'Q'")
ceres_ik_cli_test(MomentFamiliesNeedTheMomentRelaxation EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--moment_families=O2"
  STDERR_REGEX "--moment_families does not apply")
ceres_ik_cli_test(RotationCutsNotForTheMomentRelaxation EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--relaxation=moment|--rotation_cuts=all"
  STDERR_REGEX "--rotation_cuts does not apply")
ceres_ik_cli_test(SdpFlagNotForLocal EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--method=local|--sdp_max_iterations=5"
  STDERR_REGEX "--sdp_max_iterations does not apply to single frames with --method=local")
ceres_ik_cli_test(LambdaNeedsPenalty EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--method=local|--lambda=10"
  STDERR_REGEX "--lambda does not apply .*--limits=penalty")
ceres_ik_cli_test(PenaltyNotForSdpIk EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--limits=penalty"
  STDERR_REGEX "--limits does not apply to single frames with --method=sdp_ik")
ceres_ik_cli_test(SequenceFlagWithoutSequence EXPECT fail
  ARGS "--skeleton=${_hand}|--observations=data/hand_observations.json|--threads=2"
  STDERR_REGEX "--threads does not apply to single frames with --method=sdp_ik")
ceres_ik_cli_test(SvgNotForSequence EXPECT fail
  ARGS "--skeleton=${_hand}|--observations=data/hand_observations.json|--sequence|--svg=${_cli_dir}/s.svg"
  STDERR_REGEX "--svg does not apply to sequence mode .--sequence.")
ceres_ik_cli_test(ObserveNotForAFile EXPECT fail
  ARGS "--skeleton=${_hand}|--observations=data/hand_observations.json|--noise_mm=3"
  STDERR_REGEX "--noise_mm does not apply")
ceres_ik_cli_test(LineSearchCannotBound EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--method=local|--local_method=lbfgs"
  STDERR_REGEX "--local_method=lbfgs cannot bound the angles.*--limits=penalty")
ceres_ik_cli_test(LimitsTakesAMode EXPECT fail
  ARGS "--skeleton=${_hand}|--synthetic_seed=1|--limits=my_limits.txt"
  STDERR_REGEX "--limits must be constraint or penalty .*--limits_file")
if(CERES_IK_HAVE_URDFDOM)
  # A prismatic joint: the message names ik_tool's flag (on main it named
  # UrdfImportOptions::skip_unsupported_joints).
  file(WRITE ${_cli_dir}/slider.urdf
    "<robot name='slider'><link name='base'/><link name='cart'/>"
    "<joint name='rail' type='prismatic'><parent link='base'/>"
    "<child link='cart'/><axis xyz='1 0 0'/>"
    "<limit lower='0' upper='1' effort='1' velocity='1'/></joint></robot>\n")
  ceres_ik_cli_test(UrdfMessageNamesTheFlag EXPECT fail
    ARGS "--skeleton=${_cli_dir}/slider.urdf|--synthetic_seed=1"
    STDERR_REGEX "pass --skip_unsupported_joints to import it")
endif()

# ---- Issue 17: limits, summaries, --quiet, JSON ----
# Local IK keeps the limits by default and says so; the penalty is labelled.
ceres_ik_cli_test(LocalBoundsByDefault EXPECT ok
  ARGS "--skeleton=${_hand}|--synthetic_seed=4|--observe=end|--noise_mm=10|--method=local|--num_starts=3|--output=${_cli_dir}/local_bounds.json"
  STDOUT_REGEX "joint limits as constraints.*limits as bounds.*max limit violation 0 deg .within limits."
  OUTPUT ${_cli_dir}/local_bounds.json
  OUTPUT_REGEX "\"certified\": false,\n[^\n]*\"cost_mm\"[^\n]*\n[^\n]*\n[^\n]*\"max_error_mm\": [0-9][^\n]*\n[^\n]*\"max_limit_violation_deg\": 0\\.0,\n[^\n]*\"num_starts\": 3,\n[^\n]*\"num_exact_starts\": [0-9]+,\n[^\n]*\"best_start\": [0-9]+,")
ceres_ik_cli_test(PenaltyIsLabelled EXPECT ok
  ARGS "--skeleton=${_hand}|--synthetic_seed=4|--method=local|--num_starts=2|--limits=penalty|--lambda=50"
  STDOUT_REGEX "eq. .16. penalty.*may violate")
# Integers as integers, certified in every mode (on main 4.0, and no
# "certified" outside sdp_ik).
ceres_ik_cli_test(JsonIntegers EXPECT ok
  ARGS "--skeleton=${_hand}|--synthetic_seed=2|--output=${_cli_dir}/json_integers.json"
  OUTPUT ${_cli_dir}/json_integers.json
  OUTPUT_REGEX "\"certified\": true,.*\"sdp_early_stop_iterations\": -?[0-9]+,")
# A multi-frame file: --frames selects, one line of totals ends the run, and
# --quiet drops the per-frame lines.
ceres_ik_cli_test(MultiFrameSummaryQuiet EXPECT ok
  ARGS "--skeleton=data/hand.json|--observations=data/hand_observations.json|--frames=0:5:2|--quiet"
  STDOUT_REGEX "3 frame.s. from file data/hand_observations.json\nik_tool: summary: 3 frame.s. .0 failed., [0-9]+ certified, cost median [0-9.e+-]+ p90 [0-9.e+-]+ max [0-9.e+-]+ mm, max per-joint error [0-9.e+-]+ mm.*frame time median [0-9.e+-]+ p90 [0-9.e+-]+ ms"
  STDOUT_NOT_REGEX "\nframe [0-9]+:")
# Sequence mode on a real file: no "observe=file, noise r_max 0 mm" label,
# per-frame certified and integer chunk in the JSON.
ceres_ik_cli_test(SequenceFileLabels EXPECT ok
  ARGS "--skeleton=data/hand.json|--observations=data/hand_observations.json|--sequence|--noprogress|--output=${_cli_dir}/sequence_file.json"
  STDOUT_REGEX "5 frame.s. from file data/hand_observations.json\n.*ik_tool: summary: 5 frame.s. .0 failed., [0-9]+ certified, cost median .*0 outside the limits"
  STDOUT_NOT_REGEX "observe=file|noise r_max 0 mm|exact"
  OUTPUT ${_cli_dir}/sequence_file.json
  OUTPUT_REGEX "\"method\": \"sequence\".*\"certified\": (true|false),.*\"chunk\": 0,")

# --helpshort lists all of ik_tool's flags (on main: ik_tool.cc's only).
add_test(NAME cli.HelpShortListsEveryFlag
  COMMAND ${CMAKE_COMMAND} -DIK_TOOL=$<TARGET_FILE:ik_tool>
          -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_LIST_DIR}/helpshort_check.cmake)
# Every ik_tool command in README.md and docs/ik_tool.md runs (on main the
# obs.json example failed).
add_test(NAME cli.DocumentedCommandsRun
  COMMAND ${CMAKE_COMMAND} -DIK_TOOL=$<TARGET_FILE:ik_tool>
          -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${_cli_dir}/docs_run
          -P ${CMAKE_CURRENT_LIST_DIR}/docs_commands_check.cmake)
set_tests_properties(cli.DocumentedCommandsRun PROPERTIES TIMEOUT 300)

# --evaluate_pose judges a given pose (here HandSdpIk's result) without
# solving: the same certificate, and a verdict for a pose moved outside.
set_tests_properties(cli.HandSdpIk PROPERTIES FIXTURES_SETUP hand_sdp_ik_result)
ceres_ik_cli_test(EvaluatePoseOfAResultFile EXPECT ok
  ARGS "--skeleton=data/hand.json|--synthetic_seed=2|--observe=all|--evaluate_pose=${_cli_dir}/hand_sdp_ik.json|--output=${_cli_dir}/evaluated.json"
  STDOUT_REGEX "frame 0: check: Pose: cost [0-9.e+-]+ mm.*within limits.*: certified\n"
  OUTPUT ${_cli_dir}/evaluated.json
  OUTPUT_REGEX "\"status\": \"evaluated\",\n  \"certified\": true,")
set_tests_properties(cli.EvaluatePoseOfAResultFile PROPERTIES
  FIXTURES_REQUIRED hand_sdp_ik_result)
ceres_ik_cli_test(EvaluatePoseNeedsOnePerFrame EXPECT fail
  ARGS "--skeleton=data/hand.json|--observations=data/hand_observations.json|--evaluate_pose=${_cli_dir}/hand_sdp_ik.json"
  STDERR_REGEX "has 1 pose.s. for 5 frame.s.")
set_tests_properties(cli.EvaluatePoseNeedsOnePerFrame PROPERTIES
  FIXTURES_REQUIRED hand_sdp_ik_result)
