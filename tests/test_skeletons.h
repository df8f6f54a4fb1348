// Skeletons built in code, shared by the test binaries: short constructors
// of DofSpec and JointSpec, and Skeleton::Create with a test failure on
// rejection.
#ifndef CERES_IK_TESTS_TEST_SKELETONS_H_
#define CERES_IK_TESTS_TEST_SKELETONS_H_

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "Eigen/Core"
#include "ceres_ik/skeleton.h"
#include "gtest/gtest.h"

namespace ceres_ik {

// A DOF about `axis` (normalised by Skeleton::Create) with limits in rad.
inline DofSpec Dof(const Eigen::Vector3d& axis, double lower = -M_PI,
                   double upper = M_PI, const std::string& name = "") {
  DofSpec dof;
  dof.name = name;
  dof.axis = axis;
  dof.lower = lower;
  dof.upper = upper;
  return dof;
}

// A joint at `offset` (mm, in the parent's frame) with no rest rotation.
inline JointSpec Joint(const std::string& name, const std::string& parent,
                       const Eigen::Vector3d& offset = Eigen::Vector3d::Zero(),
                       std::vector<DofSpec> dofs = {}) {
  JointSpec joint;
  joint.name = name;
  joint.parent = parent;
  joint.offset = offset;
  joint.dofs = std::move(dofs);
  return joint;
}

// Skeleton::Create(name, joints); a rejection is a test failure (and an
// empty skeleton).
inline Skeleton CreateTestSkeleton(const std::vector<JointSpec>& joints,
                                   const std::string& name = "test") {
  Skeleton skeleton;
  std::string error;
  EXPECT_TRUE(Skeleton::Create(name, joints, &skeleton, &error)) << error;
  return skeleton;
}

}  // namespace ceres_ik

#endif  // CERES_IK_TESTS_TEST_SKELETONS_H_
