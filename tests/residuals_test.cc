#include "ceres_ik/residuals.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres/gradient_checker.h"
#include "ceres/manifold.h"
#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/gradient_check.h"
#include "tests/test_data.h"
#include "tests/test_skeletons.h"

namespace ceres_ik {
namespace {

// Ridders' extrapolation is accurate to ~1e-10 relative on these smooth
// trigonometric chains; 1e-7 of the Jacobian's scale catches any wrong
// column (errors of order 1) with a wide margin.
constexpr double kRiddersTolerance = 1e-7;
// Analytic vs auto-diff Jacobians: two exact formulas, only round-off
// (~1e-15 relative, amplified by chains of ~10 products).
constexpr double kAnalyticTolerance = 1e-11;
// ceres::GradientChecker's central differences (relative step 1e-6) are
// accurate to ~1e-8 relative here.
constexpr double kGradientCheckerPrecision = 1e-6;
// Residual values of two formulas for the same FK: round-off on ~1000 mm.
constexpr double kValueTolerance = 1e-9;
// Central differences on the penalty, which is piecewise linear: exact up
// to round-off of the step (~1e-10 relative).
constexpr double kPenaltyNumericTolerance = 1e-7;
// Keep numeric-diff probes of the penalty this far (rad) from its kinks;
// the central step is ~1e-6 rad.
constexpr double kKinkMargin = 1e-3;

// A random tree with rest rotations and up to 3 DOF per joint.
Skeleton RandomTree(uint64_t seed, int num_joints) {
  Random random(seed);
  std::vector<JointSpec> joints(1);
  joints[0].name = "j0";
  for (int k = 1; k < num_joints; ++k) {
    JointSpec joint;
    joint.name = "j" + std::to_string(k);
    joint.parent = "j" + std::to_string(random.Next() % k);
    joint.offset = 80.0 * random.UnitVector();
    if (random.Uniform() < 0.5) joint.rest_rotation = random.UnitQuaternion();
    const int num_dofs = static_cast<int>(random.Next() % 4);
    for (int d = 0; d < num_dofs; ++d) {
      DofSpec dof;
      dof.axis = random.UnitVector();
      dof.lower = random.Uniform(-2.0, 0.0);
      dof.upper = random.Uniform(0.0, 2.0);
      joint.dofs.push_back(dof);
    }
    joints.push_back(joint);
  }
  return CreateTestSkeleton(joints, "random");
}

enum class AngleKind { kRandom, kZero, kAtLimit };

Pose MakePose(const Skeleton& skeleton, AngleKind kind, Random* random) {
  Pose pose = RandomPose(skeleton, RandomPoseOptions(), random);
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    if (kind == AngleKind::kZero) pose.angles[i] = 0.0;
    if (kind == AngleKind::kAtLimit) {
      pose.angles[i] = random->Uniform() < 0.5 ? skeleton.dof(i).lower
                                               : skeleton.dof(i).upper;
    }
  }
  return pose;
}

// Residuals and row-major Jacobian blocks of one evaluation.
struct Evaluation {
  std::vector<double> residuals;
  std::vector<std::vector<double>> jacobians;
};

Evaluation Evaluate(const ceres::CostFunction& cost,
                    const std::vector<double*>& blocks) {
  Evaluation e;
  e.residuals.assign(cost.num_residuals(), 0.0);
  const std::vector<int32_t>& sizes = cost.parameter_block_sizes();
  e.jacobians.resize(sizes.size());
  std::vector<double*> jacobians(sizes.size());
  for (size_t b = 0; b < sizes.size(); ++b) {
    e.jacobians[b].assign(cost.num_residuals() * sizes[b], 0.0);
    jacobians[b] = e.jacobians[b].data();
  }
  EXPECT_TRUE(
      cost.Evaluate(blocks.data(), e.residuals.data(), jacobians.data()));
  return e;
}

double MaxAbs(const Evaluation& e) {
  double m = 0.0;
  for (const auto& block : e.jacobians) {
    for (double v : block) m = std::max(m, std::abs(v));
  }
  return m;
}

// Compares values and every Jacobian block; `tolerance` is relative to the
// largest Jacobian entry (plus 1 for tiny Jacobians).
void ExpectSameEvaluation(const Evaluation& a, const Evaluation& b,
                          double tolerance, const std::string& what) {
  ASSERT_EQ(a.residuals.size(), b.residuals.size());
  ASSERT_EQ(a.jacobians.size(), b.jacobians.size());
  for (size_t k = 0; k < a.residuals.size(); ++k) {
    EXPECT_NEAR(a.residuals[k], b.residuals[k], kValueTolerance) << what;
  }
  const double scale = 1.0 + std::max(MaxAbs(a), MaxAbs(b));
  for (size_t block = 0; block < a.jacobians.size(); ++block) {
    ASSERT_EQ(a.jacobians[block].size(), b.jacobians[block].size());
    for (size_t k = 0; k < a.jacobians[block].size(); ++k) {
      EXPECT_NEAR(a.jacobians[block][k], b.jacobians[block][k],
                  tolerance * scale)
          << what << ", block " << block << ", entry " << k;
    }
  }
}

// Runs `check(skeleton, joint, pose, observed, weight, label)` over hand,
// body and a random tree, every joint, at random, zero and at-limit angles.
template <typename Check>
void ForAllCases(int poses_per_kind, Check check) {
  const std::vector<Skeleton> skeletons = {LoadProjectSkeleton("hand.json"),
                                           LoadProjectSkeleton("body.json"),
                                           RandomTree(3, 15)};
  Random random(42);
  for (const Skeleton& skeleton : skeletons) {
    for (AngleKind kind :
         {AngleKind::kRandom, AngleKind::kZero, AngleKind::kAtLimit}) {
      for (int trial = 0; trial < poses_per_kind; ++trial) {
        Pose pose = MakePose(skeleton, kind, &random);
        for (int j = 0; j < skeleton.num_joints(); ++j) {
          const Eigen::Vector3d observed =
              JointPositions(skeleton, pose)[j] + 20.0 * random.UnitVector();
          const double weight = random.Uniform(0.5, 2.0);
          const std::string label = skeleton.name() + " joint " +
                                    skeleton.joint(j).name + " kind " +
                                    std::to_string(static_cast<int>(kind));
          check(skeleton, j, &pose, observed, weight, label);
        }
      }
    }
  }
}

TEST(JointPositionResidual, ValueIsWeightedFkError) {
  ForAllCases(1, [](const Skeleton& skeleton, int j, Pose* pose,
                    const Eigen::Vector3d& observed, double weight,
                    const std::string& label) {
    std::unique_ptr<ceres::CostFunction> cost(
        JointPositionResidual::Create(&skeleton, j, observed, weight));
    const std::vector<double*> blocks =
        JointPositionResidual::ParameterBlocks(skeleton, j, pose);
    ASSERT_EQ(blocks.size(), cost->parameter_block_sizes().size());
    double r[3];
    ASSERT_TRUE(cost->Evaluate(blocks.data(), r, nullptr));
    const Eigen::Vector3d expected =
        std::sqrt(weight) * (JointPositions(skeleton, *pose)[j] - observed);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(r[k], expected[k], kValueTolerance) << label;
    }
  });
}

