# Runs every ik_tool command of the documentation's sh blocks (README.md,
# docs/ik_tool.md) and fails unless each exits 0: the documented examples
# must work as written (issue 17: an example named obs.json, a file data/
# did not ship).
#
#   cmake -DIK_TOOL=path -DSOURCE_DIR=repo -DWORK_DIR=dir -P docs_commands_check.cmake
#
# The commands run in WORK_DIR, which gets a copy of data/, so the outputs
# they write (fit.json, ...) stay out of the source tree.
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
file(COPY "${SOURCE_DIR}/data" DESTINATION "${WORK_DIR}")
set(commands "")
foreach(doc README.md docs/ik_tool.md)
  file(STRINGS "${SOURCE_DIR}/${doc}" lines)
  set(in_sh FALSE)
  set(pending "")
  foreach(line IN LISTS lines)
    if(line MATCHES "^```sh")
      set(in_sh TRUE)
      continue()
    elseif(line MATCHES "^```")
      set(in_sh FALSE)
      continue()
    endif()
    if(NOT in_sh OR line MATCHES "^#")
      continue()
    endif()
    string(APPEND pending " ${line}")
    if(pending MATCHES "\\\\$")
      string(REGEX REPLACE "\\\\$" "" pending "${pending}")
      continue()
    endif()
    # Each "&&"-separated part that runs ik_tool.
    string(REPLACE "&&" ";" parts "${pending}")
    foreach(part IN LISTS parts)
      string(STRIP "${part}" part)
      if(part MATCHES "^(\\./build/tools/)?ik_tool( |$)")
        string(REGEX REPLACE "^(\\./build/tools/)?ik_tool *" "" args "${part}")
        list(APPEND commands "${doc}|${args}")
      endif()
    endforeach()
    set(pending "")
  endforeach()
endforeach()
list(LENGTH commands count)
if(count LESS 5)
  message(FATAL_ERROR "found only ${count} ik_tool commands in the docs")
endif()
foreach(entry IN LISTS commands)
  string(FIND "${entry}" "|" bar)
  string(SUBSTRING "${entry}" 0 ${bar} doc)
  math(EXPR start "${bar} + 1")
  string(SUBSTRING "${entry}" ${start} -1 args)
  separate_arguments(arg_list UNIX_COMMAND "${args}")
  execute_process(COMMAND "${IK_TOOL}" ${arg_list}
    WORKING_DIRECTORY "${WORK_DIR}"
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message(STATUS "${doc}: ik_tool ${args} -> exit ${rc}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${doc}: 'ik_tool ${args}' exited ${rc}:\n${err}")
  endif()
endforeach()
message(STATUS "${count} documented ik_tool commands ran")
