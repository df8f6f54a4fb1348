#include "ceres_ik/observations.h"

#include <algorithm>
#include <cmath>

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

double MaxLimitViolation(const Skeleton& skeleton, const Pose& pose) {
  double worst = 0.0;
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    worst = std::max(worst, Distance(pose.angles[i], skeleton.dof(i).lower,
                                     skeleton.dof(i).upper));
  }
  return worst;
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

}  // namespace ceres_ik