TEST(JointPositionResidual, AutoDiffMatchesRidders) {
  ceres::NumericDiffOptions ridders;
  ForAllCases(1, [&](const Skeleton& skeleton, int j, Pose* pose,
                     const Eigen::Vector3d& observed, double weight,
                     const std::string& label) {
    std::unique_ptr<ceres::CostFunction> autodiff(
        JointPositionResidual::Create(&skeleton, j, observed, weight));
    JointPositionResidual functor(&skeleton, j, observed, weight);
    ceres::DynamicNumericDiffCostFunction<JointPositionResidual, ceres::RIDDERS>
        numeric(&functor, ceres::DO_NOT_TAKE_OWNERSHIP, ridders);
    for (int32_t size : autodiff->parameter_block_sizes()) {
      numeric.AddParameterBlock(size);
    }
    numeric.SetNumResiduals(3);
    const std::vector<double*> blocks =
        JointPositionResidual::ParameterBlocks(skeleton, j, pose);
    ExpectSameEvaluation(Evaluate(*autodiff, blocks), Evaluate(numeric, blocks),
                         kRiddersTolerance, label);
  });
}

TEST(JointPositionCostFunction, MatchesAutoDiffInAmbientSpace) {
  ForAllCases(2, [](const Skeleton& skeleton, int j, Pose* pose,
                    const Eigen::Vector3d& observed, double weight,
                    const std::string& label) {
    std::unique_ptr<ceres::CostFunction> autodiff(
        JointPositionResidual::Create(&skeleton, j, observed, weight));
    JointPositionCostFunction analytic(&skeleton, j, observed, weight);
    ASSERT_EQ(analytic.parameter_block_sizes(),
              autodiff->parameter_block_sizes());
    ASSERT_EQ(analytic.num_residuals(), 3);
    const std::vector<double*> blocks =
        JointPositionResidual::ParameterBlocks(skeleton, j, pose);
    ExpectSameEvaluation(Evaluate(analytic, blocks),
                         Evaluate(*autodiff, blocks), kAnalyticTolerance,
                         label);
  });
}

