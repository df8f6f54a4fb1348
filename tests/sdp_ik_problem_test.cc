// SdpIkProblem end to end: exact fits, limits, certificate soundness against
// multi-start local IK, embedding in a user-owned ceres::Problem, invalid
// input. (Agreement with csdp: sdp_ik_csdp_test.cc.)
#include "ceres_ik/sdp_ik_problem.h"

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/local_ik.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/test_data.h"

namespace ceres_ik {
namespace {

// Deterministic: the SDP stops on its tolerances, not on the wall clock
// (a loaded CI machine must not change the answer).
SdpIkProblem::Options DeterministicOptions() {
  SdpIkProblem::Options options;
  options.sdp.max_time_seconds = 60.0;
  return options;
}

Observations Synthetic(const Skeleton& skeleton, uint64_t seed, ObservedSet set,
                       double noise_mm, Pose* truth) {
  Random random(seed);
  *truth = RandomPose(skeleton, RandomPoseOptions(), &random);
  return SyntheticObservations(
      skeleton, *truth, SelectObservedJoints(skeleton, set), noise_mm, &random);
}

// Hand, every joint observed, 10 mm noise: no pose fits exactly and the
// relaxation is nearly tight (d close to f).
Observations NoisyAllJointHand(const Skeleton& skeleton) {
  Pose truth;
  return Synthetic(skeleton, 1, ObservedSet::kAll, 10.0, &truth);
}

// Only the roundings of the SDP iterates are refined (no fallback starts, no
// redraws at the early stops), so their counts can be checked.
SdpIkProblem::Options RoundingsOnlyOptions() {
  SdpIkProblem::Options options;
  options.sdp.max_time_seconds = 5.0;
  options.fallback_random_starts = 0;
  options.early_stop_redraws = 0;
  return options;
}

TEST(SdpIkProblem, NoiseFreeHandIsFittedExactlyWithinTheLimits) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    Pose truth;
    const Observations observations =
        Synthetic(skeleton, seed, ObservedSet::kAll, 0.0, &truth);
    SdpIkProblem sdp_ik(&skeleton, DeterministicOptions());
    SdpIkProblem::Summary summary;
    Pose pose;
    ASSERT_TRUE(sdp_ik.Solve(observations, &pose, &summary));
    EXPECT_LE(summary.cost_mm, 0.01) << summary.FullReport();
    EXPECT_EQ(summary.max_limit_violation_rad, 0.0);
    for (int d = 0; d < skeleton.num_dofs(); ++d) {
      EXPECT_GE(pose.angles[d], skeleton.dof(d).lower);
      EXPECT_LE(pose.angles[d], skeleton.dof(d).upper);
    }
    EXPECT_TRUE(std::isfinite(summary.cost_mm));
    EXPECT_TRUE(std::isfinite(summary.gap_mm2) || !summary.certified);
  }
}

// 20 bounded local starts never end below the lower bound (it is rigorous
// whenever finite: no pose within the limits is below it), nor below a
// certified f by more than the tolerance.
void ExpectNotContradictedByLocalStarts(const Skeleton& skeleton,
                                        const Observations& observations,
                                        const SdpIkProblem::Summary& summary,
                                        uint64_t seed) {
  LocalIkSolver::Options options;
  options.num_starts = 20;
  options.hard_limits = true;
  options.seed = seed;
  LocalIkSolver::Summary local;
  Pose local_pose;
  LocalIkSolver::SolveFromRandomStarts(options, skeleton, observations,
                                       &local_pose, &local);
  if (std::isfinite(summary.lower_bound_mm2)) {
    EXPECT_GE(local.objective_f_mm2, summary.lower_bound_mm2 - 1e-9);
  }
  if (summary.certified) {
    EXPECT_GE(local.objective_f_mm2,
              summary.objective_f_mm2 - summary.gap_tolerance_mm2);
  }
}

TEST(SdpIkProblem, CertificateIsNeverContradictedByLocalStarts) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    Pose truth;
    const Observations observations =
        Synthetic(skeleton, seed, ObservedSet::kAll, 10.0, &truth);
    // The bound is valid whenever the SDP stops: no need to wait for it.
    SdpIkProblem sdp_ik(&skeleton);
    SdpIkProblem::Summary summary;
    Pose pose;
    ASSERT_TRUE(sdp_ik.Solve(observations, &pose, &summary));
    ExpectNotContradictedByLocalStarts(skeleton, observations, summary, seed);
  }
}

