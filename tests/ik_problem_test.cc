#include "ceres_ik/ik_problem.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/test_data.h"

namespace ceres_ik {
namespace {

// Sums of ~20 squared residuals of ~100 mm: round-off ~1e-10 of ~1e5 mm^2.
constexpr double kCostRelativeTolerance = 1e-12;
// Gradients of the two Jacobian implementations: round-off only.
constexpr double kGradientRelativeTolerance = 1e-10;

int NumJointsWithDofs(const Skeleton& skeleton) {
  int n = 0;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    n += skeleton.num_dofs_of(j) > 0 ? 1 : 0;
  }
  return n;
}

// A pose with every angle pushed outside its limits by up to 0.3 rad on
// half of the DOFs, so the penalty is active; noisy observations of all
// joints, one with weight 3.
void MakeCase(const Skeleton& skeleton, uint64_t seed, Pose* truth, Pose* pose,
              Observations* observations) {
  Random random(seed);
  *truth = RandomPose(skeleton, RandomPoseOptions(), &random);
  *observations = SyntheticObservations(
      skeleton, *truth, SelectObservedJoints(skeleton, ObservedSet::kAll), 10.0,
      &random);
  observations->joints[1].weight = 3.0;
  *pose = RandomPose(skeleton, RandomPoseOptions(), &random);
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    if (random.Uniform() < 0.5) {
      pose->angles[i] = random.Uniform() < 0.5
                            ? skeleton.dof(i).lower - random.Uniform(0, 0.3)
                            : skeleton.dof(i).upper + random.Uniform(0, 0.3);
    }
  }
}

TEST(AddIkProblem, BlocksAndManifold) {
  for (const char* file : {"hand.json", "body.json"}) {
    const Skeleton skeleton = LoadProjectSkeleton(file);
    Pose truth, pose;
    Observations observations;
    MakeCase(skeleton, 1, &truth, &pose, &observations);
    ceres::Problem problem;
    IkProblemBlocks blocks;
    AddIkProblem(skeleton, observations, IkProblemOptions(), &pose, &problem,
                 &blocks);
    const int with_dofs = NumJointsWithDofs(skeleton);
    EXPECT_EQ(problem.NumParameterBlocks(), 2 + with_dofs) << file;
    EXPECT_EQ(problem.NumParameters(), 3 + 4 + skeleton.num_dofs()) << file;
    EXPECT_EQ(problem.NumResidualBlocks(),
              static_cast<int>(observations.joints.size()) + with_dofs);
    EXPECT_EQ(
        problem.NumResiduals(),
        3 * static_cast<int>(observations.joints.size()) + skeleton.num_dofs());
    EXPECT_EQ(blocks.position_residuals.size(), observations.joints.size());
    EXPECT_EQ(static_cast<int>(blocks.limit_residuals.size()), with_dofs);
    ASSERT_TRUE(problem.HasManifold(pose.world_R_root.coeffs().data()));
    const ceres::Manifold* manifold =
        problem.GetManifold(pose.world_R_root.coeffs().data());
    EXPECT_EQ(manifold->AmbientSize(), 4);
    EXPECT_EQ(manifold->TangentSize(), 3);
    EXPECT_FALSE(problem.HasManifold(pose.world_t_root.data()));
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      if (skeleton.num_dofs_of(j) == 0) continue;
      const double* angles = pose.angles.data() + skeleton.first_dof(j);
      ASSERT_TRUE(problem.HasParameterBlock(angles));
      EXPECT_EQ(problem.ParameterBlockSize(angles), skeleton.num_dofs_of(j));
      // The limits are bounds by default (on main: the penalty only).
      const DofInfo& dof = skeleton.dof(skeleton.first_dof(j));
      EXPECT_EQ(
          problem.GetParameterLowerBound(angles, 0),
          IsFullCircle(dof) ? -std::numeric_limits<double>::max() : dof.lower);
      EXPECT_EQ(
          problem.GetParameterUpperBound(angles, 0),
          IsFullCircle(dof) ? std::numeric_limits<double>::max() : dof.upper);
    }
  }
}

