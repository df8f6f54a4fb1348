#include "ceres_ik/observations.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "tests/test_skeletons.h"

namespace ceres_ik {
namespace {

// Hand-computed sums of a few squares: round-off only.
constexpr double kRoundOff = 1e-12;

// root -> a (1 DOF about z, limits [-1, 2]) -> b (offset 10 along x).
Skeleton TwoJoints() {
  std::vector<JointSpec> joints(3);
  joints[0].name = "root";
  joints[1].name = "a";
  joints[1].parent = "root";
  DofSpec dof;
  dof.axis = Eigen::Vector3d::UnitZ();
  dof.lower = -1.0;
  dof.upper = 2.0;
  joints[1].dofs = {dof};
  joints[2].name = "b";
  joints[2].parent = "a";
  joints[2].offset = Eigen::Vector3d(10, 0, 0);
  return CreateTestSkeleton(joints, "two");
}

JointObservation Observe(int joint, const Eigen::Vector3d& p, double w = 1.0) {
  JointObservation o;
  o.joint = joint;
  o.position = p;
  o.weight = w;
  return o;
}

TEST(Observations, ObjectiveAndCost15ByHand) {
  const Skeleton skeleton = TwoJoints();
  Pose pose = Pose::Zero(skeleton);
  pose.angles = {M_PI / 2};  // b at (0, 10, 0).
  Observations o;
  o.joints = {Observe(0, {3, 4, 0}, 1.0),    // error^2 = 25
              Observe(2, {0, 10, 2}, 3.0)};  // error^2 = 4, weight 3
  EXPECT_NEAR(o.total_weight(), 4.0, kRoundOff);
  EXPECT_NEAR(ObjectiveF(skeleton, o, pose), 25.0 + 3.0 * 4.0, kRoundOff);
  EXPECT_NEAR(Cost15(skeleton, o, pose), std::sqrt(37.0 / 4.0), kRoundOff);
}

TEST(Observations, LimitViolationByHand) {
  const Skeleton skeleton = TwoJoints();
  Pose pose = Pose::Zero(skeleton);
  for (double inside : {-1.0, 0.0, 2.0}) {
    pose.angles = {inside};
    EXPECT_EQ(LimitViolationSquared(skeleton, pose), 0.0);
    EXPECT_EQ(MaxLimitViolation(skeleton, pose), 0.0);
  }
  pose.angles = {2.5};
  EXPECT_NEAR(LimitViolationSquared(skeleton, pose), 0.25, kRoundOff);
  EXPECT_NEAR(MaxLimitViolation(skeleton, pose), 0.5, kRoundOff);
  // -4 rad is the rotation of 2 pi - 4 = 2.283 rad, 0.283 rad above the
  // upper limit 2: the penalty of eq. (16) sees 3 rad (it is not periodic),
  // the true violation is 0.283 rad (on main MaxLimitViolation said 3).
  pose.angles = {-4.0};
  EXPECT_NEAR(LimitViolationSquared(skeleton, pose), 9.0, kRoundOff);
  EXPECT_NEAR(MaxLimitViolation(skeleton, pose), 2.0 * M_PI - 4.0 - 2.0,
              kRoundOff);
}

// The case: index_mcp.abduction = -335.06 deg is 24.94 deg, inside
// [-20, 30] deg; on main this reported a violation of 315 deg.
TEST(Observations, LimitViolationIsPeriodic) {
  constexpr double kDeg = M_PI / 180.0;
  const double lower = -20 * kDeg, upper = 30 * kDeg;
  EXPECT_EQ(AngleLimitViolation(-335.06 * kDeg, lower, upper), 0.0);
  EXPECT_NEAR(EquivalentAngleNearestLimits(-335.06 * kDeg, lower, upper),
              24.94 * kDeg, kRoundOff);
  // Outside every turn: the nearer end, either way round.
  EXPECT_NEAR(AngleLimitViolation(100 * kDeg, lower, upper), 70 * kDeg,
              kRoundOff);
  EXPECT_NEAR(AngleLimitViolation(-170 * kDeg, lower, upper), 150 * kDeg,
              kRoundOff);
  EXPECT_NEAR(AngleLimitViolation(200 * kDeg, lower, upper), 140 * kDeg,
              kRoundOff);
  EXPECT_NEAR(EquivalentAngleNearestLimits(200 * kDeg, lower, upper),
              -160 * kDeg, kRoundOff);
  // Inside: unchanged, bit for bit (no fmod round-off).
  EXPECT_EQ(EquivalentAngleNearestLimits(upper, lower, upper), upper);
  EXPECT_EQ(EquivalentAngleNearestLimits(0.1234, lower, upper), 0.1234);
}

TEST(Observations, WrapAndProjectKeepOrMoveThePose) {
  const Skeleton skeleton = TwoJoints();  // One DOF in [-1, 2].
  Pose pose = Pose::Zero(skeleton);
  pose.angles = {1.0 - 2.0 * M_PI};  // The rotation of 1 rad, inside.
  Pose wrapped = pose;
  WrapAnglesTowardLimits(skeleton, &wrapped);
  EXPECT_NEAR(wrapped.angles[0], 1.0, kRoundOff);
  // Same rotation: same positions.
  Observations o;
  o.joints = {Observe(2, {0, 10, 2}, 1.0)};
  EXPECT_NEAR(ObjectiveF(skeleton, o, wrapped), ObjectiveF(skeleton, o, pose),
              1e-9);
  pose.angles = {2.5};
  ProjectAnglesIntoLimits(skeleton, &pose);
  EXPECT_EQ(pose.angles[0], 2.0);
  EXPECT_EQ(MaxLimitViolation(skeleton, pose), 0.0);
}

TEST(ValidateObservations, Rules) {
  const Skeleton skeleton = TwoJoints();
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  const double kInf = std::numeric_limits<double>::infinity();
  struct Case {
    std::vector<JointObservation> joints;
    std::vector<std::string> parts;  // Expected in the message.
  };
  const std::vector<Case> cases = {
      {{}, {"empty"}},
      {{Observe(0, {0, 0, 0}), Observe(3, {0, 0, 0})},
       {"observation #1", "joint index 3", "'two'"}},
      {{Observe(-1, {0, 0, 0})}, {"observation #0", "joint index -1"}},
      {{Observe(2, {kNaN, 0, 0})}, {"joint 'b'", "position", "not finite"}},
      {{Observe(2, {0, kInf, 0})}, {"joint 'b'", "not finite"}},
      {{Observe(1, {0, 0, 0}, 0.0)}, {"joint 'a'", "weight"}},
      {{Observe(1, {0, 0, 0}, -1.0)}, {"joint 'a'", "weight"}},
      {{Observe(1, {0, 0, 0}, kNaN)}, {"joint 'a'", "weight"}},
      {{Observe(1, {0, 0, 0}, kInf)}, {"joint 'a'", "weight"}},
      {{Observe(1, {0, 0, 0}, 2e9)}, {"joint 'a'", "weight", "1e9"}},
      // Squares of such coordinates overflow: f = inf, "certified" inf <= inf
      // (ik_tool reported a certified optimum at cost inf before the check).
      {{Observe(2, {0, -1e200, 0})}, {"joint 'b'", "position", "out of range"}},
      {{Observe(2, {0, 0, 0}), Observe(0, {0, 0, 0}), Observe(2, {1, 1, 1})},
       {"observation #2", "joint 'b'", "twice"}},
  };
  for (const Case& c : cases) {
    Observations o;
    o.joints = c.joints;
    std::string error;
    EXPECT_FALSE(ValidateObservations(skeleton, o, &error));
    for (const std::string& part : c.parts) {
      EXPECT_NE(error.find(part), std::string::npos)
          << "'" << error << "' lacks '" << part << "'";
    }
  }
  Observations good;
  good.joints = {Observe(2, {1, 2, 3}, 0.5), Observe(0, {0, 0, 0})};
  std::string error;
  EXPECT_TRUE(ValidateObservations(skeleton, good, &error)) << error;
  EXPECT_TRUE(ValidateObservations(skeleton, good, nullptr));
}

}  // namespace
}  // namespace ceres_ik
