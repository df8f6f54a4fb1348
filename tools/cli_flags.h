// ik_tool's command-line rules that span its flag files (ik_tool.cc,
// ik_sequence.cc, sdp_ik_flags.cc): which flags apply to which mode, the
// --helpshort listing, library messages in CLI terms, and where the
// installed tool finds its data (docs/ik_tool.md).
#ifndef CERES_IK_TOOLS_CLI_FLAGS_H_
#define CERES_IK_TOOLS_CLI_FLAGS_H_

#include <string>
#include <vector>

namespace ceres_ik {

// False, with "--flag does not apply to <mode> (<where it applies>)", when a
// flag was given (on the command line or in a --flagfile) that the chosen
// mode would not read: nothing is silently ignored. Call after parsing.
bool CheckFlagsApply(std::string* error);

// Prints every flag defined in tools/ (ik_tool's own, the sequence and the
// SDP-IK flags; not glog's) with its help and default, as --helpshort.
void ShowIkToolFlags(const char* argv0);

// A library message with its option names replaced by the ik_tool flags
// that set them (e.g. UrdfImportOptions::skip_unsupported_joints ->
// --skip_unsupported_joints).
std::string CliMessage(const std::string& library_message);

// `path` if it exists; else, for a path "data/NAME" (the repository's data
// folder, as the docs and flag files name it), the installed copy
// <prefix>/share/ceres_ik/NAME next to the running binary's
// <prefix>/bin, if it exists; else `path` unchanged.
std::string ResolveDataPath(const std::string& path);

// argv with every --flagfile=data/... resolved by ResolveDataPath, so the
// installed ik_tool runs the documented demos from any directory.
std::vector<std::string> ResolveFlagfileArguments(int argc, char** argv);

}  // namespace ceres_ik

#endif  // CERES_IK_TOOLS_CLI_FLAGS_H_
