# ik_tool --helpshort lists every flag ik_tool defines: the DEFINE_*(name, ...)
# of its flag files (on main gflags listed only ik_tool.cc's, hiding the
# sequence, SDP-IK and fallback flags among glog's in --help).
#
#   cmake -DIK_TOOL=path -DSOURCE_DIR=repo -P helpshort_check.cmake
execute_process(COMMAND "${IK_TOOL}" --helpshort
  OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(text "${out}${err}")
set(count 0)
foreach(source tools/ik_tool.cc tools/ik_sequence.cc tools/sdp_ik_flags.cc)
  file(STRINGS "${SOURCE_DIR}/${source}" defines REGEX "^DEFINE_[a-z0-9]+\\(")
  foreach(line IN LISTS defines)
    string(REGEX REPLACE "^DEFINE_[a-z0-9]+\\(([a-z0-9_]+),.*" "\\1" name "${line}")
    math(EXPR count "${count} + 1")
    if(NOT text MATCHES "-${name} \\(")
      message(FATAL_ERROR "--helpshort does not list --${name} (${source})")
    endif()
  endforeach()
endforeach()
if(count LESS 30)
  message(FATAL_ERROR "found only ${count} flag definitions")
endif()
if(text MATCHES "-logtostderr \\(")
  message(FATAL_ERROR "--helpshort lists glog's flags")
endif()
message(STATUS "--helpshort lists all ${count} ik_tool flags")
