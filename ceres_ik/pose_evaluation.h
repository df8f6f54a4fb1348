// Any pose against observations and joint limits: the numbers a solver
// reports, recomputed from the pose alone, so a pose from a user's own
// pipeline (e.g. after SdpIkProblem::AddToProblem and their own solve) is
// judged exactly as ik_tool judges its fits.
//
//   ceres_ik::PoseEvaluation evaluation;
//   ceres_ik::EvaluatePose(skeleton, observations, pose, &sdp_summary,
//                          &evaluation);
//   std::cout << evaluation.BriefReport() << "\n";
//
// With an SDP-IK summary of the same skeleton and observations, its lower
// bound d (a bound on min f over the joint limits, sdp_ik_problem.h) also
// certifies this pose when the pose is inside the limits and
// f - d <= gap_tolerance_relative * (L^2 + f), the rule SDP-IK applies to its
// own pose (the relative tolerance is recovered from the summary).
#ifndef CERES_IK_POSE_EVALUATION_H_
#define CERES_IK_POSE_EVALUATION_H_

#include <string>
#include <vector>

#include "ceres_ik/observations.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/sdp_ik_problem.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

// A pose counts as inside its limits up to this (rad): Ceres' bounds project
// exactly, so solver output is 0; 1e-9 rad moves a 1 m lever by 1e-6 mm.
constexpr double kLimitToleranceRad = 1e-9;

struct PoseEvaluation {
  // Eq. (4) (mm^2) and eq. (15) (mm), weighted.
  double objective_f_mm2 = -1.0;
  double cost_mm = -1.0;
  // ||x_j - y_j|| (mm) per observation, in observations.joints order
  // (unweighted: the distance a user sees), its largest value and joint.
  std::vector<double> joint_errors_mm;
  double max_error_mm = -1.0;
  int max_error_joint = -1;
  // The largest AngleLimitViolation (rad) and its DOF (-1: none).
  double max_limit_violation_rad = 0.0;
  int max_violation_dof = -1;
  bool within_limits = false;  // max_limit_violation_rad <= kLimitToleranceRad
  // Given an SDP-IK summary: its lower bound d (mm^2), f - d, the tolerance
  // the gap is held to, and whether d certifies this pose globally optimal.
  bool has_lower_bound = false;
  double lower_bound_mm2 = -1.0;
  double gap_mm2 = -1.0;
  double gap_tolerance_mm2 = 0.0;
  bool certified = false;

  std::string BriefReport() const;
};

// Fills `evaluation`. `sdp_summary` may be nullptr (no certificate); it must
// come from SDP-IK on the same skeleton and observations. False, with
// `error`, when the pose or observations are not valid for the skeleton.
bool EvaluatePose(const Skeleton& skeleton, const Observations& observations,
                  const Pose& pose, const SdpIkProblem::Summary* sdp_summary,
                  PoseEvaluation* evaluation, std::string* error);

}  // namespace ceres_ik

#endif  // CERES_IK_POSE_EVALUATION_H_
