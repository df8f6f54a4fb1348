#include "ceres_ik/pose_evaluation.h"

#include <cmath>
#include <cstdio>

#include "ceres_ik/forward_kinematics.h"

namespace ceres_ik {

bool EvaluatePose(const Skeleton& skeleton, const Observations& observations,
                  const Pose& pose, const SdpIkProblem::Summary* sdp_summary,
                  PoseEvaluation* evaluation, std::string* error) {
  *evaluation = PoseEvaluation();
  if (!pose.IsValidFor(skeleton)) {
    if (error != nullptr) {
      *error = "the pose is not valid for skeleton '" + skeleton.name() +
               "' (angle count or non-finite value)";
    }
    return false;
  }
  if (!ValidateObservations(skeleton, observations, error)) return false;
  const std::vector<Eigen::Vector3d> x = JointPositions(skeleton, pose);
  double f = 0.0;
  for (const JointObservation& o : observations.joints) {
    const double e = (x[o.joint] - o.position).norm();
    evaluation->joint_errors_mm.push_back(e);
    f += o.weight * e * e;
    if (e > evaluation->max_error_mm) {
      evaluation->max_error_mm = e;
      evaluation->max_error_joint = o.joint;
    }
  }
  evaluation->objective_f_mm2 = f;
  evaluation->cost_mm = std::sqrt(f / observations.total_weight());
  evaluation->max_limit_violation_rad =
      MaxLimitViolation(skeleton, pose, &evaluation->max_violation_dof);
  evaluation->within_limits =
      evaluation->max_limit_violation_rad <= kLimitToleranceRad;
  if (sdp_summary != nullptr && sdp_summary->IsSolutionUsable() &&
      std::isfinite(sdp_summary->lower_bound_mm2)) {
    const SdpIkProblem::Summary& s = *sdp_summary;
    const double scale2 = s.length_scale_mm * s.length_scale_mm;
    // The summary holds its tolerance for its own f:
    // tol = gap_tolerance_relative * (L^2 + f_sdp).
    const double relative = s.gap_tolerance_mm2 / (scale2 + s.objective_f_mm2);
    evaluation->has_lower_bound = true;
    evaluation->lower_bound_mm2 = s.lower_bound_mm2;
    evaluation->gap_mm2 = f - s.lower_bound_mm2;
    evaluation->gap_tolerance_mm2 = relative * (scale2 + f);
    // d bounds f over the limits only: a pose outside them is not covered.
    evaluation->certified =
        evaluation->within_limits &&
        evaluation->gap_mm2 <= evaluation->gap_tolerance_mm2;
  }
  return true;
}

std::string PoseEvaluation::BriefReport() const {
  char buffer[384];
  int n = std::snprintf(
      buffer, sizeof(buffer),
      "Pose: cost %.6g mm, f %.6g mm^2, max error %.6g mm, max limit "
      "violation %.3g deg (%s)",
      cost_mm, objective_f_mm2, max_error_mm,
      max_limit_violation_rad * 180.0 / M_PI,
      within_limits ? "within limits" : "outside the limits");
  if (has_lower_bound && n > 0 && n < static_cast<int>(sizeof(buffer))) {
    std::snprintf(buffer + n, sizeof(buffer) - n,
                  ", gap to the SDP-IK bound %.3g mm^2 (tol %.3g): %s", gap_mm2,
                  gap_tolerance_mm2, certified ? "certified" : "not certified");
  }
  return buffer;
}

}  // namespace ceres_ik
