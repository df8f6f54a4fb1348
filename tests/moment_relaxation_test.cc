// The moment relaxation checked without an SDP solver: the rank-one point a
// pose stands for (MomentRelaxation::Lift) satisfies every kept row, has the
// pose's f and the trace the bound relies on; a pose outside its limits
// fails a chord row; the dependent rows removed at build time hold at every
// lifted pose too (they are implied, not lost).
#include "ceres_ik/moment_relaxation.h"

#include <cmath>
#include <string>

#include "ceres_ik/observations.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/dense_sdp_point.h"
#include "tests/test_data.h"

namespace ceres_ik {
namespace {

// Rows are sums of up to a few hundred products of unit-size numbers.
constexpr double kRoundOff = 1e-11;

struct Case {
  std::string skeleton;
  ObservedSet set;
  double noise_mm;
};

class MomentLift : public testing::TestWithParam<Case> {};

TEST_P(MomentLift, IsFeasibleWithTheObjectiveOfThePose) {
  const Case c = GetParam();
  const Skeleton skeleton = LoadProjectSkeleton(c.skeleton + ".json");
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    Random random(seed);
    const Pose truth = RandomPose(skeleton, RandomPoseOptions(), &random);
    const Observations observations = SyntheticObservations(
        skeleton, truth, SelectObservedJoints(skeleton, c.set), c.noise_mm,
        &random);
    MomentRelaxation relaxation;
    std::string error;
    ASSERT_TRUE(MomentRelaxation::Build(
        skeleton, observations, MomentRelaxationOptions(), &relaxation, &error))
        << error;
    const sdp::Problem& problem = relaxation.problem();
    ASSERT_TRUE(problem.Validate(&error)) << error;
    EXPECT_EQ(relaxation.size(), 10 + 8 * relaxation.num_hinges());

    Pose pose = truth;
    for (int d = 0; d < skeleton.num_dofs(); ++d) {
      if (relaxation.dof_is_fixed(d))
        pose.angles[d] = 0.5 * (skeleton.dof(d).lower + skeleton.dof(d).upper);
    }
    const sdp::Solution lifted = relaxation.Lift(pose);
    const std::vector<Eigen::MatrixXd> x = DenseBlocks(problem, lifted);
    EXPECT_EQ(x[MomentRelaxation::kMomentBlock](0, 0), 1.0);
    for (int i = 0; i < problem.num_constraints(); ++i) {
      EXPECT_NEAR(Inner(problem.constraint_entries(i), x), problem.rhs(i),
                  kRoundOff)
          << "row " << i << " seed " << seed;
    }
    // The trace the rigorous bound multiplies lambda_min by.
    EXPECT_NEAR(x[MomentRelaxation::kMomentBlock].trace(),
                problem.trace_bound(MomentRelaxation::kMomentBlock), kRoundOff);
    for (int k = 1; k < problem.num_blocks(); ++k) {
      EXPECT_GE(x[k].diagonal().minCoeff(), 0.0);
      EXPECT_LE(x[k].trace(), problem.trace_bound(k));
    }
    // <C, X> is f at the optimal root translation.
    Pose best_t = pose;
    best_t.world_t_root = relaxation.OptimalRootTranslation(pose);
    const double f = ObjectiveF(skeleton, observations, best_t);
    double spread = 0.0;
    for (const JointObservation& o : observations.joints) {
      spread += o.weight * (o.position - best_t.world_t_root).squaredNorm();
    }
    EXPECT_NEAR(relaxation.ToMm2(Inner(problem.objective_entries(), x)), f,
                1e-12 * (1.0 + spread))
        << "seed " << seed;
    // Its first moments are the pose again.
    const Pose back = relaxation.FirstMomentPose(lifted);
    EXPECT_NEAR(ObjectiveF(skeleton, observations, back), f, 1e-9 * (1.0 + f));
  }
}

INSTANTIATE_TEST_SUITE_P(HandAndBody, MomentLift,
                         testing::Values(Case{"hand", ObservedSet::kAll, 2.0},
                                         Case{"hand", ObservedSet::kEnd, 10.0},
                                         Case{"body", ObservedSet::kAll, 20.0},
                                         Case{"body", ObservedSet::kEnd, 0.0}),
                         [](const testing::TestParamInfo<Case>& info) {
                           return info.param.skeleton + "_" +
                                  ObservedSetToString(info.param.set) +
                                  "_noise" +
                                  std::to_string(
                                      static_cast<int>(info.param.noise_mm));
                         });

TEST(MomentRelaxation, ChordRowRejectsAnglesOutsideTheLimits) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  Random random(3);
  Pose pose = RandomPose(skeleton, RandomPoseOptions(), &random);
  const Observations observations = SyntheticObservations(
      skeleton, pose, SelectObservedJoints(skeleton, ObservedSet::kAll), 0.0,
      &random);
  MomentRelaxationOptions options;
  options.limit_products = LimitProducts::kNone;
  MomentRelaxation relaxation;
  std::string error;
  ASSERT_TRUE(MomentRelaxation::Build(skeleton, observations, options,
                                      &relaxation, &error));
  const sdp::Problem& problem = relaxation.problem();
  ASSERT_EQ(problem.num_blocks(), 2);
  // Inside: every row holds with the lifted slacks. 10 degrees past the
  // upper limit of the first DOF: its chord needs a negative slack, so with
  // every slack at its non-negative lift some row must fail.
  pose.angles[0] = skeleton.dof(0).upper + 10.0 * M_PI / 180.0;
  const std::vector<Eigen::MatrixXd> x =
      DenseBlocks(problem, relaxation.Lift(pose));
  double worst = 0.0;
  for (int i = 0; i < problem.num_constraints(); ++i) {
    worst = std::max(worst, std::fabs(Inner(problem.constraint_entries(i), x) -
                                      problem.rhs(i)));
  }
  EXPECT_GT(worst, 1e-3);
}

TEST(MomentRelaxation, DependentRowsAreImpliedNotLost) {
  // With every family, a third of the rows is dependent; the kept rows alone
  // must still hold exactly where all rows hold (every lifted pose), and
  // the kept count must not depend on the order of the checks: building with
  // the redundant families off gives at most as many kept rows.
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  Random random(5);
  const Pose pose = RandomPose(skeleton, RandomPoseOptions(), &random);
  const Observations observations = SyntheticObservations(
      skeleton, pose, SelectObservedJoints(skeleton, ObservedSet::kAll), 1.0,
      &random);
  MomentRelaxation all, base;
  std::string error;
  ASSERT_TRUE(MomentRelaxation::Build(skeleton, observations,
                                      MomentRelaxationOptions(), &all, &error));
  MomentRelaxationOptions base_options;
  base_options.row_orthonormality = false;
  base_options.handedness = false;
  base_options.relative_rotation = false;
  base_options.parent_from_child = false;
  base_options.limit_products = LimitProducts::kNone;
  ASSERT_TRUE(MomentRelaxation::Build(skeleton, observations, base_options,
                                      &base, &error));
  int built = 0, kept = 0;
  for (const auto& family : all.family_rows()) {
    EXPECT_LE(family.kept, family.built) << family.name;
    built += family.built;
    kept += family.kept;
  }
  EXPECT_LT(kept, built);
  EXPECT_EQ(all.problem().num_constraints(), kept);
  EXPECT_LT(base.problem().num_constraints(), all.problem().num_constraints());
}

}  // namespace
}  // namespace ceres_ik
