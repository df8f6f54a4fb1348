// Rounding a solution of the relaxation (relaxation.h) to poses: candidate
// starting points for the Ceres refinement (paper Sec. 4.2.2, "Practical
// considerations"; ../shared/docs/sdp_design.md Sec. 5).
//
// Candidates, each with angles wrapped and clamped into their limits and the
// root translation optimal for its rotations:
//  * kHinge:  theta = atan2(s, c) read from the hinge entries of G (R2), the
//             root rotation the SO(3) projection of G_{w,root};
//  * kGlobal: every world rotation G_{w,v} projected to SO(3) by SVD, angles
//             from the projected relative rotations;
//  * kRank3:  the factor Y reduced to its best rank-3 approximation (SVD),
//             each 3 x 3 block projected to O(3), world rotations and angles
//             from those (the SE-Sync rounding).
// When the relaxation is tight all three coincide.
#ifndef CERES_IK_ROUNDING_H_
#define CERES_IK_ROUNDING_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "ceres_ik/ik_relaxation.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/relaxation.h"
#include "sdp/solver.h"

namespace ceres_ik {

// The nearest rotation (Frobenius) with determinant +1.
Eigen::Matrix3d ProjectToSO3(const Eigen::Matrix3d& m);

// theta moved by multiples of 2 pi into [lower, lower + 2 pi), then, if
// still above `upper`, to the circularly nearer end of [lower, upper].
double WrapIntoLimits(double theta, double lower, double upper);
// WrapIntoLimits on every angle of `pose`.
void WrapPoseIntoLimits(const Skeleton& skeleton, Pose* pose);

// All candidates, in the order kHinge, kGlobal, kRank3. `solution` must be a
// solution of relaxation.problem() (factors[Relaxation::kGramBlock]).
std::vector<RoundedPose> RoundSolution(const Skeleton& skeleton,
                                       const Relaxation& relaxation,
                                       const sdp::Solution& solution);

}  // namespace ceres_ik

#endif  // CERES_IK_ROUNDING_H_
