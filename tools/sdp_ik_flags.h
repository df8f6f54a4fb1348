// The SDP-IK flags shared by ik_tool (single frames and sequences) and
// ik_bench: --relaxation, --moment_families, --rotation_cuts, --sdp_max_time_s,
// --sdp_max_iterations,
// --sdp_early_stop, --fallback_starts. One definition, so the tools cannot
// drift apart.
#ifndef CERES_IK_TOOLS_SDP_IK_FLAGS_H_
#define CERES_IK_TOOLS_SDP_IK_FLAGS_H_

#include <string>

#include "ceres_ik/sdp_ik_problem.h"

namespace ceres_ik {

// Writes the flags that were given into `options` (the others keep its
// values). False, with a message naming the flag, on a malformed value.
bool ApplySdpIkFlags(SdpIkProblem::Options* options, std::string* error);

}  // namespace ceres_ik

#endif  // CERES_IK_TOOLS_SDP_IK_FLAGS_H_
