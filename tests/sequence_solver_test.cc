#include "ceres_ik/sequence_solver.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/io/asf_amc.h"
#include "ceres_ik/io/limits_file.h"
#include "ceres_ik/io/sequence_output.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/test_data.h"

namespace ceres_ik {
namespace {

// Exact observations are fitted to round-off by the LM refinement; SDP-IK's
// and tracking's converged costs are ~1e-7 mm, so 1e-4 mm has a margin.
constexpr double kExactMm = 1e-4;
// Recovered joints of an exact, all-observed fit: the same margin.
constexpr double kRecoveredMm = 1e-3;

std::vector<Pose> SmoothMotion(const Skeleton& skeleton, int num_keys,
                               int frames_per_key, uint64_t seed) {
  Random random(seed);
  return SmoothRandomMotion(skeleton, RandomPoseOptions(), num_keys,
                            frames_per_key, &random);
}

std::vector<Pose> Poses(const std::vector<SequenceSolver::FrameReport>& r) {
  std::vector<Pose> poses;
  for (const SequenceSolver::FrameReport& f : r) poses.push_back(f.pose);
  return poses;
}

// tau against its definition: the floor while the recent median is within
// it (exact data, also when the costs drift up slowly), the factor times the
// median above it (noise).
TEST(SequenceSolver, ReseedThresholdIsTheFloorWhileTheMedianIsExact) {
  SequenceSolver::Options options;  // Floor 0.1 mm, factor 3.
  EXPECT_EQ(SequenceSolver::ReseedThreshold(options, {}), 0.1);
  // A slow drift: median 0.06 mm. The floor, not 3 * 0.06 = 0.18 mm.
  EXPECT_EQ(SequenceSolver::ReseedThreshold(options, {0.02, 0.06, 0.09}), 0.1);
  EXPECT_EQ(SequenceSolver::ReseedThreshold(options, {1e-10, 0.1, 0.1}), 0.1);
  // Noisy costs: median 2 mm, tau = 6 mm.
  EXPECT_DOUBLE_EQ(SequenceSolver::ReseedThreshold(options, {1.0, 2.0, 9.0}),
                   6.0);
}

TEST(SequenceSolver, OptionsValidation) {
  SequenceSolver::Options options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error)) << error;
  // Tracking keeps the limits as constraints by default (on main: false).
  EXPECT_TRUE(options.local.hard_limits);
  options.num_threads = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("num_threads"), std::string::npos);
  options = SequenceSolver::Options();
  options.reseed_median_factor = 0.5;
  EXPECT_FALSE(options.IsValid(&error));
  options = SequenceSolver::Options();
  options.chunk_size = -1;
  EXPECT_FALSE(options.IsValid(&error));
  options = SequenceSolver::Options();
  options.local.max_iterations = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error.rfind("local: ", 0), 0u) << error;

  // Invalid options: nothing solved, the message says why.
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  std::vector<SequenceSolver::FrameReport> frames;
  SequenceSolver::Summary summary;
  options.local.max_iterations = 0;
  SequenceSolver::Solve(options, skeleton,
                        std::vector<Observations>(1, Observations()), &frames,
                        &summary);
  EXPECT_TRUE(frames.empty());
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_NE(summary.message.find("invalid options"), std::string::npos);
}

TEST(SequenceSolver, EnumStrings) {
  for (SequenceMethod m : {SequenceMethod::kSdpIk, SequenceMethod::kTracking,
                           SequenceMethod::kReseeded}) {
    SequenceMethod back;
    ASSERT_TRUE(SequenceMethodFromString(SequenceMethodToString(m), &back));
    EXPECT_EQ(back, m);
  }
  for (FrameStatus s : {FrameStatus::kCertified, FrameStatus::kNotCertified,
                        FrameStatus::kWarmStarted, FrameStatus::kFailure}) {
    FrameStatus back;
    ASSERT_TRUE(FrameStatusFromString(FrameStatusToString(s), &back));
    EXPECT_EQ(back, s);
  }
  SequenceMethod m;
  EXPECT_FALSE(SequenceMethodFromString("sdp", &m));
}