// The moment relaxation certifies noisy hands with every joint observed,
// which the Gram relaxation does not (its gap there is ~0.5-1 mm^2 against a
// tolerance of 7e-4), and its certificates hold against 20 bounded local
// starts.
TEST(SdpIkProblem, MomentRelaxationCertifiesNoisyHands) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  SdpIkProblem::Options options;
  options.relaxation_type = RelaxationType::kMoment;
  int certified = 0, gram_certified = 0;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    Pose truth;
    const Observations observations =
        Synthetic(skeleton, seed, ObservedSet::kAll, 2.0, &truth);
    SdpIkProblem sdp_ik(&skeleton, options);
    SdpIkProblem::Summary summary;
    Pose pose;
    ASSERT_TRUE(sdp_ik.Solve(observations, &pose, &summary));
    EXPECT_EQ(summary.relaxation_type, RelaxationType::kMoment);
    EXPECT_EQ(summary.sdp_summary.termination_type,
              sdp::TerminationType::kConvergence)
        << summary.sdp_summary.message;
    EXPECT_EQ(summary.max_limit_violation_rad, 0.0);
    certified += summary.certified ? 1 : 0;
    ExpectNotContradictedByLocalStarts(skeleton, observations, summary, seed);
    SdpIkProblem gram(&skeleton);
    ASSERT_TRUE(gram.Solve(observations, &pose, &summary));
    gram_certified += summary.certified ? 1 : 0;
  }
  EXPECT_GE(certified, 2);
  EXPECT_EQ(gram_certified, 0);
}

// f >= 0, so an exact fit certifies itself: the SDP stops at the first
// early-stop iterate whose rounding refines to one, long before it
// converges, and the answer is the same exact fit.
TEST(SdpIkProblem, EarlyStopCertifiesExactFitsBeforeTheSdpConverges) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  int stopped_early = 0;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    Pose truth;
    const Observations observations =
        Synthetic(skeleton, seed, ObservedSet::kEnd, 0.0, &truth);
    SdpIkProblem::Options full_options = DeterministicOptions();
    full_options.early_stop_iterations.clear();
    SdpIkProblem full(&skeleton, full_options);
    SdpIkProblem early(&skeleton, DeterministicOptions());
    SdpIkProblem::Summary full_summary, early_summary;
    Pose full_pose, early_pose;
    ASSERT_TRUE(full.Solve(observations, &full_pose, &full_summary));
    ASSERT_TRUE(early.Solve(observations, &early_pose, &early_summary));
    EXPECT_EQ(full_summary.sdp_early_stop_iterations, -1);
    EXPECT_TRUE(early_summary.certified) << early_summary.FullReport();
    EXPECT_LE(early_summary.cost_mm, 0.01) << early_summary.FullReport();
    EXPECT_EQ(early_summary.max_limit_violation_rad, 0.0);
    if (early_summary.sdp_early_stop_iterations < 0) continue;
    ++stopped_early;
    EXPECT_EQ(early_summary.sdp_summary.inner_iterations,
              early_summary.sdp_early_stop_iterations);
    EXPECT_LT(early_summary.sdp_summary.inner_iterations,
              full_summary.sdp_summary.inner_iterations);
    // The SDP's bound at the early stop is still rigorous.
    if (std::isfinite(early_summary.sdp_lower_bound_mm2)) {
      EXPECT_LE(early_summary.sdp_lower_bound_mm2,
                early_summary.objective_f_mm2 + 1e-9);
    }
    EXPECT_NE(early_summary.message.find("stopped early"), std::string::npos);
  }
  EXPECT_GE(stopped_early, 2);
}

// With noise and every joint observed no pose fits exactly: no early stop,
// the SDP runs to its own end.
TEST(SdpIkProblem, NoEarlyStopWithoutAnExactFit) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const Observations observations = NoisyAllJointHand(skeleton);
  SdpIkProblem::Options options = RoundingsOnlyOptions();
  SdpIkProblem sdp_ik(&skeleton, options);
  SdpIkProblem::Summary summary;
  Pose pose;
  ASSERT_TRUE(sdp_ik.Solve(observations, &pose, &summary));
  EXPECT_GT(summary.cost_mm, 1.0);
  EXPECT_EQ(summary.sdp_early_stop_iterations, -1);
  EXPECT_GT(summary.sdp_summary.inner_iterations,
            options.early_stop_iterations.back());
  // One refined rounding per early-stop iterate, then the final ones.
  int early_candidates = 0;
  for (const SdpIkProblem::Candidate& c : summary.candidates) {
    if (c.sdp_iterations >= 0 &&
        c.sdp_iterations < summary.sdp_summary.inner_iterations) {
      ++early_candidates;
    }
  }
  EXPECT_EQ(early_candidates, 3 * options.early_stop_iterations.size());
}

