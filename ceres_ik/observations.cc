#include "ceres_ik/observations.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/internal/enum_names.h"
#include "sdp/internal/quote.h"

namespace ceres_ik {

bool ValidateObservations(const Skeleton& skeleton,
                          const Observations& observations,
                          std::string* error) {
  auto fail = [error](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  if (observations.joints.empty()) {
    return fail("no observed joints (the observation set is empty)");
  }
  std::vector<bool> seen(skeleton.num_joints(), false);
  for (size_t i = 0; i < observations.joints.size(); ++i) {
    const JointObservation& o = observations.joints[i];
    const std::string label = "observation #" + std::to_string(i);
    if (o.joint < 0 || o.joint >= skeleton.num_joints()) {
      return fail(label + ": joint index " + std::to_string(o.joint) +
                  " is not a joint of skeleton " +
                  sdp::internal::Quote(skeleton.name()));
    }
    const std::string name = sdp::internal::Quote(skeleton.joint(o.joint).name);
    if (!o.position.allFinite()) {
      return fail(label + " (joint " + name + "): position is not finite");
    }
    if (!ObservedPositionInRange(o.position)) {
      return fail(label + " (joint " + name +
                  "): position is out of range (|coordinate| <= 1e9 mm)");
    }
    if (!ObservationWeightInRange(o.weight)) {
      return fail(label + " (joint " + name +
                  "): weight must be finite, > 0 and <= 1e9");
    }
    if (seen[o.joint]) {
      return fail(label + ": joint " + name + " is observed twice");
    }
    seen[o.joint] = true;
  }
  return true;
}

double ObjectiveF(const Skeleton& skeleton, const Observations& observations,
                  const Pose& pose) {
  const std::vector<Eigen::Vector3d> x = JointPositions(skeleton, pose);
  double f = 0.0;
  for (const JointObservation& o : observations.joints) {
    f += o.weight * (o.position - x[o.joint]).squaredNorm();
  }
  return f;
}

double Cost15(const Skeleton& skeleton, const Observations& observations,
              const Pose& pose) {
  const double w = observations.total_weight();
  if (w <= 0.0) return 0.0;
  return std::sqrt(ObjectiveF(skeleton, observations, pose) / w);
}

double MaxJointError(const Skeleton& skeleton, const Observations& observations,
                     const Pose& pose) {
  const std::vector<Eigen::Vector3d> x = JointPositions(skeleton, pose);
  double worst = 0.0;
  for (const JointObservation& o : observations.joints) {
    worst = std::max(worst, (o.position - x[o.joint]).norm());
  }
  return worst;
}

namespace {
double Distance(double theta, double lower, double upper) {
  if (theta < lower) return lower - theta;
  if (theta > upper) return theta - upper;
  return 0.0;
}
}  // namespace

double LimitViolationSquared(const Skeleton& skeleton, const Pose& pose) {
  double sum = 0.0;
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    const double d =
        Distance(pose.angles[i], skeleton.dof(i).lower, skeleton.dof(i).upper);
    sum += d * d;
  }
  return sum;
}

double EquivalentAngleNearestLimits(double theta, double lower, double upper) {
  if (!std::isfinite(theta)) return theta;
  // Inside already: unchanged, not moved by the round-off of fmod.
  if (theta >= lower && theta <= upper) return theta;
  const double two_pi = 2.0 * M_PI;
  // The representative in [lower, lower + 2 pi).
  double t = lower + std::fmod(theta - lower, two_pi);
  if (t < lower) t += two_pi;
  if (t >= lower + two_pi) t -= two_pi;  // fmod round-off.
  if (t <= upper) return t;
  // Outside the arc: the end that is nearer going either way round.
  return (t - upper) <= (lower + two_pi - t) ? t : t - two_pi;
}

double AngleLimitViolation(double theta, double lower, double upper) {
  if (!std::isfinite(theta)) return std::numeric_limits<double>::infinity();
  const double t = EquivalentAngleNearestLimits(theta, lower, upper);
  return Distance(t, lower, upper);
}

double MaxLimitViolation(const Skeleton& skeleton, const Pose& pose,
                         int* worst_dof) {
  double worst = 0.0;
  if (worst_dof != nullptr) *worst_dof = -1;
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    const double v = AngleLimitViolation(pose.angles[i], skeleton.dof(i).lower,
                                         skeleton.dof(i).upper);
    if (v > worst) {
      worst = v;
      if (worst_dof != nullptr) *worst_dof = i;
    }
  }
  return worst;
}

void WrapAnglesTowardLimits(const Skeleton& skeleton, Pose* pose) {
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    pose->angles[i] = EquivalentAngleNearestLimits(
        pose->angles[i], skeleton.dof(i).lower, skeleton.dof(i).upper);
  }
}

void ProjectAnglesIntoLimits(const Skeleton& skeleton, Pose* pose) {
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    const DofInfo& dof = skeleton.dof(i);
    double& a = pose->angles[i];
    if (!std::isfinite(a)) continue;
    a = std::min(std::max(EquivalentAngleNearestLimits(a, dof.lower, dof.upper),
                          dof.lower),
                 dof.upper);
  }
}

namespace {
constexpr internal::EnumName<ObservedSet> kObservedSetNames[] = {
    {ObservedSet::kAll, "all"},
    {ObservedSet::kEnd, "end"},
};
}  // namespace

const char* ObservedSetToString(ObservedSet set) {
  return internal::EnumToString(kObservedSetNames, set);
}

bool ObservedSetFromString(const std::string& text, ObservedSet* set) {
  return internal::EnumFromString(kObservedSetNames, text, set);
}

std::vector<int> SelectObservedJoints(const Skeleton& skeleton,
                                      ObservedSet set) {
  std::vector<int> joints;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    if (set == ObservedSet::kAll || j == Skeleton::kRoot ||
        skeleton.IsEndEffector(j)) {
      joints.push_back(j);
    }
  }
  return joints;
}

Eigen::Vector3d OptimalRootTranslation(const Skeleton& skeleton,
                                       const Observations& observations,
                                       const Pose& pose) {
  Pose at_origin = pose;
  at_origin.world_t_root.setZero();
  const std::vector<Eigen::Vector3d> x = JointPositions(skeleton, at_origin);
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (const JointObservation& o : observations.joints) {
    t += o.weight * (o.position - x[o.joint]);
  }
  return t / observations.total_weight();
}

bool SameObservedJoints(const Observations& a, const Observations& b) {
  if (a.joints.size() != b.joints.size()) return false;
  for (size_t j = 0; j < a.joints.size(); ++j) {
    if (a.joints[j].joint != b.joints[j].joint) return false;
  }
  return true;
}

}  // namespace ceres_ik
