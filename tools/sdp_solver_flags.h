// The sdp::Solver flags shared by sdp_tool and sdp_bench (tolerances, limits,
// ranks, seed, penalty, inner solver, constraint method). One definition and
// one validation, so the two tools accept the same values and reject the
// same bad ones.
#ifndef CERES_IK_TOOLS_SDP_SOLVER_FLAGS_H_
#define CERES_IK_TOOLS_SDP_SOLVER_FLAGS_H_

#include <string>

#include "sdp/solver.h"

namespace ceres_ik {

// Writes the flags into `options` and validates them (Options::IsValid).
// False, with a message naming the flag or option, on a bad value.
bool ApplySdpSolverFlags(sdp::Solver::Options* options, std::string* error);

}  // namespace ceres_ik

#endif  // CERES_IK_TOOLS_SDP_SOLVER_FLAGS_H_
