// The relaxation (R1)-(R5) checked without any SDP solver: the rank-3 point
// a pose stands for (Relaxation::Lift) must satisfy every constraint, have
// the pose's objective f, and a PSD certificate block for each cut; outside
// the limits the chord rows must fail.
#include "ceres_ik/relaxation.h"

#include <cmath>
#include <string>

#include "Eigen/Eigenvalues"
#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/dense_sdp_point.h"
#include "tests/test_data.h"

namespace ceres_ik {
namespace {

// Constraint residuals of a lifted exact point are sums of ~100 products of
// unit-size numbers.
constexpr double kRoundOff = 1e-11;

struct Case {
  std::string skeleton;
  ObservedSet set;
  double noise_mm;
  RotationCuts cuts;
};

class LiftedPose : public testing::TestWithParam<Case> {};

TEST_P(LiftedPose, IsFeasibleWithTheObjectiveOfThePose) {
  const Case c = GetParam();
  const Skeleton skeleton = LoadProjectSkeleton(c.skeleton + ".json");
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    Random random(seed);
    const Pose truth = RandomPose(skeleton, RandomPoseOptions(), &random);
    const Observations observations = SyntheticObservations(
        skeleton, truth, SelectObservedJoints(skeleton, c.set), c.noise_mm,
        &random);
    RelaxationOptions options;
    options.rotation_cuts = c.cuts;
    Relaxation relaxation;
    std::string error;
    ASSERT_TRUE(
        Relaxation::Build(skeleton, observations, options, &relaxation, &error))
        << error;
    const sdp::Problem& problem = relaxation.problem();
    ASSERT_TRUE(problem.Validate(&error)) << error;

    Pose pose = truth;
    for (int d = 0; d < skeleton.num_dofs(); ++d) {
      if (relaxation.dof_is_fixed(d))
        pose.angles[d] = relaxation.fixed_value(d);
    }
    const sdp::Solution lifted = relaxation.Lift(pose);
    const std::vector<Eigen::MatrixXd> x = DenseBlocks(problem, lifted);
    // (R1): identity diagonal blocks of G.
    for (const sdp::IdentitySubblock& s : problem.identity_subblocks()) {
      EXPECT_TRUE(
          x[s.block]
              .block(s.start, s.start, s.size, s.size)
              .isApprox(s.scale * Eigen::MatrixXd::Identity(s.size, s.size),
                        kRoundOff));
    }
    // (R2)-(R4): every linear constraint, slacks non-negative.
    for (int i = 0; i < problem.num_constraints(); ++i) {
      EXPECT_NEAR(Inner(problem.constraint_entries(i), x), problem.rhs(i),
                  kRoundOff)
          << "constraint " << i << " seed " << seed;
    }
    for (int k = 0; k < problem.num_blocks(); ++k) {
      if (problem.block_type(k) == sdp::BlockType::kDiagonal) {
        EXPECT_GE(x[k].diagonal().minCoeff(), 0.0);
      }
    }
    // (R5): <C, X> scaled back is f at the optimal root translation; the
    // fixed (tie-break) DOFs do not change f.
    Pose best_t = pose;
    best_t.world_t_root = relaxation.OptimalRootTranslation(pose);
    const double f = ObjectiveF(skeleton, observations, best_t);
    const double relaxed =
        relaxation.ToMm2(Inner(problem.objective_entries(), x));
    // <Q, X> cancels terms of size sum_j w_j ||y_j - ybar||^2 down to f:
    // round-off relative to that size.
    double spread = 0.0;
    for (const JointObservation& o : observations.joints) {
      spread += o.weight * (o.position - best_t.world_t_root).squaredNorm();
    }
    EXPECT_NEAR(relaxed, f, 1e-12 * (1.0 + spread)) << "seed " << seed;
    EXPECT_LE(f, ObjectiveF(skeleton, observations, truth) + 1e-9);
    if (c.noise_mm == 0.0) {
      EXPECT_NEAR(ObjectiveF(skeleton, observations, pose), 0.0, 1e-16)
          << "tie-break changed f";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    HandAndBody, LiftedPose,
    testing::Values(Case{"hand", ObservedSet::kAll, 0.0, RotationCuts::kRoot},
                    Case{"hand", ObservedSet::kEnd, 10.0, RotationCuts::kAll},
                    Case{"body", ObservedSet::kAll, 100.0, RotationCuts::kNone},
                    Case{"body", ObservedSet::kEnd, 0.0, RotationCuts::kAll}));

TEST(Relaxation, ChordRowRejectsAnglesOutsideTheLimits) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  Random random(3);
  Pose pose = RandomPose(skeleton, RandomPoseOptions(), &random);
  const Observations observations = SyntheticObservations(
      skeleton, pose, SelectObservedJoints(skeleton, ObservedSet::kAll), 0.0,
      &random);
  Relaxation relaxation;
  std::string error;
  ASSERT_TRUE(Relaxation::Build(skeleton, observations, RelaxationOptions(),
                                &relaxation, &error));
  // 10 degrees past the upper limit of the first DOF: its chord row needs a
  // negative slack, which Lift clamps to 0, so that row is violated.
  pose.angles[0] = skeleton.dof(0).upper + 10.0 * M_PI / 180.0;
  const sdp::Solution lifted = relaxation.Lift(pose);
  const sdp::Problem& problem = relaxation.problem();
  const std::vector<Eigen::MatrixXd> x = DenseBlocks(problem, lifted);
  int violated = 0;
  for (int i = 0; i < problem.num_constraints(); ++i) {
    if (std::fabs(Inner(problem.constraint_entries(i), x) - problem.rhs(i)) >
        1e-6) {
      ++violated;
    }
  }
  EXPECT_EQ(violated, 1);
}

TEST(QuaternionGram, IsQqTransposeOfTheRotationAndTraceOne) {
  Random random(11);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Quaterniond q = random.UnitQuaternion();
    const Eigen::Matrix4d z = QuaternionGramOfRotation(q.toRotationMatrix());
    const Eigen::Vector4d v(q.w(), q.x(), q.y(), q.z());
    EXPECT_TRUE(z.isApprox(v * v.transpose(), 1e-12));
    EXPECT_NEAR(z.trace(), 1.0, 1e-12);
  }
  // A reflection is outside conv(SO(3)): Q(-I) has a negative eigenvalue.
  const Eigen::Matrix4d z =
      QuaternionGramOfRotation(-Eigen::Matrix3d::Identity());
  EXPECT_LT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(z).eigenvalues()(0),
            -0.1);
}