TEST(ObservationsFromMotion, ExactIsForwardKinematicsAndNoiseIsBounded) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const std::vector<Pose> motion = SmoothMotion(skeleton, 2, 5, 7);
  const std::vector<int> all =
      SelectObservedJoints(skeleton, ObservedSet::kAll);
  const std::vector<Observations> exact =
      ObservationsFromMotion(skeleton, motion, all, 0.0, 1);
  ASSERT_EQ(exact.size(), motion.size());
  for (size_t f = 0; f < motion.size(); ++f) {
    const std::vector<Eigen::Vector3d> x = JointPositions(skeleton, motion[f]);
    ASSERT_EQ(exact[f].joints.size(), all.size());
    for (const JointObservation& o : exact[f].joints) {
      EXPECT_EQ((o.position - x[o.joint]).norm(), 0.0);
    }
  }
  constexpr double kNoiseMm = 5.0;
  const std::vector<Observations> noisy =
      ObservationsFromMotion(skeleton, motion, all, kNoiseMm, 1);
  const std::vector<Observations> again =
      ObservationsFromMotion(skeleton, motion, all, kNoiseMm, 1);
  double largest = 0.0;
  for (size_t f = 0; f < motion.size(); ++f) {
    for (size_t k = 0; k < noisy[f].joints.size(); ++k) {
      const double d =
          (noisy[f].joints[k].position - exact[f].joints[k].position).norm();
      EXPECT_LE(d, kNoiseMm + 1e-12);
      largest = std::max(largest, d);
      EXPECT_EQ(noisy[f].joints[k].position, again[f].joints[k].position);
    }
  }
  EXPECT_GT(largest, 0.5 * kNoiseMm);  // The noise is there.

  // CompareJointPositions: zero against itself; a known shift.
  EXPECT_EQ(CompareJointPositions(skeleton, motion, motion).max_mm, 0.0);
  std::vector<Pose> shifted = motion;
  for (Pose& p : shifted) p.world_t_root.x() += 2.0;
  const JointErrorReport shift =
      CompareJointPositions(skeleton, shifted, motion);
  EXPECT_NEAR(shift.mean_mm, 2.0, 1e-12);
  EXPECT_NEAR(shift.max_mm, 2.0, 1e-12);
  EXPECT_EQ(shift.frame_mean_mm.size(), motion.size());
  const JointErrorReport observed =
      CompareToObservations(skeleton, shifted, exact);
  EXPECT_NEAR(observed.mean_mm, 2.0, 1e-12);
}