TEST(JointPositionCostFunction, MatchesAutoDiffOffTheUnitSphere) {
  // A solver may step off |q| = 1; both differentiate through q / |q|.
  ForAllCases(1, [](const Skeleton& skeleton, int j, Pose* pose,
                    const Eigen::Vector3d& observed, double weight,
                    const std::string& label) {
    Pose scaled = *pose;
    scaled.world_R_root.coeffs() *= 1.7;
    std::unique_ptr<ceres::CostFunction> autodiff(
        JointPositionResidual::Create(&skeleton, j, observed, weight));
    JointPositionCostFunction analytic(&skeleton, j, observed, weight);
    const std::vector<double*> blocks =
        JointPositionResidual::ParameterBlocks(skeleton, j, &scaled);
    ExpectSameEvaluation(Evaluate(analytic, blocks),
                         Evaluate(*autodiff, blocks), kAnalyticTolerance,
                         label + " |q| = 1.7");
  });
}

TEST(JointPositionCostFunction, NullJacobianBlocksAreSkipped) {
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  Random random(9);
  Pose pose = MakePose(hand, AngleKind::kRandom, &random);
  const int tip = hand.FindJoint("index_tip");
  JointPositionCostFunction analytic(&hand, tip, Eigen::Vector3d(1, 2, 3), 1.0);
  const std::vector<double*> blocks =
      JointPositionResidual::ParameterBlocks(hand, tip, &pose);
  const Evaluation full = Evaluate(analytic, blocks);
  // Only the last angle block requested.
  std::vector<double> last(full.jacobians.back().size(), -7.0);
  std::vector<double*> jacobians(blocks.size(), nullptr);
  jacobians.back() = last.data();
  double r[3];
  ASSERT_TRUE(analytic.Evaluate(blocks.data(), r, jacobians.data()));
  EXPECT_EQ(last, full.jacobians.back());
}

TEST(JointPositionCostFunction, RejectsZeroQuaternion) {
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  Pose pose = Pose::Zero(hand);
  pose.world_R_root.coeffs().setZero();
  JointPositionCostFunction analytic(&hand, 4, Eigen::Vector3d::Zero(), 1.0);
  const std::vector<double*> blocks =
      JointPositionResidual::ParameterBlocks(hand, 4, &pose);
  double r[3];
  EXPECT_FALSE(analytic.Evaluate(blocks.data(), r, nullptr));
}