TEST(TieBreak, FixesOnlyDofsThatMoveNoObservedJoint) {
  // Root, then a joint "a" with a twist about the bone direction (x) and a
  // bend (z); its child "tip" lies on x. Observing only the tip: the twist
  // is the first DOF, the bend follows, so the twist moves the tip unless
  // the bend is 0 - it is observable. A last-DOF twist is not.
  std::vector<JointSpec> joints(3);
  joints[0].name = "root";
  joints[1].name = "a";
  joints[1].parent = "root";
  joints[1].offset = Eigen::Vector3d(10, 0, 0);
  joints[1].dofs = {{"bend", Eigen::Vector3d::UnitZ(), -1.0, 1.0},
                    {"twist", Eigen::Vector3d::UnitX(), -1.0, 1.0}};
  joints[2].name = "tip";
  joints[2].parent = "a";
  joints[2].offset = Eigen::Vector3d(20, 0, 0);
  Skeleton skeleton;
  std::string error;
  ASSERT_TRUE(Skeleton::Create("t", joints, &skeleton, &error)) << error;
  Observations observations;
  observations.joints = {{0, Eigen::Vector3d::Zero(), 1.0},
                         {2, Eigen::Vector3d(30, 0, 0), 1.0}};
  Relaxation relaxation;
  ASSERT_TRUE(Relaxation::Build(skeleton, observations, RelaxationOptions(),
                                &relaxation, &error));
  EXPECT_FALSE(relaxation.dof_is_fixed(0));  // bend moves the tip
  EXPECT_TRUE(relaxation.dof_is_fixed(1));   // twist about the tip's line
  EXPECT_DOUBLE_EQ(relaxation.fixed_value(1), 0.0);
  EXPECT_EQ(relaxation.num_variables(), 3);  // world, root, bend

  // Swapping the order makes the twist come first: now it moves the tip.
  std::swap(joints[1].dofs[0], joints[1].dofs[1]);
  ASSERT_TRUE(Skeleton::Create("t", joints, &skeleton, &error)) << error;
  ASSERT_TRUE(Relaxation::Build(skeleton, observations, RelaxationOptions(),
                                &relaxation, &error));
  EXPECT_EQ(relaxation.num_fixed_dofs(), 0);
}