// A smooth hand motion, every joint observed, no noise: SDP-IK on frame 0,
// then every frame tracked exactly, recovering the recorded joints.
TEST(SequenceSolver, TracksSmoothHandMotionExactly) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const std::vector<Pose> motion = SmoothMotion(skeleton, 4, 15, 11);
  const std::vector<Observations> observations = ObservationsFromMotion(
      skeleton, motion, SelectObservedJoints(skeleton, ObservedSet::kAll), 0.0,
      1);
  SequenceSolver::Options options;
  options.chunk_size = 0;
  std::vector<SequenceSolver::FrameReport> frames;
  SequenceSolver::Summary summary;
  int progress_calls = 0;
  int last_done = 0;
  SequenceSolver::Solve(options, skeleton, observations, &frames, &summary,
                        [&](const SequenceSolver::Progress& p) {
                          ++progress_calls;
                          EXPECT_EQ(p.num_frames,
                                    static_cast<int>(motion.size()));
                          EXPECT_EQ(p.frames_done, last_done + 1);
                          last_done = p.frames_done;
                        });
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  ASSERT_EQ(frames.size(), motion.size());
  EXPECT_EQ(progress_calls, static_cast<int>(motion.size()));
  EXPECT_EQ(frames[0].method, SequenceMethod::kSdpIk);
  EXPECT_EQ(summary.num_sdp_ik, 1);
  EXPECT_EQ(summary.num_chunks, 1);
  EXPECT_EQ(summary.num_sdp_ik + summary.num_tracking + summary.num_reseeded,
            summary.num_frames);
  for (const SequenceSolver::FrameReport& f : frames) {
    EXPECT_LE(f.cost_mm, kExactMm) << "frame " << f.frame;
    EXPECT_NEAR(f.cost_mm, Cost15(skeleton, observations[f.frame], f.pose),
                1e-12);
    // The motion is within the limits, so the exact fit is too.
    EXPECT_LE(MaxLimitViolation(skeleton, f.pose), 1e-9);
    if (f.frame > 0) {
      EXPECT_EQ(f.method, SequenceMethod::kTracking) << "frame " << f.frame;
      EXPECT_EQ(f.status, FrameStatus::kWarmStarted);
    }
  }
  EXPECT_EQ(summary.num_exact, summary.num_frames);
  EXPECT_DOUBLE_EQ(summary.fraction_exact, 1.0);
  EXPECT_LE(summary.cost_max_mm, kExactMm);
  EXPECT_LE(summary.cost_median_mm, summary.cost_p90_mm);
  EXPECT_LE(summary.cost_p90_mm, summary.cost_p99_mm);
  EXPECT_LE(summary.cost_p99_mm, summary.cost_max_mm);
  EXPECT_GT(summary.frames_per_second, 0.0);
  const JointErrorReport errors =
      CompareJointPositions(skeleton, Poses(frames), motion);
  EXPECT_LE(errors.max_mm, kRecoveredMm);
  EXPECT_FALSE(summary.BriefReport().empty());
  EXPECT_NE(summary.FullReport().find("exact fits"), std::string::npos);
}

// Observations of a motion pushed 0.6 rad past the limits of every DOF of
// one finger: tracking with the default options keeps every frame inside the
// limits (on main the eq. (16) penalty left the tracked frames outside), the
// penalty (local.hard_limits = false) does not.
TEST(SequenceSolver, TrackedFramesStayInsideTheLimitsByDefault) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  std::vector<Pose> motion = SmoothMotion(skeleton, 2, 10, 13);
  const int index_pip = skeleton.FindJoint("index_pip");
  ASSERT_GE(index_pip, 0);
  for (Pose& pose : motion) {
    for (int d = 0; d < skeleton.num_dofs(); ++d) {
      if (skeleton.dof(d).joint == index_pip) {
        pose.angles[d] = skeleton.dof(d).upper + 0.6;
      }
    }
  }
  const std::vector<Observations> observations = ObservationsFromMotion(
      skeleton, motion, SelectObservedJoints(skeleton, ObservedSet::kAll), 0.0,
      1);
  for (bool hard : {true, false}) {
    SequenceSolver::Options options;
    options.chunk_size = 0;
    options.local.hard_limits = hard;
    std::vector<SequenceSolver::FrameReport> frames;
    SequenceSolver::Summary summary;
    SequenceSolver::Solve(options, skeleton, observations, &frames, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
    double worst = 0.0;
    for (const SequenceSolver::FrameReport& f : frames) {
      worst = std::max(worst, MaxLimitViolation(skeleton, f.pose));
      EXPECT_NEAR(f.max_error_mm,
                  MaxJointError(skeleton, observations[f.frame], f.pose), 0.0);
    }
    if (hard) {
      EXPECT_LE(worst, 1e-9);
    } else {
      EXPECT_GT(worst, 1e-3);  // What the penalty trades for the fit.
    }
  }
}