// Noisy, all observed: no early stop succeeds and every refinement ends at
// the same f. With early_stop_candidates = 3 the first stop refines three
// roundings (no f before it to repeat), the later ones only one each.
TEST(SdpIkProblem, MoreEarlyStopCandidatesOnlyWhileTheFitChanges) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const Observations observations = NoisyAllJointHand(skeleton);
  SdpIkProblem::Options options = RoundingsOnlyOptions();
  options.early_stop_candidates = 3;
  SdpIkProblem sdp_ik(&skeleton, options);
  SdpIkProblem::Summary summary;
  Pose pose;
  ASSERT_TRUE(sdp_ik.Solve(observations, &pose, &summary));
  ASSERT_EQ(summary.sdp_early_stop_iterations, -1);
  std::vector<int> refined_per_stop(options.early_stop_iterations.size(), 0);
  for (const SdpIkProblem::Candidate& c : summary.candidates) {
    for (size_t k = 0; k < options.early_stop_iterations.size(); ++k) {
      if (c.sdp_iterations == options.early_stop_iterations[k] &&
          c.refined_cost_mm >= 0.0) {
        ++refined_per_stop[k];
      }
    }
  }
  EXPECT_EQ(refined_per_stop.front(), 3);
  for (size_t k = 1; k < refined_per_stop.size(); ++k) {
    EXPECT_EQ(refined_per_stop[k], 1) << "stop " << k;
  }
}

// Where the bound explains most of f (noisy, all observed: the relaxation
// is nearly tight), the fallback stops after fallback_patience starts that
// did not improve f, and ends at the f all 60 starts reach.
TEST(SdpIkProblem, FallbackStopsWhenStartsStopImprovingANearlyTightFit) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const Observations observations = NoisyAllJointHand(skeleton);
  SdpIkProblem::Options options;
  options.sdp.max_time_seconds = 5.0;
  options.fallback_patience = 1000;
  SdpIkProblem all_starts(&skeleton, options);
  SdpIkProblem::Summary full;
  Pose pose_full;
  ASSERT_TRUE(all_starts.Solve(observations, &pose_full, &full));
  ASSERT_FALSE(full.certified);
  ASSERT_GE(full.lower_bound_mm2, 0.5 * full.objective_f_mm2);
  EXPECT_EQ(full.fallback_starts_used, options.fallback_random_starts);

  options.fallback_patience = 5;
  SdpIkProblem patient(&skeleton, options);
  SdpIkProblem::Summary summary;
  Pose pose;
  ASSERT_TRUE(patient.Solve(observations, &pose, &summary));
  EXPECT_LT(summary.fallback_starts_used, options.fallback_random_starts);
  EXPECT_GE(summary.fallback_starts_used, options.fallback_patience);
  EXPECT_NEAR(summary.objective_f_mm2, full.objective_f_mm2,
              full.gap_tolerance_mm2);
}

// A user residual on top: pull the index MCP flexion toward a target angle.
struct AnglePrior {
  explicit AnglePrior(double target) : target(target) {}
  template <typename T>
  bool operator()(const T* angles, T* residual) const {
    residual[0] = T(1e3) * (angles[1] - T(target));  // [0] abd, [1] flexion
    return true;
  }
  double target;
};