TEST(JointPositionResidual, GradientCheckerOnQuaternionManifold) {
  ceres::EigenQuaternionManifold quaternion_manifold;
  ForAllCases(1, [&](const Skeleton& skeleton, int j, Pose* pose,
                     const Eigen::Vector3d& observed, double weight,
                     const std::string& label) {
    std::unique_ptr<ceres::CostFunction> autodiff(
        JointPositionResidual::Create(&skeleton, j, observed, weight));
    JointPositionCostFunction analytic(&skeleton, j, observed, weight);
    std::vector<const ceres::Manifold*> manifolds(
        autodiff->parameter_block_sizes().size(), nullptr);
    manifolds[1] = &quaternion_manifold;
    const std::vector<double*> blocks =
        JointPositionResidual::ParameterBlocks(skeleton, j, pose);
    for (const ceres::CostFunction* cost :
         {static_cast<const ceres::CostFunction*>(autodiff.get()),
          static_cast<const ceres::CostFunction*>(&analytic)}) {
      ceres::GradientChecker checker(cost, &manifolds,
                                     ceres::NumericDiffOptions());
      ceres::GradientChecker::ProbeResults results;
      // Judged at block scale, not by Probe's verdict: the exact zeros here
      // include the root's quaternion column of the root's own residual.
      checker.Probe(blocks.data(), kGradientCheckerPrecision, &results);
      ASSERT_TRUE(results.return_value) << label;
      ASSERT_EQ(results.local_jacobians.size(), blocks.size());
      // The quaternion block lives in the 3-dimensional tangent space.
      ASSERT_EQ(results.local_jacobians[1].cols(), 3);
      ExpectJacobiansMatchAtBlockScale(results, kGradientCheckerPrecision,
                                       label);
    }
  });
}

// ---- Joint-limit penalty (eq. 16). ----

struct PenaltyCase {
  std::string skeleton_file;
  std::string joint;
};

// Joints with 1, 2 and 3 DOF.
const PenaltyCase kPenaltyCases[] = {{"hand.json", "index_pip"},
                                     {"hand.json", "index_mcp"},
                                     {"body.json", "l_shoulder"}};
constexpr double kLambda = 100.0;

TEST(JointLimitPenalty, ZeroInsideTheLimits) {
  Random random(17);
  for (const PenaltyCase& c : kPenaltyCases) {
    const Skeleton skeleton = LoadProjectSkeleton(c.skeleton_file);
    const int j = skeleton.FindJoint(c.joint);
    const int k = skeleton.num_dofs_of(j);
    std::unique_ptr<ceres::CostFunction> cost(
        CreateJointLimitPenalty(skeleton, j, kLambda));
    ASSERT_EQ(cost->num_residuals(), k);
    ASSERT_EQ(cost->parameter_block_sizes(), std::vector<int32_t>{k});
    for (int trial = 0; trial < 50; ++trial) {
      std::vector<double> angles(k);
      for (int d = 0; d < k; ++d) {
        const DofInfo& dof = skeleton.dof(skeleton.first_dof(j) + d);
        // Interior, and exactly on either bound.
        angles[d] = trial == 0   ? dof.lower
                    : trial == 1 ? dof.upper
                                 : random.Uniform(dof.lower, dof.upper);
      }
      const Evaluation e = Evaluate(*cost, {angles.data()});
      for (int d = 0; d < k; ++d) {
        EXPECT_EQ(e.residuals[d], 0.0) << c.joint;
      }
      EXPECT_EQ(MaxAbs(e), 0.0) << c.joint;
    }
  }
}