// The same options give the same poses, bit for bit, on 1 and 2 threads;
// every chunk starts with SDP-IK.
TEST(SequenceSolver, DeterministicAcrossThreadCounts) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const std::vector<Pose> motion = SmoothMotion(skeleton, 3, 8, 5);
  const std::vector<Observations> observations = ObservationsFromMotion(
      skeleton, motion, SelectObservedJoints(skeleton, ObservedSet::kAll), 1.0,
      3);
  SequenceSolver::Options options;
  options.chunk_size = 6;  // 16 frames: chunks of 6, 6, 4.
  // Determinism holds for solves limited by iterations, not by wall-clock
  // time: lift SDP-IK's 1 s time limit and cap its iterations instead.
  options.sdp.sdp.max_time_seconds = 1e3;
  options.sdp.sdp.max_iterations = 500;
  std::vector<SequenceSolver::FrameReport> one, two;
  SequenceSolver::Summary summary_one, summary_two;
  SequenceSolver::Solve(options, skeleton, observations, &one, &summary_one);
  options.num_threads = 2;
  SequenceSolver::Solve(options, skeleton, observations, &two, &summary_two);
  ASSERT_TRUE(summary_one.IsSolutionUsable());
  ASSERT_TRUE(summary_two.IsSolutionUsable());
  EXPECT_EQ(summary_one.num_chunks, 3);
  std::printf("%s\n", summary_two.BriefReport().c_str());
  EXPECT_EQ(summary_two.num_threads, 2);
  ASSERT_EQ(one.size(), two.size());
  for (size_t f = 0; f < one.size(); ++f) {
    EXPECT_EQ(one[f].pose.angles, two[f].pose.angles) << "frame " << f;
    EXPECT_EQ(one[f].pose.world_t_root, two[f].pose.world_t_root);
    EXPECT_EQ(one[f].pose.world_R_root.coeffs(),
              two[f].pose.world_R_root.coeffs());
    EXPECT_EQ(one[f].cost_mm, two[f].cost_mm);
    EXPECT_EQ(one[f].method, two[f].method);
    EXPECT_EQ(one[f].chunk, static_cast<int>(f) / 6);
    if (f % 6 == 0) EXPECT_EQ(one[f].method, SequenceMethod::kSdpIk);
  }
}

// Unrelated poses in a row (a "jump" at every frame): the warm start is
// poor, the threshold triggers SDP-IK, every frame ends exact and a reseed
// never makes a frame worse than its tracking solve.
TEST(SequenceSolver, ReseedsWhenTheWarmStartFails) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  Random random(21);
  std::vector<Pose> motion;
  for (int f = 0; f < 6; ++f) {
    motion.push_back(RandomPose(skeleton, RandomPoseOptions(), &random));
  }
  const std::vector<Observations> observations = ObservationsFromMotion(
      skeleton, motion, SelectObservedJoints(skeleton, ObservedSet::kAll), 0.0,
      1);
  SequenceSolver::Options options;
  // A short warm-started solve, so that it misses from an unrelated pose
  // (with 50 iterations for the penalty and 50 for the bounded polish it
  // reached every one of these exact fits).
  options.local.max_iterations = 5;
  // Exact data: every frame that is not an exact fit is re-solved.
  options.reseed_absolute_mm = kExactMm;
  std::vector<SequenceSolver::FrameReport> frames;
  SequenceSolver::Summary summary;
  SequenceSolver::Solve(options, skeleton, observations, &frames, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable());
  EXPECT_GE(summary.num_reseeded, 1) << summary.FullReport();
  for (const SequenceSolver::FrameReport& f : frames) {
    EXPECT_LE(f.cost_mm, kExactMm) << "frame " << f.frame;
    if (f.method == SequenceMethod::kTracking) {
      EXPECT_LE(f.tracking_cost_mm, f.reseed_threshold_mm);
    }
    if (f.method == SequenceMethod::kReseeded) {
      EXPECT_GT(f.tracking_cost_mm, f.reseed_threshold_mm);
      EXPECT_LE(f.cost_mm, f.tracking_cost_mm);
      EXPECT_GE(f.reseed_threshold_mm, options.reseed_absolute_mm);
    }
  }
}

