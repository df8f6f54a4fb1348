# ctest checks of sdp_tool and sdp_bench (issue 3, item 5): a file solves
# and prints `objective:` equal to csdp's value; a malformed file and a bad
# flag exit non-zero with a message naming the line or the flag.
#
# Run as `cmake -DTOOL=... -DARGS=a|b -DEXPECT=ok|fail -DREGEX=r -P
# sdp_tool_tests.cmake` it is the checker of one test (ARGS separated by '|').

if(CMAKE_SCRIPT_MODE_FILE)
  string(REPLACE "|" ";" args "${ARGS}")
  execute_process(COMMAND ${TOOL} ${args} RESULT_VARIABLE rc
                  OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(EXPECT STREQUAL "ok" AND NOT rc EQUAL 0)
    message(FATAL_ERROR "expected exit 0, got ${rc}:\n${out}${err}")
  endif()
  if(EXPECT STREQUAL "fail")
    if(NOT rc MATCHES "^[0-9]+$" OR rc EQUAL 0)
      message(FATAL_ERROR "expected a non-zero exit, got '${rc}'")
    endif()
  endif()
  if(NOT "${out}${err}" MATCHES "${REGEX}")
    message(FATAL_ERROR "output does not match '${REGEX}':\n${out}${err}")
  endif()
  return()
endif()

if(NOT TARGET sdp_tool OR NOT TARGET sdp_bench)
  return()
endif()

set(_dir ${CMAKE_CURRENT_BINARY_DIR}/sdp_tool_cli)
file(MAKE_DIRECTORY ${_dir})
# max tr(X) s.t. tr(X) = 1, X 2 x 2 PSD: optimum 1 (csdp prints 1.0000000e+00).
file(WRITE ${_dir}/trace.dat-s
  "1\n1\n2\n1.0\n0 1 1 1 1.0\n0 1 2 2 1.0\n1 1 1 1 1.0\n1 1 2 2 1.0\n")
# x_1 + x_2 = -1 over an LP block: primal infeasible (csdp: "primal
# infeasible" on the same file).
file(WRITE ${_dir}/infeasible.dat-s
  "1\n1\n-2\n-1.0\n0 1 1 1 1.0\n0 1 2 2 1.0\n1 1 1 1 1.0\n1 1 2 2 1.0\n")
# Line 5 has a column index that is not a number.
file(WRITE ${_dir}/bad_line5.dat-s "1\n1\n2\n1.0\n0 1 1 x 1.0\n")

# sdp_tool_test(NAME TOOL target | PROGRAM path EXPECT ok|fail ARGS a|b REGEX r)
function(sdp_tool_test name)
  cmake_parse_arguments(T "" "TOOL;PROGRAM;EXPECT;ARGS;REGEX" "" ${ARGN})
  if(T_TOOL)
    set(T_PROGRAM $<TARGET_FILE:${T_TOOL}>)
  endif()
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -DTOOL=${T_PROGRAM} "-DARGS=${T_ARGS}"
            -DEXPECT=${T_EXPECT} "-DREGEX=${T_REGEX}"
            -P ${CMAKE_CURRENT_FUNCTION_LIST_FILE})
  set_tests_properties(${name} PROPERTIES TIMEOUT 60)
endfunction()

sdp_tool_test(sdp_tool.SolvesAFile TOOL sdp_tool EXPECT ok
  ARGS "${_dir}/trace.dat-s"
  REGEX "objective: 1\n.*termination: CONVERGENCE")
# Exit 4 with the Farkas bound.
sdp_tool_test(sdp_tool.InfeasibleFileIsProvenInfeasible TOOL sdp_tool
  EXPECT fail ARGS "${_dir}/infeasible.dat-s"
  REGEX "termination: PRIMAL_INFEASIBLE\nfarkas_bound: [0-9]")
# The external solver's verdict on the same file (skipped without csdp).
find_program(CERES_IK_CSDP csdp)
if(CERES_IK_CSDP)
  sdp_tool_test(sdp_tool.InfeasibleFileCsdpAgrees PROGRAM ${CERES_IK_CSDP}
    EXPECT fail ARGS "${_dir}/infeasible.dat-s" REGEX "primal infeasible")
endif()
sdp_tool_test(sdp_tool.MalformedFileNamesTheLine TOOL sdp_tool EXPECT fail
  ARGS "${_dir}/bad_line5.dat-s" REGEX "bad_line5.dat-s:5: ")
sdp_tool_test(sdp_tool.BadInnerSolver TOOL sdp_tool EXPECT fail
  ARGS "${_dir}/trace.dat-s|--inner_solver=newton"
  REGEX "--inner_solver must be automatic, trust_region or lbfgs")
sdp_tool_test(sdp_tool.NanGapTolerance TOOL sdp_tool EXPECT fail
  ARGS "${_dir}/trace.dat-s|--gap_tolerance=nan"
  REGEX "gap_tolerance must be finite and > 0")
# sdp_bench used to run such options as INVALID_PROBLEM rows and exit 0.
sdp_tool_test(sdp_bench.BadConstraintMethod TOOL sdp_bench EXPECT fail
  ARGS "--files=${_dir}/trace.dat-s|--csdp=|--constraint_method=dual"
  REGEX "--constraint_method must be automatic")
sdp_tool_test(sdp_bench.NanGapTolerance TOOL sdp_bench EXPECT fail
  ARGS "--files=${_dir}/trace.dat-s|--csdp=|--gap_tolerance=nan"
  REGEX "gap_tolerance must be finite and > 0")

# Issue 19: --repeats=0 printed nan medians and exited 0.
sdp_tool_test(sdp_bench.ZeroRepeats TOOL sdp_bench EXPECT fail
  ARGS "--files=${_dir}/trace.dat-s|--csdp=|--repeats=0"
  REGEX "--repeats must be >= 1")
# Issue 19: the 15-byte "0 1 100000000" ran 85 s to 3.5 GB and aborted with
# bad_alloc in Spectra; a directory read as an empty file ("line 0").
file(WRITE ${_dir}/huge_block.dat-s "0\n1\n100000000\n")
sdp_tool_test(sdp_tool.HugeBlockIsRejected TOOL sdp_tool EXPECT fail
  ARGS "${_dir}/huge_block.dat-s"
  REGEX "huge_block.dat-s:3: block 1 of size 100000000 exceeds the largest PSD block read")
sdp_tool_test(sdp_tool.DirectoryIsNotAFile TOOL sdp_tool EXPECT fail
  ARGS "${_dir}" REGEX "sdp_tool_cli: is a directory, not a file")
# The solver's default has no wall-clock limit (results do not depend on
# the machine's load); a negative limit is rejected.
sdp_tool_test(sdp_tool.NegativeTimeLimit TOOL sdp_tool EXPECT fail
  ARGS "${_dir}/trace.dat-s|--max_time_seconds=-1"
  REGEX "--max_time_seconds must be >= 0")
