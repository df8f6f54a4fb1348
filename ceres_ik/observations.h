// Observed 3D joint positions: the y_j of the paper's eq. (4), with an
// optional per-joint weight w_j, so that
//
//   f(Theta) = sum_j w_j || y_j - x_j(Theta) ||^2        (mm^2)
//   cost(Theta) = sqrt(f(Theta) / sum_j w_j)             (mm, eq. 15)
//
// which is exactly the paper's f and cost when all weights are 1.
#ifndef CERES_IK_OBSERVATIONS_H_
#define CERES_IK_OBSERVATIONS_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

struct JointObservation {
  int joint = -1;                                      // Skeleton joint index.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // World frame, mm.
  double weight = 1.0;                                 // > 0.
};

// One frame of observations: each joint at most once.
struct Observations {
  std::vector<JointObservation> joints;
  double total_weight() const {
    double w = 0.0;
    for (const JointObservation& o : joints) w += o.weight;
    return w;
  }
};

// Largest coordinate (mm) and weight an observation may have: the skeleton's
// kMaxLengthMm, and a weight ratio of 1e9, beyond any capture; both keep f
// finite, so a certificate is never "inf <= inf".
constexpr double kMaxObservedCoordinateMm = kMaxLengthMm;
constexpr double kMaxObservationWeight = 1e9;

// The two range rules above, for ValidateObservations and the readers (which
// name the file and field).
inline bool ObservedPositionInRange(const Eigen::Vector3d& position) {
  return position.allFinite() &&
         position.cwiseAbs().maxCoeff() <= kMaxObservedCoordinateMm;
}
inline bool ObservationWeightInRange(double weight) {
  return weight > 0.0 && weight <= kMaxObservationWeight;  // false for NaN
}

// Checks joint indices, finiteness and range (kMaxObservedCoordinateMm),
// weights in (0, kMaxObservationWeight], no duplicate joint, at least one
// observation. The message names the offending joint.
bool ValidateObservations(const Skeleton& skeleton,
                          const Observations& observations, std::string* error);

// The paper's objective f (eq. 4, weighted; mm^2) and cost (eq. 15, mm).
double ObjectiveF(const Skeleton& skeleton, const Observations& observations,
                  const Pose& pose);
double Cost15(const Skeleton& skeleton, const Observations& observations,
              const Pose& pose);
// The largest per-target error max_j ||y_j - x_j(Theta)|| (mm, unweighted):
// what a user of robot IK judges; a fit can have a small RMS cost (15)
// while one target misses.
double MaxJointError(const Skeleton& skeleton, const Observations& observations,
                     const Pose& pose);

// The root translation that minimises f for the pose's rotations and
// angles: t = sum_j w_j (y_j - x_j(pose at t = 0)) / sum_j w_j (mm), the
// closed form the relaxations eliminate from their objectives.
Eigen::Vector3d OptimalRootTranslation(const Skeleton& skeleton,
                                       const Observations& observations,
                                       const Pose& pose);

// True when both observe the same joints in the same order (positions and
// weights may differ): a relaxation then rebuilds only its objective.
bool SameObservedJoints(const Observations& a, const Observations& b);

// Sum over DOFs of dist(theta_i, [lower_i, upper_i])^2 (rad^2), the bracket of
// eq. (16) as the penalty sees it (no 2 pi periodicity).
double LimitViolationSquared(const Skeleton& skeleton, const Pose& pose);

// How far an angle is from its interval as a rotation (rad): the distance
// from the nearest theta + 2 pi k to [lower, upper], so theta = -335 deg in
// [-20, 30] deg (the same rotation as 25 deg) violates nothing. In [0, pi].
double AngleLimitViolation(double theta, double lower, double upper);
// The largest AngleLimitViolation over the DOFs of `pose` (rad); `worst_dof`
// (optional) gets its DOF index, -1 when every angle is inside.
double MaxLimitViolation(const Skeleton& skeleton, const Pose& pose,
                         int* worst_dof = nullptr);

// theta + 2 pi k for the integer k that puts it inside [lower, upper] when
// one does, else nearest the interval: the same rotation, so FK and f do not
// change (unlike rounding.h's WrapIntoLimits, which clamps what stays out).
double EquivalentAngleNearestLimits(double theta, double lower, double upper);
// EquivalentAngleNearestLimits on every angle: the solvers report angles in
// their intervals wherever the pose allows it.
void WrapAnglesTowardLimits(const Skeleton& skeleton, Pose* pose);
// WrapAnglesTowardLimits, then every angle still outside clamped to its
// interval: a feasible start for a problem with bounds (this one changes
// the pose where an angle was outside).
void ProjectAnglesIntoLimits(const Skeleton& skeleton, Pose* pose);

// Which joints a synthetic experiment observes.
enum class ObservedSet {
  kAll,  // Every joint.
  kEnd,  // The root and the end-effectors (paper's End+Wrist / End+Spine).
};
const char* ObservedSetToString(ObservedSet set);
bool ObservedSetFromString(const std::string& text, ObservedSet* set);
std::vector<int> SelectObservedJoints(const Skeleton& skeleton,
                                      ObservedSet set);

}  // namespace ceres_ik

#endif  // CERES_IK_OBSERVATIONS_H_