TEST(SequenceSolver, SdpEveryFrameAndInvalidFrames) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const std::vector<Pose> motion = SmoothMotion(skeleton, 2, 4, 3);
  std::vector<Observations> observations = ObservationsFromMotion(
      skeleton, motion, SelectObservedJoints(skeleton, ObservedSet::kAll), 0.0,
      1);
  observations[1].joints.clear();  // Invalid: nothing observed.
  SequenceSolver::Options options;
  options.sdp_every_frame = true;
  std::vector<SequenceSolver::FrameReport> frames;
  SequenceSolver::Summary summary;
  SequenceSolver::Solve(options, skeleton, observations, &frames, &summary);
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_EQ(summary.num_failed, 1);
  EXPECT_EQ(frames[1].status, FrameStatus::kFailure);
  EXPECT_NE(frames[1].message.find("invalid observations"), std::string::npos);
  EXPECT_TRUE(frames[1].pose.IsValidFor(skeleton));
  EXPECT_EQ(summary.num_sdp_ik, 3);
  for (int f : {0, 2, 3}) {
    EXPECT_EQ(frames[f].method, SequenceMethod::kSdpIk);
    EXPECT_LE(frames[f].cost_mm, kExactMm);
    EXPECT_GE(frames[f].gap_mm2, -1.0);
  }

  // Tracking mode: the frame after an invalid one restarts with SDP-IK.
  options.sdp_every_frame = false;
  SequenceSolver::Solve(options, skeleton, observations, &frames, &summary);
  EXPECT_EQ(frames[0].method, SequenceMethod::kSdpIk);
  EXPECT_EQ(frames[2].method, SequenceMethod::kSdpIk);
  EXPECT_EQ(frames[3].method, SequenceMethod::kTracking);
}

}  // namespace
}  // namespace ceres_ik