TEST(JointLimitPenalty, SqrtLambdaTimesDistanceOutside) {
  // Penalty values: sqrt(lambda) * d, a product of two doubles.
  constexpr double kPenaltyValueTolerance = 1e-12;
  Random random(18);
  for (const PenaltyCase& c : kPenaltyCases) {
    const Skeleton skeleton = LoadProjectSkeleton(c.skeleton_file);
    const int j = skeleton.FindJoint(c.joint);
    const int k = skeleton.num_dofs_of(j);
    for (double lambda : {kLambda, 1.0, 2.5}) {
      std::unique_ptr<ceres::CostFunction> cost(
          CreateJointLimitPenalty(skeleton, j, lambda));
      for (int trial = 0; trial < 20; ++trial) {
        std::vector<double> angles(k), distance(k);
        for (int d = 0; d < k; ++d) {
          const DofInfo& dof = skeleton.dof(skeleton.first_dof(j) + d);
          distance[d] = random.Uniform(1e-6, 1.0);
          angles[d] = random.Uniform() < 0.5 ? dof.lower - distance[d]
                                             : dof.upper + distance[d];
        }
        const Evaluation e = Evaluate(*cost, {angles.data()});
        for (int d = 0; d < k; ++d) {
          EXPECT_NEAR(e.residuals[d], std::sqrt(lambda) * distance[d],
                      kPenaltyValueTolerance)
              << c.joint << " dof " << d;
          // d r_d / d theta_d = -+sqrt(lambda); diagonal.
          const bool above =
              angles[d] > skeleton.dof(skeleton.first_dof(j) + d).upper;
          for (int col = 0; col < k; ++col) {
            const double expected =
                col != d ? 0.0 : (above ? 1.0 : -1.0) * std::sqrt(lambda);
            EXPECT_NEAR(e.jacobians[0][d * k + col], expected,
                        kPenaltyValueTolerance);
          }
        }
      }
    }
    // lambda = 0 switches the penalty off.
    std::unique_ptr<ceres::CostFunction> off(
        CreateJointLimitPenalty(skeleton, j, 0.0));
    std::vector<double> far(k, 100.0);
    const Evaluation e = Evaluate(*off, {far.data()});
    for (double r : e.residuals) EXPECT_EQ(r, 0.0);
  }
}

template <int kNumDofs>
void ExpectPenaltyMatchesNumericDiff(const Skeleton& skeleton, int j,
                                     Random* random) {
  ceres::AutoDiffCostFunction<JointLimitPenalty<kNumDofs>, kNumDofs, kNumDofs>
      autodiff(new JointLimitPenalty<kNumDofs>(skeleton, j, kLambda));
  ceres::NumericDiffCostFunction<JointLimitPenalty<kNumDofs>, ceres::CENTRAL,
                                 kNumDofs, kNumDofs>
      numeric(new JointLimitPenalty<kNumDofs>(skeleton, j, kLambda));
  std::unique_ptr<ceres::CostFunction> created(
      CreateJointLimitPenalty(skeleton, j, kLambda));
  for (int trial = 0; trial < 50; ++trial) {
    double angles[kNumDofs];
    for (int d = 0; d < kNumDofs; ++d) {
      const DofInfo& dof = skeleton.dof(skeleton.first_dof(j) + d);
      // Below, inside or above, at least kKinkMargin from either bound.
      const double u = random->Uniform();
      angles[d] =
          u < 1.0 / 3
              ? random->Uniform(dof.lower - 1.0, dof.lower - kKinkMargin)
          : u < 2.0 / 3
              ? random->Uniform(dof.lower + kKinkMargin,
                                dof.upper - kKinkMargin)
              : random->Uniform(dof.upper + kKinkMargin, dof.upper + 1.0);
    }
    const Evaluation a = Evaluate(autodiff, {angles});
    ExpectSameEvaluation(a, Evaluate(numeric, {angles}),
                         kPenaltyNumericTolerance, skeleton.joint(j).name);
    ExpectSameEvaluation(a, Evaluate(*created, {angles}), 0.0,
                         skeleton.joint(j).name);
  }
}

TEST(JointLimitPenalty, DerivativeMatchesNumericDiffAwayFromTheKink) {
  Random random(19);
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  const Skeleton body = LoadProjectSkeleton("body.json");
  ExpectPenaltyMatchesNumericDiff<1>(hand, hand.FindJoint("index_pip"),
                                     &random);
  ExpectPenaltyMatchesNumericDiff<2>(hand, hand.FindJoint("index_mcp"),
                                     &random);
  ExpectPenaltyMatchesNumericDiff<3>(body, body.FindJoint("l_shoulder"),
                                     &random);
}

}  // namespace
}  // namespace ceres_ik
