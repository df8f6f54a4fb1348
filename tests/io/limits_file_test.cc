#include "ceres_ik/io/limits_file.h"

#include <cmath>
#include <string>
#include <vector>

#include "ceres_ik/forward_kinematics.h"
#include "gtest/gtest.h"
#include "tests/test_skeletons.h"

namespace ceres_ik {
namespace {

constexpr double kDeg = M_PI / 180.0;
// Wrapping by 2 pi changes the FK only by round-off.
constexpr double kWrapFkToleranceMm = 1e-9;

Skeleton TwoJointSkeleton() {
  std::vector<JointSpec> joints(3);
  joints[0].name = "root";
  joints[1].name = "a";
  joints[1].parent = "root";
  joints[1].offset = {0, 10, 0};
  joints[1].dofs = {{"flex", {1, 0, 0}, -M_PI, M_PI},
                    {"", {0, 0, 1}, -M_PI, M_PI}};
  joints[2].name = "b";
  joints[2].parent = "a";
  joints[2].offset = {0, 100, 0};
  joints[2].dofs = {{"flex", {1, 0, 0}, -M_PI, M_PI}};
  return CreateTestSkeleton(joints, "two");
}

TEST(LimitsFile, JointAndDofEntries) {
  const Skeleton input = TwoJointSkeleton();
  Skeleton output;
  std::string error;
  ASSERT_TRUE(ApplyLimitsJson(
      R"({"format": "ceres_ik/limits", "version": 1,
          "limits": {"a": [-20, 20], "a.flex": [0, 90], "b.flex": [-1, 1]},
          "units": {"angle": "deg"}})",
      "l.json", input, &output, &error))
      << error;
  EXPECT_DOUBLE_EQ(output.dof(0).lower, 0.0);
  EXPECT_DOUBLE_EQ(output.dof(0).upper, 90 * kDeg);
  EXPECT_DOUBLE_EQ(output.dof(1).lower, -20 * kDeg);  // "a.dof1" via "a".
  EXPECT_DOUBLE_EQ(output.dof(2).upper, 1 * kDeg);
  ASSERT_TRUE(ApplyLimitsJson(R"({"units": {"angle": "rad"},
                                  "limits": {"a.dof1": [-0.5, 0.25]}})",
                              "l.json", input, &output, &error))
      << error;
  EXPECT_DOUBLE_EQ(output.dof(1).upper, 0.25);
  EXPECT_EQ(output.dof(0).upper, M_PI);
}

TEST(LimitsFile, RejectsWithAMessage) {
  const Skeleton input = TwoJointSkeleton();
  struct Case {
    std::string text;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"{\"limits\": {\"a.flex\": [0, 90]", "l.json:1:"},
      {R"({"limits": {"a.flx": [0, 90]}})", "/limits/a.flx: names no DOF"},
      {R"({"limits": {"a.flex": [90, 0]}})", "lower > upper"},
      {R"({"limits": {"a.flex": [0]}})", "expected an array of 2"},
      {R"({"limits": {"a.flex": [-200, 200]}})", "wider than a full circle"},
      {R"({"limit": {}})", "/limit: unknown field"},
      {R"({"format": "x", "limits": {}})", "/format"},
      {R"({"units": {"angle": "grad"}, "limits": {}})", "unknown angle unit"},
      {R"({"limits": {"root": [0, 1]}})", "joint has no DOF"},
  };
  for (const Case& c : cases) {
    Skeleton output;
    std::string error;
    EXPECT_FALSE(ApplyLimitsJson(c.text, "l.json", input, &output, &error))
        << c.text;
    EXPECT_NE(error.find(c.expected), std::string::npos)
        << error << " (expected " << c.expected << ")";
  }
  Skeleton output;
  std::string error;
  EXPECT_FALSE(ApplyLimitsFile("/nonexistent.json", input, &output, &error));
}

TEST(ClampPosesToLimits, WrapsWhenPossibleAndClampsOtherwise) {
  Skeleton skeleton;
  std::string error;
  ASSERT_TRUE(ApplyLimitsJson(
      R"({"limits": {"a.flex": [-10, 20], "a.dof1": [170, 190],
                     "b.flex": [-90, 90]}})",
      "l.json", TwoJointSkeleton(), &skeleton, &error))
      << error;
  Pose pose = Pose::Zero(skeleton);
  pose.angles = {30 * kDeg, -175 * kDeg, 100 * kDeg};
  Pose inside = Pose::Zero(skeleton);
  inside.angles[1] = M_PI;
  std::vector<Pose> poses = {pose, inside};
  LimitClampReport counted;
  CountLimitViolations(skeleton, poses, &counted);
  EXPECT_EQ(counted.num_values, 6);
  EXPECT_EQ(counted.num_outside, 3);
  EXPECT_EQ(poses[0].angles[0], 30 * kDeg);  // Unchanged by counting.
  LimitClampReport report;
  const std::vector<Eigen::Vector3d> before = JointPositions(skeleton, pose);
  ClampPosesToLimits(skeleton, &poses, &report);
  EXPECT_EQ(report.num_outside, 3);
  EXPECT_EQ(report.num_wrapped, 1);  // -175 = 185 deg.
  EXPECT_EQ(report.num_clamped, 2);
  EXPECT_NEAR(report.fraction_outside(), 0.5, 1e-15);
  EXPECT_NEAR(report.max_violation_rad, 10 * kDeg, 1e-12);
  EXPECT_EQ(report.outside_per_dof, (std::vector<int>{1, 1, 1}));
  EXPECT_DOUBLE_EQ(poses[0].angles[0], 20 * kDeg);
  EXPECT_NEAR(poses[0].angles[1], 185 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(poses[0].angles[2], 90 * kDeg);
  // The wrapped DOF alone leaves the FK unchanged.
  Pose wrapped_only = pose;
  wrapped_only.angles[1] = poses[0].angles[1];
  const std::vector<Eigen::Vector3d> after =
      JointPositions(skeleton, wrapped_only);
  for (size_t j = 0; j < before.size(); ++j) {
    EXPECT_LT((before[j] - after[j]).norm(), kWrapFkToleranceMm);
  }
  EXPECT_EQ(poses[1].angles, inside.angles);
}

}  // namespace
}  // namespace ceres_ik