namespace ceres_ik {
namespace {

// Issue 5, "Done when" (CMU, clamped into the limits): every frame's
// recorded positions recovered with cost <= 0.1 mm in >= 99% of frames.
// All joints observed, SDP-IK-seeded tracking reaches it (only the SDP-IK
// frame, time-limited to 1 s for now, may miss). With only the root and the
// end effectors observed, tracking alone stalls in local minima of 0.1-0.7
// mm on 18-22% of Charleston's frames; reseeds by SDP-IK recover some
// (measured 88-100% depending on how far the time-limited SDP-IK got), so
// the test holds the tracking floor, 75% (docs/sequences.md).
constexpr double kCmuExactFitMm = 0.1;

void TrackCmu(const std::string& asf_name, const std::string& amc_name) {
  const std::string dir = std::string(CERES_IK_SHARED_DIR) + "/data/cmu/";
  AsfSkeleton asf;
  AmcMotion motion;
  std::string error;
  if (!LoadAsf(dir + asf_name, AsfImportOptions(), &asf, &error)) {
    GTEST_SKIP() << dir + asf_name
                 << " not readable (shared data absent?): " << error;
  }
  ASSERT_TRUE(LoadAmc(dir + amc_name, asf, &motion, &error)) << error;
  const Skeleton& skeleton = asf.skeleton;
  LimitClampReport clamp;
  ClampPosesToLimits(skeleton, &motion.poses, &clamp);
  std::printf("%s + %s: %zu frames, %d of %d values clamped\n",
              asf_name.c_str(), amc_name.c_str(), motion.poses.size(),
              clamp.num_clamped, clamp.num_values);
  for (ObservedSet set : {ObservedSet::kAll, ObservedSet::kEnd}) {
    const std::vector<Observations> observations = ObservationsFromMotion(
        skeleton, motion.poses, SelectObservedJoints(skeleton, set), 0.0, 0);
    SequenceSolver::Options options;
    options.chunk_size = 0;
    options.exact_fit_tolerance_mm = kCmuExactFitMm;
    std::vector<SequenceSolver::FrameReport> frames;
    SequenceSolver::Summary summary;
    SequenceSolver::Solve(options, skeleton, observations, &frames, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
    const JointErrorReport errors =
        CompareJointPositions(skeleton, Poses(frames), motion.poses);
    std::printf(
        "  observe=%s: %s\n    %.1f tracked frames/s; recovered "
        "joints vs recorded: mean %.3g mm, median frame %.3g mm\n",
        ObservedSetToString(set), summary.BriefReport().c_str(),
        summary.tracking_frames_per_second, errors.mean_mm,
        errors.median_frame_mean_mm);
    if (set == ObservedSet::kAll) {
      EXPECT_GE(summary.fraction_exact, 0.99) << summary.FullReport();
      // All joints observed and fitted exactly: the recorded pose's joints.
      EXPECT_LT(errors.median_frame_mean_mm, 1e-3);
    } else {
      EXPECT_GE(summary.fraction_exact, 0.75) << summary.FullReport();
    }
  }
}

TEST(SequenceSolverCmu, Subject12Walk) { TrackCmu("12.asf", "02_01.amc"); }
TEST(SequenceSolverCmu, Charleston) {
  TrackCmu("charleston.asf", "charleston1.amc");
}

}  // namespace
}  // namespace ceres_ik

namespace ceres_ik {
namespace {

int CountFields(const std::string& line) {
  return 1 + static_cast<int>(std::count(line.begin(), line.end(), ','));
}

TEST(SequenceOutput, CsvAndJsonHaveOneEntryPerFrame) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  std::vector<SequenceSolver::FrameReport> frames(3);
  Random random(4);
  for (int f = 0; f < 3; ++f) {
    frames[f].frame = f;
    frames[f].pose = RandomPose(skeleton, RandomPoseOptions(), &random);
    frames[f].cost_mm = 0.5 * f;
    frames[f].status = FrameStatus::kWarmStarted;
    frames[f].method = SequenceMethod::kTracking;
    frames[f].method_used = SequenceMethod::kTracking;
  }
  SequenceOutputOptions options;
  options.frame_numbers = {10, 12, 14};
  const std::string csv = SequenceToCsv(skeleton, frames, options);
  std::istringstream lines(csv);
  std::string header, row;
  ASSERT_TRUE(std::getline(lines, header));
  const int expected = 13 + skeleton.num_dofs() + 3 * skeleton.num_joints();
  EXPECT_EQ(CountFields(header), expected);
  EXPECT_EQ(header.rfind("frame,status,method,method_used,cost_mm", 0), 0u);
  EXPECT_NE(header.find(skeleton.DofName(0) + "_deg"), std::string::npos);
  int num_rows = 0;
  while (std::getline(lines, row)) {
    EXPECT_EQ(CountFields(row), expected);
    EXPECT_EQ(row.rfind(std::to_string(10 + 2 * num_rows) + ",warm_started,"
                                                            "tracking",
                        0),
              0u)
        << row;
    // The first angle reads back to the same double (17 digits).
    std::vector<std::string> fields;
    std::istringstream cells(row);
    std::string cell;
    while (std::getline(cells, cell, ',')) fields.push_back(cell);
    EXPECT_EQ(std::stod(fields[13]),
              frames[num_rows].pose.angles[0] * 180.0 / M_PI);
    ++num_rows;
  }
  EXPECT_EQ(num_rows, 3);
  options.positions = false;
  EXPECT_EQ(
      CountFields(
          SequenceToCsv(skeleton, frames, options)
              .substr(0, SequenceToCsv(skeleton, frames, options).find('\n'))),
      13 + skeleton.num_dofs());

  const std::string json = SequenceToJson(skeleton, frames, options);
  EXPECT_NE(json.find("\"format\": \"ceres_ik/sequence\""), std::string::npos);
  EXPECT_NE(json.find("\"frames\": ["), std::string::npos);
  EXPECT_NE(json.find("\"frame\": 14"), std::string::npos);
  EXPECT_NE(json.find("\"angles_deg\""), std::string::npos);
  std::string error;
  EXPECT_FALSE(WriteSequenceCsv(skeleton, frames, options,
                                "/nonexistent_dir/x.csv", &error));
  EXPECT_NE(error.find("/nonexistent_dir/x.csv"), std::string::npos);
}

}  // namespace
}  // namespace ceres_ik