TEST(Relaxation, RejectsInvalidInput) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  Relaxation relaxation;
  std::string error;
  Observations empty;
  EXPECT_FALSE(Relaxation::Build(skeleton, empty, RelaxationOptions(),
                                 &relaxation, &error));
  EXPECT_NE(error.find("empty"), std::string::npos) << error;
  Observations nan;
  nan.joints = {{0, Eigen::Vector3d(NAN, 0, 0), 1.0}};
  EXPECT_FALSE(Relaxation::Build(skeleton, nan, RelaxationOptions(),
                                 &relaxation, &error));
  EXPECT_NE(error.find("not finite"), std::string::npos) << error;
  RelaxationOptions bad;
  bad.length_scale_mm = -1.0;
  nan.joints[0].position.x() = 0.0;
  EXPECT_FALSE(Relaxation::Build(skeleton, nan, bad, &relaxation, &error));
  EXPECT_NE(error.find("length_scale_mm"), std::string::npos) << error;
}

// Same joints, new positions and weights: UpdateObservations leaves the
// problem exactly as Build would make it (objective and constraints, bit
// for bit); other joints or invalid observations leave it unchanged.
TEST(Relaxation, UpdateObservationsEqualsABuild) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const std::vector<int> joints =
      SelectObservedJoints(skeleton, ObservedSet::kAll);
  Random random(7);
  const Pose a = RandomPose(skeleton, RandomPoseOptions(), &random);
  const Pose b = RandomPose(skeleton, RandomPoseOptions(), &random);
  const Observations first =
      SyntheticObservations(skeleton, a, joints, 0.0, &random);
  Observations second =
      SyntheticObservations(skeleton, b, joints, 5.0, &random);
  second.joints[3].weight = 2.5;
  std::string error;
  Relaxation updated, built;
  ASSERT_TRUE(
      Relaxation::Build(skeleton, first, RelaxationOptions(), &updated, &error))
      << error;
  ASSERT_TRUE(
      Relaxation::Build(skeleton, second, RelaxationOptions(), &built, &error))
      << error;
  ASSERT_TRUE(updated.UpdateObservations(second));
  EXPECT_TRUE(updated.problem().HasSameConstraints(built.problem()));
  const auto& u = updated.problem().objective_entries();
  const auto& v = built.problem().objective_entries();
  ASSERT_EQ(u.size(), v.size());
  for (size_t i = 0; i < u.size(); ++i) {
    EXPECT_EQ(u[i].row, v[i].row);
    EXPECT_EQ(u[i].col, v[i].col);
    EXPECT_EQ(u[i].value, v[i].value) << i;
  }
  EXPECT_EQ(updated.OptimalRootTranslation(b), built.OptimalRootTranslation(b));

  // Fewer joints, or a NaN: false, the relaxation keeps `second`.
  Observations fewer = second;
  fewer.joints.pop_back();
  EXPECT_FALSE(updated.UpdateObservations(fewer));
  Observations nan = second;
  nan.joints[0].position.x() = NAN;
  EXPECT_FALSE(updated.UpdateObservations(nan));
  EXPECT_EQ(updated.problem().objective_entries()[0].value, v[0].value);
  Relaxation empty;
  EXPECT_FALSE(empty.UpdateObservations(second));
}

}  // namespace
}  // namespace ceres_ik