// A solve whose pose came from a fallback start leaves no warm start: that
// SDP solution's roundings failed, and the next frame's would too (CMU
// 02_01: 25 frames in a row). Otherwise the next solve is warm-started.
TEST(SdpIkProblem, NextSolveStartsColdAfterAFallbackFoundThePose) {
  const Skeleton skeleton = LoadProjectSkeleton("body.json");
  SdpIkProblem::Options options = DeterministicOptions();
  // Two SDP iterations and no early stops: the roundings often miss the
  // exact fit on the body, so both cases occur within a few poses.
  options.early_stop_iterations.clear();
  options.sdp.max_iterations = 2;
  int from_fallback = 0, from_rounding = 0;
  for (uint64_t seed = 1;
       seed <= 20 && (from_fallback == 0 || from_rounding == 0); ++seed) {
    Pose truth;
    const Observations observations =
        Synthetic(skeleton, seed, ObservedSet::kAll, 0.0, &truth);
    SdpIkProblem sdp_ik(&skeleton, options);
    SdpIkProblem::Summary first, second;
    Pose pose;
    ASSERT_TRUE(sdp_ik.Solve(observations, &pose, &first));
    ASSERT_GE(first.best_candidate, 0);
    const SdpIkProblem::Candidate& best =
        first.candidates[first.best_candidate];
    const bool fallback =
        best.method == RoundingMethod::kRandomStart && best.sdp_iterations < 0;
    (fallback ? from_fallback : from_rounding)++;
    ASSERT_TRUE(sdp_ik.Solve(observations, &pose, &second));
    EXPECT_EQ(second.sdp_warm_started, !fallback) << "seed " << seed << "\n"
                                                  << first.FullReport();
  }
  EXPECT_GT(from_fallback, 0);
  EXPECT_GT(from_rounding, 0);
}

// One SdpIkProblem for many poses of the same observed joints (ik_bench,
// tracking) compiles the relaxation's constraints once; each solve is the
// one a fresh SdpIkProblem makes (warm start off, so they start alike).
TEST(SdpIkProblem, SolvesOfTheSameJointsReuseTheCompiledRelaxation) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  SdpIkProblem::Options options = DeterministicOptions();
  options.warm_start = false;
  SdpIkProblem reused(&skeleton, options);
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    Pose truth;
    const Observations observations =
        Synthetic(skeleton, seed, ObservedSet::kAll, 0.0, &truth);
    SdpIkProblem fresh(&skeleton, options);
    SdpIkProblem::Summary a, b;
    Pose pa, pb;
    ASSERT_TRUE(reused.Solve(observations, &pa, &a));
    ASSERT_TRUE(fresh.Solve(observations, &pb, &b));
    EXPECT_EQ(a.sdp_summary.compiled_from_cache, seed > 1);
    EXPECT_FALSE(b.sdp_summary.compiled_from_cache);
    EXPECT_EQ(a.objective_f_mm2, b.objective_f_mm2) << "seed " << seed;
    EXPECT_EQ(a.sdp_lower_bound_mm2, b.sdp_lower_bound_mm2);
    EXPECT_EQ(a.sdp_summary.inner_iterations, b.sdp_summary.inner_iterations);
    EXPECT_EQ(pa.angles, pb.angles);
  }
  // Only the first five joints observed: the tie-break fixes the DOFs of
  // the other fingers, so the relaxation is built and compiled anew.
  Pose truth;
  Observations few = Synthetic(skeleton, 4, ObservedSet::kAll, 0.0, &truth);
  few.joints.resize(5);
  SdpIkProblem::Summary summary;
  Pose pose;
  ASSERT_TRUE(reused.Solve(few, &pose, &summary));
  EXPECT_GT(summary.num_fixed_dofs, 0);
  EXPECT_FALSE(summary.sdp_summary.compiled_from_cache);
  EXPECT_EQ(summary.status, SdpIkProblem::Status::kCertifiedGlobalOptimum);
}

TEST(SdpIkProblem, AddToProblemLetsUsersAddTheirOwnResiduals) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  Pose truth;
  const Observations observations =
      Synthetic(skeleton, 5, ObservedSet::kAll, 0.0, &truth);
  SdpIkProblem sdp_ik(&skeleton);
  SdpIkProblem::Summary summary;
  Pose pose;
  ceres::Problem problem;
  IkProblemBlocks blocks;
  ASSERT_TRUE(sdp_ik.AddToProblem(observations, &pose, &problem, &summary, true,
                                  &blocks));
  EXPECT_EQ(blocks.position_residuals.size(), observations.joints.size());
  const int mcp = skeleton.FindJoint("index_mcp");
  ASSERT_GE(mcp, 0);
  double* angles = sdp_ik.JointAngles(mcp, &pose);
  ASSERT_NE(angles, nullptr);
  EXPECT_EQ(sdp_ik.JointAngles(skeleton.FindJoint("index_tip"), &pose),
            nullptr);
  const double target = truth.angles[skeleton.first_dof(mcp) + 1] + 0.2;
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<AnglePrior, 1, 2>(new AnglePrior(target)),
      nullptr, angles);
  ceres::Solver::Options options;
  ceres::Solver::Summary solver_summary;
  ceres::Solve(options, &problem, &solver_summary);
  // The strong prior wins over the observations for this DOF.
  EXPECT_NEAR(angles[1], target, 0.02);
}

