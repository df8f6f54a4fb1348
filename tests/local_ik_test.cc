#include "ceres_ik/local_ik.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/test_data.h"

namespace ceres_ik {
namespace {

constexpr double kDegree = M_PI / 180.0;
// Issue 2, "Done when": from the truth perturbed by <= 5 degrees per DOF
// the local solver reaches cost (15) below this (mm).
constexpr double kExactFitMm = 1e-6;
constexpr double kMaxPerturbationRad = 5.0 * kDegree;
// Root perturbation: "a few degrees" and "a few mm".
constexpr double kRootRotationPerturbationRad = 3.0 * kDegree;
constexpr double kRootTranslationPerturbationMm = 3.0;
// "No worse than the start": costs are ~10 mm; allow round-off only.
constexpr double kCostRoundOffMm = 1e-9;

// The truth perturbed: every DOF by U[-5, 5] degrees, the root rotation by
// up to 3 degrees about a random axis, the translation by U[-3, 3] mm.
Pose Perturb(const Pose& truth, Random* random) {
  Pose start = truth;
  for (double& a : start.angles) {
    a += random->Uniform(-kMaxPerturbationRad, kMaxPerturbationRad);
  }
  const Eigen::Quaterniond turn(
      Eigen::AngleAxisd(random->Uniform(0.0, kRootRotationPerturbationRad),
                        random->UnitVector()));
  start.world_R_root = (turn * truth.world_R_root).normalized();
  for (int k = 0; k < 3; ++k) {
    start.world_t_root[k] += random->Uniform(-kRootTranslationPerturbationMm,
                                             kRootTranslationPerturbationMm);
  }
  return start;
}

bool SamePose(const Pose& a, const Pose& b) {
  return a.world_t_root == b.world_t_root &&
         a.world_R_root.coeffs() == b.world_R_root.coeffs() &&
         a.angles == b.angles;
}

void ExpectSummaryNotNaN(const LocalIkSolver::Summary& summary) {
  EXPECT_FALSE(std::isnan(summary.cost_mm));
  EXPECT_FALSE(std::isnan(summary.objective_f_mm2));
  EXPECT_FALSE(std::isnan(summary.max_limit_violation_rad));
  EXPECT_FALSE(std::isnan(summary.time_ms));
  for (const LocalIkSolver::StartReport& s : summary.starts) {
    EXPECT_FALSE(std::isnan(s.cost_mm));
    EXPECT_FALSE(std::isnan(s.time_ms));
  }
  EXPECT_EQ(summary.BriefReport().find("nan"), std::string::npos)
      << summary.BriefReport();
}

class PerturbedStart
    : public ::testing::TestWithParam<std::tuple<std::string, FkJacobian>> {};

TEST_P(PerturbedStart, RecoversTheTruthExactly) {
  const Skeleton skeleton = LoadProjectSkeleton(std::get<0>(GetParam()));
  LocalIkSolver::Options options;
  options.jacobian = std::get<1>(GetParam());
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    Random random(seed);
    const Pose truth = RandomPose(skeleton, RandomPoseOptions(), &random);
    const Observations observations = SyntheticObservations(
        skeleton, truth, SelectObservedJoints(skeleton, ObservedSet::kAll), 0.0,
        &random);
    Pose pose = Perturb(truth, &random);
    const double start_cost = Cost15(skeleton, observations, pose);
    LocalIkSolver::Summary summary;
    LocalIkSolver::Solve(options, skeleton, observations, &pose, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
    EXPECT_LT(summary.cost_mm, kExactFitMm)
        << skeleton.name() << " seed " << seed << " from " << start_cost
        << " mm: " << summary.FullReport();
    // The summary's cost is that of the returned pose, recomputed.
    EXPECT_LT(Cost15(skeleton, observations, pose), kExactFitMm);
    EXPECT_EQ(summary.num_starts, 1);
    EXPECT_EQ(summary.best_start, 0);
    EXPECT_EQ(summary.num_exact_starts, 1);
    EXPECT_GT(summary.iterations, 0);
    ExpectSummaryNotNaN(summary);
  }
}

INSTANTIATE_TEST_SUITE_P(
    HandAndBody, PerturbedStart,
    ::testing::Combine(::testing::Values("hand.json", "body.json"),
                       ::testing::Values(FkJacobian::kAnalytic,
                                         FkJacobian::kAutoDiff)),
    [](const ::testing::TestParamInfo<PerturbedStart::ParamType>& info) {
      std::string name = std::get<0>(info.param);
      name = name.substr(0, name.find('.'));
      return name + (std::get<1>(info.param) == FkJacobian::kAnalytic
                         ? "Analytic"
                         : "AutoDiff");
    });

struct ProblemCase {
  Skeleton skeleton;
  Pose truth;
  Observations observations;
};

ProblemCase MakeCase(const std::string& file, uint64_t seed, ObservedSet set,
                     double noise_mm) {
  ProblemCase c;
  c.skeleton = LoadProjectSkeleton(file);
  Random random(seed);
  c.truth = RandomPose(c.skeleton, RandomPoseOptions(), &random);
  c.observations = SyntheticObservations(c.skeleton, c.truth,
                                         SelectObservedJoints(c.skeleton, set),
                                         noise_mm, &random);
  return c;
}

TEST(LocalIkSolver, MultiStartIsDeterministicForASeed) {
  const ProblemCase c = MakeCase("hand.json", 3, ObservedSet::kEnd, 2.0);
  LocalIkSolver::Options options;
  options.num_starts = 6;
  options.seed = 123;
  Pose a, b;
  LocalIkSolver::Summary sa, sb;
  LocalIkSolver::SolveFromRandomStarts(options, c.skeleton, c.observations, &a,
                                       &sa);
  LocalIkSolver::SolveFromRandomStarts(options, c.skeleton, c.observations, &b,
                                       &sb);
  ASSERT_TRUE(sa.IsSolutionUsable()) << sa.message;
  EXPECT_TRUE(SamePose(a, b));
  EXPECT_EQ(sa.cost_mm, sb.cost_mm);
  EXPECT_EQ(sa.best_start, sb.best_start);
  ASSERT_EQ(sa.starts.size(), sb.starts.size());
  for (size_t s = 0; s < sa.starts.size(); ++s) {
    EXPECT_EQ(sa.starts[s].cost_mm, sb.starts[s].cost_mm);
    EXPECT_EQ(sa.starts[s].iterations, sb.starts[s].iterations);
  }
  // Another seed gives other starts.
  options.seed = 124;
  Pose other;
  LocalIkSolver::Summary so;
  LocalIkSolver::SolveFromRandomStarts(options, c.skeleton, c.observations,
                                       &other, &so);
  EXPECT_NE(sa.starts[0].cost_mm, so.starts[0].cost_mm);
  // RandomStart itself is seeded.
  Random r1(9), r2(9);
  EXPECT_TRUE(SamePose(RandomStart(c.skeleton, c.observations, &r1),
                       RandomStart(c.skeleton, c.observations, &r2)));
}

TEST(LocalIkSolver, BestOfKIsNoWorseThanEveryStart) {
  for (const char* file : {"hand.json", "body.json"}) {
    const ProblemCase c = MakeCase(file, 4, ObservedSet::kEnd, 5.0);
    LocalIkSolver::Options options;
    options.num_starts = 8;
    options.seed = 5;
    options.exact_fit_tolerance_mm = 3.0;  // Some starts count, some not.
    Pose pose;
    LocalIkSolver::Summary summary;
    LocalIkSolver::SolveFromRandomStarts(options, c.skeleton, c.observations,
                                         &pose, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
    ASSERT_EQ(static_cast<int>(summary.starts.size()), options.num_starts);
    EXPECT_EQ(summary.num_starts, options.num_starts);
    ASSERT_GE(summary.best_start, 0);
    ASSERT_LT(summary.best_start, options.num_starts);
    int exact = 0;
    for (const LocalIkSolver::StartReport& s : summary.starts) {
      EXPECT_LE(summary.cost_mm, s.cost_mm) << file;
      // Exact fits judge every target: the largest per-joint error.
      exact += s.max_error_mm <= options.exact_fit_tolerance_mm ? 1 : 0;
    }
    EXPECT_EQ(summary.cost_mm, summary.starts[summary.best_start].cost_mm);
    EXPECT_EQ(summary.num_exact_starts, exact);
    EXPECT_EQ(summary.cost_mm, Cost15(c.skeleton, c.observations, pose));
    ExpectSummaryNotNaN(summary);
    // Random starts put the root at the observed root.
    Random random(1);
    EXPECT_EQ(RandomStart(c.skeleton, c.observations, &random).world_t_root,
              c.observations.joints[0].position);
  }
}

TEST(LocalIkSolver, RandomStartIsWithinLimits) {
  const ProblemCase c = MakeCase("body.json", 6, ObservedSet::kAll, 0.0);
  Random random(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Pose start = RandomStart(c.skeleton, c.observations, &random);
    EXPECT_EQ(MaxLimitViolation(c.skeleton, start), 0.0);
    EXPECT_TRUE(start.IsValidFor(c.skeleton));
  }
}

TEST(LocalIkSolverOptions, InvalidOptionsAreRejected) {
  using Options = LocalIkSolver::Options;
  struct Case {
    const char* field;
    void (*breaks)(Options*);
  };
  const Case cases[] = {
      {"limit_weight", [](Options* o) { o->limit_weight = -1.0; }},
      {"limit_weight",
       [](Options* o) {
         o->limit_weight = std::numeric_limits<double>::quiet_NaN();
       }},
      {"limit_weight",
       [](Options* o) {
         o->limit_weight = std::numeric_limits<double>::infinity();
       }},
      {"max_iterations", [](Options* o) { o->max_iterations = 0; }},
      {"max_time_seconds", [](Options* o) { o->max_time_seconds = 0.0; }},
      {"tolerance", [](Options* o) { o->function_tolerance = 0.0; }},
      {"tolerance", [](Options* o) { o->gradient_tolerance = -1.0; }},
      {"tolerance", [](Options* o) { o->parameter_tolerance = 0.0; }},
      {"num_starts", [](Options* o) { o->num_starts = 0; }},
      {"exact_fit_tolerance_mm",
       [](Options* o) { o->exact_fit_tolerance_mm = -0.1; }},
  };
  std::string error;
  EXPECT_TRUE(Options().IsValid(&error)) << error;
  const ProblemCase c = MakeCase("hand.json", 8, ObservedSet::kAll, 0.0);
  for (const Case& k : cases) {
    Options options;
    k.breaks(&options);
    error.clear();
    EXPECT_FALSE(options.IsValid(&error)) << k.field;
    EXPECT_NE(error.find(k.field), std::string::npos)
        << "'" << error << "' does not name " << k.field;
    // The solvers refuse to run and leave the pose as given.
    Pose pose = c.truth;
    LocalIkSolver::Summary summary;
    LocalIkSolver::Solve(options, c.skeleton, c.observations, &pose, &summary);
    EXPECT_NE(summary.message.find("invalid options"), std::string::npos);
    EXPECT_NE(summary.message.find(k.field), std::string::npos);
    EXPECT_FALSE(summary.IsSolutionUsable());
    EXPECT_TRUE(SamePose(pose, c.truth));
    LocalIkSolver::SolveFromRandomStarts(options, c.skeleton, c.observations,
                                         &pose, &summary);
    EXPECT_NE(summary.message.find("invalid options"), std::string::npos);
    EXPECT_FALSE(summary.IsSolutionUsable());
    EXPECT_TRUE(SamePose(pose, c.truth));
    ExpectSummaryNotNaN(summary);
  }
}

TEST(LocalIkSolver, InvalidObservationsLeaveThePoseUntouched) {
  const ProblemCase c = MakeCase("hand.json", 9, ObservedSet::kAll, 0.0);
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    const char* what;  // Expected in the message.
    Observations observations;
  };
  std::vector<Case> cases;
  cases.push_back({"empty", Observations()});
  Observations o = c.observations;
  o.joints[2].joint = -1;
  cases.push_back({"joint index -1", o});
  o = c.observations;
  o.joints[2].joint = c.skeleton.num_joints();
  cases.push_back({"joint index 21", o});
  o = c.observations;
  o.joints[3].position.y() = kNaN;
  cases.push_back({"not finite", o});
  o = c.observations;
  o.joints[4].weight = 0.0;
  cases.push_back({"weight", o});
  o = c.observations;
  o.joints[4].weight = -2.0;
  cases.push_back({"weight", o});
  o = c.observations;
  o.joints[4].weight = std::numeric_limits<double>::infinity();
  cases.push_back({"weight", o});
  o = c.observations;
  o.joints[5].joint = o.joints[1].joint;
  cases.push_back({"observed twice", o});
  for (const Case& k : cases) {
    std::string error;
    EXPECT_FALSE(ValidateObservations(c.skeleton, k.observations, &error));
    EXPECT_NE(error.find(k.what), std::string::npos) << error;
    for (int random_starts = 0; random_starts < 2; ++random_starts) {
      Pose pose = c.truth;
      LocalIkSolver::Summary summary;
      if (random_starts) {
        LocalIkSolver::SolveFromRandomStarts(LocalIkSolver::Options(),
                                             c.skeleton, k.observations, &pose,
                                             &summary);
      } else {
        LocalIkSolver::Solve(LocalIkSolver::Options(), c.skeleton,
                             k.observations, &pose, &summary);
      }
      EXPECT_NE(summary.message.find("invalid observations"), std::string::npos)
          << summary.message;
      EXPECT_NE(summary.message.find(k.what), std::string::npos)
          << summary.message;
      EXPECT_FALSE(summary.IsSolutionUsable());
      EXPECT_TRUE(SamePose(pose, c.truth)) << k.what;
      ExpectSummaryNotNaN(summary);
    }
  }
}

TEST(LocalIkSolver, InvalidInitialPoseIsRejected) {
  const ProblemCase c = MakeCase("hand.json", 10, ObservedSet::kAll, 0.0);
  Pose wrong_size = c.truth;
  wrong_size.angles.pop_back();
  Pose not_finite = c.truth;
  not_finite.angles[0] = std::numeric_limits<double>::infinity();
  for (const Pose& given : {wrong_size, not_finite}) {
    Pose pose = given;
    LocalIkSolver::Summary summary;
    LocalIkSolver::Solve(LocalIkSolver::Options(), c.skeleton, c.observations,
                         &pose, &summary);
    EXPECT_NE(summary.message.find("invalid initial pose"), std::string::npos);
    EXPECT_FALSE(summary.IsSolutionUsable());
    EXPECT_EQ(pose.angles.size(), given.angles.size());
    EXPECT_EQ(pose.angles[0], given.angles[0]);
    ExpectSummaryNotNaN(summary);
  }
}

TEST(LocalIkSolver, EveryMethodRunsAndDoesNotWorsenTheStart) {
  const LocalMethod methods[] = {LocalMethod::kLevenbergMarquardt,
                                 LocalMethod::kDogleg,
                                 LocalMethod::kSteepestDescent,
                                 LocalMethod::kNonlinearConjugateGradient,
                                 LocalMethod::kLbfgs,
                                 LocalMethod::kBfgs};
  const ProblemCase c = MakeCase("hand.json", 11, ObservedSet::kAll, 1.0);
  Random random(12);
  const Pose start = Perturb(c.truth, &random);
  // Eq. (16) at the start, in the same units as Ceres' cost (x2).
  const double start_cost = Cost15(c.skeleton, c.observations, start);
  for (LocalMethod method : methods) {
    LocalIkSolver::Options options;
    options.method = method;
    // Ceres' line search takes no bounds: the penalty of eq. (16) only.
    options.hard_limits = method == LocalMethod::kLevenbergMarquardt ||
                          method == LocalMethod::kDogleg;
    // Line search runs 100 x max_iterations iterations; keep it short.
    options.max_iterations = 20;
    Pose pose = start;
    LocalIkSolver::Summary summary;
    LocalIkSolver::Solve(options, c.skeleton, c.observations, &pose, &summary);
    const std::string name = LocalMethodToString(method);
    EXPECT_TRUE(summary.IsSolutionUsable()) << name << ": " << summary.message;
    EXPECT_TRUE(std::isfinite(summary.cost_mm)) << name;
    EXPECT_LE(summary.cost_mm, start_cost + kCostRoundOffMm) << name;
    EXPECT_TRUE(pose.IsValidFor(c.skeleton)) << name;
    ExpectSummaryNotNaN(summary);
    LocalMethod parsed;
    ASSERT_TRUE(LocalMethodFromString(name, &parsed)) << name;
    EXPECT_EQ(parsed, method);
  }
  LocalMethod parsed;
  EXPECT_FALSE(LocalMethodFromString("newton", &parsed));
}

// Targets that only a pose outside the limits reaches: by default the limits
// are constraints (the answer is inside them, reported angles wrapped into
// their intervals); with hard_limits = false, the paper's penalty, the
// answer trades limit violations for a lower f. On main the default was the
// penalty.
TEST(LocalIkSolver, LimitsAreConstraintsByDefault) {
  const ProblemCase c = MakeCase("hand.json", 4, ObservedSet::kAll, 0.0);
  Pose beyond = c.truth;
  for (int d = 0; d < c.skeleton.num_dofs(); ++d) {
    beyond.angles[d] = c.skeleton.dof(d).upper + 0.5;
  }
  Random random(2);
  const Observations observations = SyntheticObservations(
      c.skeleton, beyond, SelectObservedJoints(c.skeleton, ObservedSet::kAll),
      0.0, &random);
  LocalIkSolver::Options options;
  EXPECT_TRUE(options.hard_limits);
  options.num_starts = 3;
  LocalIkSolver::Summary summary;
  Pose pose;
  LocalIkSolver::SolveFromRandomStarts(options, c.skeleton, observations, &pose,
                                       &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  EXPECT_EQ(MaxLimitViolation(c.skeleton, pose), 0.0);
  EXPECT_EQ(summary.max_limit_violation_rad, 0.0);
  for (int d = 0; d < c.skeleton.num_dofs(); ++d) {
    EXPECT_GE(pose.angles[d], c.skeleton.dof(d).lower);
    EXPECT_LE(pose.angles[d], c.skeleton.dof(d).upper);
  }
  const double bounded_f = summary.objective_f_mm2;

  options.hard_limits = false;
  LocalIkSolver::SolveFromRandomStarts(options, c.skeleton, observations, &pose,
                                       &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  EXPECT_GT(summary.max_limit_violation_rad, 1e-3);
  EXPECT_LT(summary.objective_f_mm2, bounded_f);
  EXPECT_NE(summary.BriefReport().find("penalty"), std::string::npos);
}

// A start outside the limits is moved in (Ceres rejects infeasible starts).
TEST(LocalIkSolver, StartOutsideTheLimitsIsMovedIn) {
  const ProblemCase c = MakeCase("hand.json", 6, ObservedSet::kAll, 0.0);
  Pose pose = c.truth;
  for (double& a : pose.angles) a += 3.0;
  LocalIkSolver::Summary summary;
  LocalIkSolver::Solve(LocalIkSolver::Options(), c.skeleton, c.observations,
                       &pose, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  EXPECT_EQ(MaxLimitViolation(c.skeleton, pose), 0.0);
}

// The exact-fit count judges every target: one target 1 mm off among 21
// exact ones gives an RMS cost (15) of about 0.2 mm but a max error near
// 1 mm; with a tolerance between the two the fit is not exact (on main the
// RMS decided and it was).
TEST(LocalIkSolver, ExactFitUsesTheLargestPerJointError) {
  const ProblemCase c = MakeCase("hand.json", 8, ObservedSet::kAll, 0.0);
  Observations observations = c.observations;
  const int tip = c.skeleton.FindJoint("index_tip");
  for (JointObservation& o : observations.joints) {
    if (o.joint == tip) o.position += Eigen::Vector3d(0.0, 0.0, 1.0);
  }
  LocalIkSolver::Options options;
  options.num_starts = 1;
  LocalIkSolver::Summary summary;
  Pose pose = c.truth;
  LocalIkSolver::Solve(options, c.skeleton, observations, &pose, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable());
  const double tolerance = 0.5 * (summary.cost_mm + summary.max_error_mm);
  ASSERT_LT(summary.cost_mm, tolerance);
  ASSERT_GT(summary.max_error_mm, tolerance);
  EXPECT_DOUBLE_EQ(summary.max_error_mm,
                   MaxJointError(c.skeleton, observations, pose));
  options.exact_fit_tolerance_mm = tolerance;
  pose = c.truth;
  LocalIkSolver::Solve(options, c.skeleton, observations, &pose, &summary);
  EXPECT_EQ(summary.num_exact_starts, 0);
}

TEST(LocalIkSolver, SummaryBeforeASolve) {
  const LocalIkSolver::Summary summary;
  EXPECT_EQ(summary.cost_mm, -1.0);
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_EQ(summary.BriefReport().find("nan"), std::string::npos);
  EXPECT_FALSE(summary.FullReport().empty());
}

}  // namespace
}  // namespace ceres_ik
