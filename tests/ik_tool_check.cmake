# The parts of an ik_tool CLI check that cli_tests.cmake and
# sequence_tests.cmake share, for their script mode (cmake -P): include()
# this file there, then call the two commands.

# ik_tool_check_run(files...): removes `files` (outputs of an earlier run),
# runs ${IK_TOOL} with ${ARGS} ('|'-separated, since ';' would split the
# add_test argument), logs the run and sets rc, out and err in the caller.
macro(ik_tool_check_run)
  foreach(_stale ${ARGN})
    file(REMOVE "${_stale}")
  endforeach()
  string(REPLACE "|" ";" _args "${ARGS}")
  execute_process(COMMAND "${IK_TOOL}" ${_args}
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message(STATUS "ik_tool ${_args}\n-- exit: ${rc}\n-- stdout:\n${out}\n-- stderr:\n${err}")
endmacro()

# ik_tool_check_failure(rc err regex): a bad-input run must exit non-zero
# (normally, not by a signal) with one line "ik_tool: <reason>" on stderr
# that matches `regex`.
function(ik_tool_check_failure rc err regex)
  if(rc EQUAL 0)
    message(FATAL_ERROR "expected a non-zero exit, got 0")
  endif()
  if(NOT rc MATCHES "^[0-9]+$")
    message(FATAL_ERROR "ik_tool did not exit normally: ${rc}")
  endif()
  string(REGEX REPLACE "\n$" "" line "${err}")
  if(line STREQUAL "" OR line MATCHES "\n")
    message(FATAL_ERROR "expected exactly one line on stderr, got:\n${err}")
  endif()
  if(NOT line MATCHES "^ik_tool: ")
    message(FATAL_ERROR "stderr line does not start with 'ik_tool: ': ${line}")
  endif()
  if(NOT line MATCHES "${regex}")
    message(FATAL_ERROR "stderr line does not match '${regex}': ${line}")
  endif()
endfunction()