// AddToProblem's problem keeps the limits as constraints: a user's prior
// pulling an angle past its limit stops at the limit (on main the problem had
// only the penalty and the angle ended outside).
TEST(SdpIkProblem, AddToProblemBoundsTheAnglesToTheirLimits) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  Pose truth;
  const Observations observations =
      Synthetic(skeleton, 5, ObservedSet::kAll, 0.0, &truth);
  SdpIkProblem sdp_ik(&skeleton);
  SdpIkProblem::Summary summary;
  Pose pose;
  ceres::Problem problem;
  ASSERT_TRUE(sdp_ik.AddToProblem(observations, &pose, &problem, &summary));
  const int mcp = skeleton.FindJoint("index_mcp");
  double* angles = sdp_ik.JointAngles(mcp, &pose);
  const DofInfo& flexion = skeleton.dof(skeleton.first_dof(mcp) + 1);
  EXPECT_EQ(problem.GetParameterLowerBound(angles, 1), flexion.lower);
  EXPECT_EQ(problem.GetParameterUpperBound(angles, 1), flexion.upper);
  // A prior 0.5 rad beyond the upper limit, strong enough to win.
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AnglePrior, 1, 2>(
                               new AnglePrior(flexion.upper + 0.5)),
                           nullptr, angles);
  ceres::Solver::Options options;
  ceres::Solver::Summary solver_summary;
  ceres::Solve(options, &problem, &solver_summary);
  EXPECT_LE(angles[1], flexion.upper);
  EXPECT_NEAR(angles[1], flexion.upper, 1e-6);
  EXPECT_EQ(MaxLimitViolation(skeleton, pose), 0.0);
}

TEST(SdpIkProblem, InvalidInputFailsWithAReason) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  SdpIkProblem sdp_ik(&skeleton);
  SdpIkProblem::Summary summary;
  Pose pose = Pose::Zero(skeleton);
  Observations empty;
  EXPECT_FALSE(sdp_ik.Solve(empty, &pose, &summary));
  EXPECT_EQ(summary.status, SdpIkProblem::Status::kFailure);
  EXPECT_NE(summary.message.find("empty"), std::string::npos)
      << summary.message;
  Observations one;
  one.joints = {{0, Eigen::Vector3d::Zero(), 1.0}};
  // Each invalid option is named in the message.
  const std::vector<
      std::pair<std::string, std::function<void(SdpIkProblem::Options*)>>>
      invalid = {
          {"max_refinement_iterations",
           [](SdpIkProblem::Options* o) { o->max_refinement_iterations = 0; }},
          {"early_stop_candidates",
           [](SdpIkProblem::Options* o) { o->early_stop_candidates = 0; }},
          {"fallback_patience",
           [](SdpIkProblem::Options* o) { o->fallback_patience = 0; }},
          {"early_stop_redraw_relative",
           [](SdpIkProblem::Options* o) {
             o->early_stop_redraw_relative = std::nan("");
           }},
          {"early_stop_iterations",
           [](SdpIkProblem::Options* o) {
             o->early_stop_iterations = {16, 4};
           }},
          // An infinite tolerance would certify every pose.
          {"gap_tolerance_relative",
           [](SdpIkProblem::Options* o) {
             o->gap_tolerance_relative =
                 std::numeric_limits<double>::infinity();
           }},
          {"fallback_random_starts",
           [](SdpIkProblem::Options* o) { o->fallback_random_starts = -1; }},
          {"fallback_perturbation_rad",
           [](SdpIkProblem::Options* o) {
             o->fallback_perturbation_rad = std::nan("");
           }},
      };
  for (const auto& [name, make_invalid] : invalid) {
    SdpIkProblem::Options options;
    make_invalid(&options);
    SdpIkProblem problem(&skeleton, options);
    EXPECT_FALSE(problem.Solve(one, &pose, &summary)) << name;
    EXPECT_NE(summary.message.find(name), std::string::npos) << summary.message;
  }
}

}  // namespace
}  // namespace ceres_ik