TEST(AddIkProblem, CostIsHalfOfEquation16) {
  for (const char* file : {"hand.json", "body.json"}) {
    const Skeleton skeleton = LoadProjectSkeleton(file);
    for (FkJacobian jacobian : {FkJacobian::kAutoDiff, FkJacobian::kAnalytic}) {
      for (double lambda : {100.0, 7.0, 0.0}) {
        Pose truth, pose;
        Observations observations;
        MakeCase(skeleton, 2, &truth, &pose, &observations);
        ASSERT_GT(LimitViolationSquared(skeleton, pose), 0.0);
        IkProblemOptions options;
        options.jacobian = jacobian;
        options.limit_weight = lambda;
        ceres::Problem problem;
        AddIkProblem(skeleton, observations, options, &pose, &problem);
        double cost = 0.0;
        ASSERT_TRUE(problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost,
                                     nullptr, nullptr, nullptr));
        const double expected =
            0.5 * (ObjectiveF(skeleton, observations, pose) +
                   lambda * LimitViolationSquared(skeleton, pose));
        EXPECT_NEAR(cost, expected, kCostRelativeTolerance * expected)
            << file << " lambda " << lambda;
      }
    }
  }
}

TEST(AddIkProblem, AnalyticAndAutoDiffGradientsAgree) {
  for (const char* file : {"hand.json", "body.json"}) {
    const Skeleton skeleton = LoadProjectSkeleton(file);
    Pose truth, pose;
    Observations observations;
    MakeCase(skeleton, 3, &truth, &pose, &observations);
    std::vector<double> gradient[2];
    double cost[2];
    const FkJacobian kinds[2] = {FkJacobian::kAutoDiff, FkJacobian::kAnalytic};
    for (int k = 0; k < 2; ++k) {
      Pose copy = pose;
      IkProblemOptions options;
      options.jacobian = kinds[k];
      ceres::Problem problem;
      AddIkProblem(skeleton, observations, options, &copy, &problem);
      ASSERT_TRUE(problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost[k],
                                   nullptr, &gradient[k], nullptr));
    }
    EXPECT_NEAR(cost[0], cost[1], kCostRelativeTolerance * cost[0]);
    ASSERT_EQ(gradient[0].size(), gradient[1].size());
    // Tangent space: 3 + 3 + DOFs.
    EXPECT_EQ(static_cast<int>(gradient[0].size()), 6 + skeleton.num_dofs());
    double scale = 1.0;
    for (double g : gradient[0]) scale = std::max(scale, std::abs(g));
    for (size_t i = 0; i < gradient[0].size(); ++i) {
      EXPECT_NEAR(gradient[0][i], gradient[1][i],
                  kGradientRelativeTolerance * scale)
          << file << " entry " << i;
    }
  }
}

TEST(AddIkProblem, HardLimitsSetBounds) {
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  Pose truth, pose;
  Observations observations;
  MakeCase(hand, 4, &truth, &pose, &observations);
  IkProblemOptions options;
  options.hard_limits = true;
  ceres::Problem problem;
  AddIkProblem(hand, observations, options, &pose, &problem);
  for (int i = 0; i < hand.num_dofs(); ++i) {
    const DofInfo& dof = hand.dof(i);
    const double* block = pose.angles.data() + hand.first_dof(dof.joint);
    EXPECT_EQ(problem.GetParameterLowerBound(block, dof.index_in_joint),
              dof.lower);
    EXPECT_EQ(problem.GetParameterUpperBound(block, dof.index_in_joint),
              dof.upper);
  }
}

TEST(AddIkProblem, ZeroAtTheTruth) {
  const Skeleton body = LoadProjectSkeleton("body.json");
  Random random(5);
  Pose truth = RandomPose(body, RandomPoseOptions(), &random);
  const Observations observations = SyntheticObservations(
      body, truth, SelectObservedJoints(body, ObservedSet::kEnd), 0.0, &random);
  ceres::Problem problem;
  AddIkProblem(body, observations, IkProblemOptions(), &truth, &problem);
  double cost = -1.0;
  ASSERT_TRUE(problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost,
                               nullptr, nullptr, nullptr));
  // Exact observations of an in-limit pose: only FK round-off remains.
  constexpr double kRoundOffCostMm2 = 1e-20;
  EXPECT_LT(cost, kRoundOffCostMm2);
}

}  // namespace
}  // namespace ceres_ik
