// Geometry both relaxations (relaxation.h, moment_relaxation.h) build on:
// their length unit and the basis (a, b, e) of a hinge.
#ifndef CERES_IK_INTERNAL_RELAXATION_GEOMETRY_H_
#define CERES_IK_INTERNAL_RELAXATION_GEOMETRY_H_

#include <algorithm>
#include <vector>

#include "Eigen/Core"
#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {
namespace internal {

// A unit vector orthogonal to the unit vector a (b of the hinge basis).
inline Eigen::Vector3d UnitOrthogonal(const Eigen::Vector3d& a) {
  int k = 0;
  a.cwiseAbs().minCoeff(&k);
  return a.cross(Eigen::Vector3d::Unit(k)).normalized();
}

// Reach of the skeleton at rest: the largest joint distance from the root
// (mm), the relaxations' default length unit.
inline double SkeletonReach(const Skeleton& skeleton) {
  const std::vector<Eigen::Vector3d> x =
      JointPositions(skeleton, Pose::Zero(skeleton));
  double reach = 0.0;
  for (const Eigen::Vector3d& p : x) reach = std::max(reach, p.norm());
  return reach;
}

}  // namespace internal
}  // namespace ceres_ik

#endif  // CERES_IK_INTERNAL_RELAXATION_GEOMETRY_H_
