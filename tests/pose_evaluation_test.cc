#include "ceres_ik/pose_evaluation.h"

#include <cmath>
#include <string>

#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/sdp_ik_problem.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/test_data.h"

namespace ceres_ik {
namespace {

// Sums of a few squares of numbers of ~100 mm: round-off only.
constexpr double kRoundOffMm = 1e-9;

Skeleton Hand() {
  Skeleton skeleton;
  std::string error;
  EXPECT_TRUE(LoadSkeletonJson(ProjectDataPath("hand.json"), &skeleton, &error))
      << error;
  return skeleton;
}

TEST(EvaluatePose, ErrorsByHandAgainstForwardKinematics) {
  const Skeleton skeleton = Hand();
  Random random(3);
  const Pose pose = RandomPose(skeleton, RandomPoseOptions(), &random);
  const std::vector<Eigen::Vector3d> x = JointPositions(skeleton, pose);
  Observations observations;
  // Two targets: one 3 mm off (weight 2), one 4 mm off.
  const int tip = skeleton.FindJoint("index_tip");
  const int wrist = skeleton.FindJoint("wrist");
  observations.joints.push_back({tip, x[tip] + Eigen::Vector3d(3, 0, 0), 2.0});
  observations.joints.push_back({wrist, x[wrist] + Eigen::Vector3d(0, 0, 4)});
  PoseEvaluation evaluation;
  std::string error;
  ASSERT_TRUE(
      EvaluatePose(skeleton, observations, pose, nullptr, &evaluation, &error))
      << error;
  ASSERT_EQ(evaluation.joint_errors_mm.size(), 2u);
  EXPECT_NEAR(evaluation.joint_errors_mm[0], 3.0, kRoundOffMm);
  EXPECT_NEAR(evaluation.joint_errors_mm[1], 4.0, kRoundOffMm);
  EXPECT_NEAR(evaluation.max_error_mm, 4.0, kRoundOffMm);
  EXPECT_EQ(evaluation.max_error_joint, wrist);
  EXPECT_NEAR(evaluation.objective_f_mm2, 2 * 9.0 + 16.0, kRoundOffMm);
  EXPECT_NEAR(evaluation.cost_mm, std::sqrt(34.0 / 3.0), kRoundOffMm);
  EXPECT_TRUE(evaluation.within_limits);
  EXPECT_FALSE(evaluation.has_lower_bound);
  EXPECT_FALSE(evaluation.certified);
  EXPECT_DOUBLE_EQ(MaxJointError(skeleton, observations, pose), 4.0);
}

TEST(EvaluatePose, TheSdpBoundCertifiesOnlyOptimalPosesInsideTheLimits) {
  const Skeleton skeleton = Hand();
  Random random(5);
  const Pose truth = RandomPose(skeleton, RandomPoseOptions(), &random);
  const Observations observations = SyntheticObservations(
      skeleton, truth, SelectObservedJoints(skeleton, ObservedSet::kAll), 0.0,
      &random);
  SdpIkProblem::Options options;
  options.sdp.max_time_seconds = 60.0;
  SdpIkProblem sdp_ik(&skeleton, options);
  SdpIkProblem::Summary summary;
  Pose pose;
  ASSERT_TRUE(sdp_ik.Solve(observations, &pose, &summary));
  ASSERT_TRUE(summary.certified) << summary.message;
  PoseEvaluation evaluation;
  ASSERT_TRUE(EvaluatePose(skeleton, observations, pose, &summary, &evaluation,
                           nullptr));
  // The same verdict and numbers as the solver's own.
  EXPECT_TRUE(evaluation.certified);
  EXPECT_NEAR(evaluation.gap_tolerance_mm2, summary.gap_tolerance_mm2,
              1e-12 * summary.gap_tolerance_mm2);
  EXPECT_NEAR(evaluation.objective_f_mm2, summary.objective_f_mm2, 1e-12);

  // Worse than the bound allows: not certified.
  Pose worse = pose;
  worse.world_t_root.x() += 1.0;  // f grows by 21 mm^2.
  ASSERT_TRUE(EvaluatePose(skeleton, observations, worse, &summary, &evaluation,
                           nullptr));
  EXPECT_FALSE(evaluation.certified);
  EXPECT_GT(evaluation.gap_mm2, evaluation.gap_tolerance_mm2);

  // Outside the limits: the bound (over the limits) says nothing, even for
  // the same f; the violation is the true distance.
  Pose outside = pose;
  const int dof = 0;
  outside.angles[dof] = skeleton.dof(dof).upper + 0.1;
  ASSERT_TRUE(EvaluatePose(skeleton, observations, outside, &summary,
                           &evaluation, nullptr));
  EXPECT_FALSE(evaluation.within_limits);
  EXPECT_FALSE(evaluation.certified);
  EXPECT_NEAR(evaluation.max_limit_violation_rad, 0.1, 1e-12);
  EXPECT_EQ(evaluation.max_violation_dof, dof);

  std::string error;
  Pose bad = pose;
  bad.angles.pop_back();
  EXPECT_FALSE(
      EvaluatePose(skeleton, observations, bad, &summary, &evaluation, &error));
  EXPECT_NE(error.find("not valid"), std::string::npos);
}

}  // namespace
}  // namespace ceres_ik
