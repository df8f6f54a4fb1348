// Builds the Ceres problem of eq. (16) on a Pose's memory. This is the only
// place ceres_ik turns an IK problem into a ceres::Problem; the local solver,
// the SDP-IK refinement and users' own pipelines all go through it.
#ifndef CERES_IK_IK_PROBLEM_H_
#define CERES_IK_IK_PROBLEM_H_

#include <vector>

#include "ceres/ceres.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

// How the FK residual's Jacobian is computed. Both give the same numbers
// (tests); the closed form is several times faster (tools/ik_micro_bench).
enum class FkJacobian {
  kAutoDiff,  // JointPositionResidual on ceres::DynamicAutoDiffCostFunction.
  kAnalytic,  // JointPositionCostFunction, the geometric Jacobian.
};

struct IkProblemOptions {
  FkJacobian jacobian = FkJacobian::kAutoDiff;
  // lambda of eq. (16), in mm^2 per rad^2 (positions are mm, angles rad).
  double limit_weight = 100.0;
  // Bound every angle to its interval (the default): the joint limits are
  // constraints and a solution satisfies them exactly. Ceres' trust-region
  // solvers honour bounds; line-search solvers reject problems with bounds.
  // The angles must start inside (ProjectAnglesIntoLimits). False: the
  // limits are only the eq. (16) penalty (the paper's baseline).
  bool hard_limits = true;
};

// Residual block ids added to the problem, for callers that want to evaluate
// or remove parts of it.
struct IkProblemBlocks {
  std::vector<ceres::ResidualBlockId>
      position_residuals;                               // One per observation.
  std::vector<ceres::ResidualBlockId> limit_residuals;  // One per joint w/ DOF.
};

// Adds to `problem`: the parameter blocks of `pose` (root translation, root
// rotation on ceres::EigenQuaternionManifold, one block per joint with DOF),
// one JointPositionResidual per observation and one JointLimitPenalty per
// joint with DOF, and with options.hard_limits the bounds of every angle
// whose interval is not a full turn. `skeleton` and `pose` must outlive
// `problem`; `pose` must have skeleton.num_dofs() angles and `observations`
// must be valid.
void AddIkProblem(const Skeleton& skeleton, const Observations& observations,
                  const IkProblemOptions& options, Pose* pose,
                  ceres::Problem* problem, IkProblemBlocks* blocks = nullptr);

}  // namespace ceres_ik

#endif  // CERES_IK_IK_PROBLEM_H_
