#include "ceres_ik/bone_calibration.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/residuals.h"
#include "ceres_ik/sequence_solver.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/gradient_check.h"
#include "tests/test_data.h"

namespace ceres_ik {
namespace {

// Noise-free recovery of the scale factors (issue brief: ~1e-3). The prior
// biases a scale by ~prior_weight |s - 1| / (F L^2): with the default weight
// 1 mm^2, F = 20 frames and the shortest bone L = 17.6 mm, ~1.5e-5.
constexpr double kScaleTolerance = 1e-3;
// The project's exact-fit threshold for the hand (cost (15), mm).
constexpr double kExactFitMm = 0.01;

// Seeded per-joint factors in [0.9, 1.1] (the root's unused).
std::vector<double> RandomScales(const Skeleton& skeleton, uint64_t seed) {
  Random random(seed);
  std::vector<double> scales(skeleton.num_joints(), 1.0);
  for (int j = 1; j < skeleton.num_joints(); ++j) {
    scales[j] = random.Uniform(0.9, 1.1);
  }
  return scales;
}

// A motion of `n` poses drifting smoothly from one random pose to another.
std::vector<Pose> Motion(const Skeleton& skeleton, int n, uint64_t seed) {
  Random random(seed);
  const Pose a = RandomPose(skeleton, RandomPoseOptions(), &random);
  const Pose b = RandomPose(skeleton, RandomPoseOptions(), &random);
  std::vector<Pose> motion;
  for (int i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / (n - 1);
    Pose p = a;
    for (int d = 0; d < skeleton.num_dofs(); ++d) {
      p.angles[d] = (1 - t) * a.angles[d] + t * b.angles[d];
    }
    p.world_t_root = (1 - t) * a.world_t_root + t * b.world_t_root;
    p.world_R_root = a.world_R_root.slerp(t, b.world_R_root);
    motion.push_back(p);
  }
  return motion;
}

TEST(ScaleSkeletonOffsets, ScalesOnlyOffsets) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const std::vector<double> scales = RandomScales(skeleton, 1);
  Skeleton scaled;
  std::string error;
  ASSERT_TRUE(ScaleSkeletonOffsets(skeleton, scales, &scaled, &error)) << error;
  ASSERT_EQ(scaled.num_joints(), skeleton.num_joints());
  ASSERT_EQ(scaled.num_dofs(), skeleton.num_dofs());
  for (int j = 1; j < skeleton.num_joints(); ++j) {
    EXPECT_EQ(scaled.joint(j).name, skeleton.joint(j).name);
    EXPECT_TRUE(scaled.joint(j).offset.isApprox(
        scales[j] * skeleton.joint(j).offset, 1e-15));
    EXPECT_TRUE(scaled.joint(j).rest_rotation.isApprox(
        skeleton.joint(j).rest_rotation));
  }
  std::vector<double> bad = scales;
  bad[3] = 0.0;
  EXPECT_FALSE(ScaleSkeletonOffsets(skeleton, bad, &scaled, &error));
  EXPECT_NE(error.find(skeleton.joint(3).name), std::string::npos);
}

TEST(BoneCalibration, OptionsValidation) {
  BoneCalibration::Options options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error)) << error;
  options.min_scale = 1.5;
  EXPECT_FALSE(options.IsValid(&error));
  options = BoneCalibration::Options();
  options.prior_weight = -1.0;
  EXPECT_FALSE(options.IsValid(&error));
  options = BoneCalibration::Options();
  options.initialisation.num_threads = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error.rfind("initialisation: ", 0), 0u) << error;
}

// Scale indices of every joint with an offset (all but the root).
std::vector<int> AllScaled(const Skeleton& skeleton) {
  std::vector<int> index(skeleton.num_joints(), -1);
  for (int j = 1; j < skeleton.num_joints(); ++j) index[j] = j - 1;
  return index;
}

// The calibration residual's value is the FK residual of the scaled
// skeleton (independent code: JointPositionResidual on ScaleSkeletonOffsets'
// output), and its auto-diff Jacobian passes ceres::GradientChecker, at
// random, zero and at-limit angles.
TEST(BoneCalibration, ResidualMatchesScaledForwardKinematics) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const std::vector<double> scales = RandomScales(skeleton, 2);
  Skeleton scaled;
  std::string error;
  ASSERT_TRUE(ScaleSkeletonOffsets(skeleton, scales, &scaled, &error));
  const std::vector<int> index = AllScaled(skeleton);
  std::vector<double> scale_values(scales.begin() + 1, scales.end());
  Random random(3);
  std::vector<Pose> poses = {
      RandomPose(skeleton, RandomPoseOptions(), &random), Pose::Zero(skeleton),
      RandomPose(skeleton, RandomPoseOptions(), &random)};
  for (int d = 0; d < skeleton.num_dofs(); ++d) {
    poses[2].angles[d] =
        d % 2 == 0 ? skeleton.dof(d).lower : skeleton.dof(d).upper;
  }
  // Relative accuracy of GradientChecker's central differences (its default
  // step) on ~100 mm positions.
  constexpr double kGradientPrecision = 1e-6;
  for (Pose& pose : poses) {
    for (int j = 1; j < skeleton.num_joints(); ++j) {
      const Eigen::Vector3d observed = random.UnitVector() * 50.0;
      std::vector<int> scale_blocks;
      std::unique_ptr<ceres::CostFunction> cost(
          CreateCalibratedPositionResidual(&skeleton, j, index, observed, 2.0,
                                           &scale_blocks));
      std::unique_ptr<ceres::CostFunction> reference(
          JointPositionResidual::Create(&scaled, j, observed, 2.0));
      std::vector<double*> blocks =
          JointPositionResidual::ParameterBlocks(skeleton, j, &pose);
      const std::vector<double*> reference_blocks = blocks;
      // Joint j's chain: the scales of j and of its ancestors but the root.
      int expected_scales = 0;
      for (int a = j; a > 0; a = skeleton.parent(a)) ++expected_scales;
      ASSERT_EQ(static_cast<int>(scale_blocks.size()), expected_scales);
      for (int s : scale_blocks) blocks.push_back(&scale_values[s]);
      Eigen::Vector3d r, r_reference;
      ASSERT_TRUE(cost->Evaluate(blocks.data(), r.data(), nullptr));
      ASSERT_TRUE(reference->Evaluate(reference_blocks.data(),
                                      r_reference.data(), nullptr));
      EXPECT_LT((r - r_reference).norm(), 1e-9) << skeleton.joint(j).name;

      std::vector<const ceres::Manifold*> manifolds(blocks.size(), nullptr);
      ceres::EigenQuaternionManifold quaternion;
      manifolds[1] = &quaternion;
      ceres::NumericDiffOptions numeric_options;
      ceres::GradientChecker checker(cost.get(), &manifolds, numeric_options);
      ceres::GradientChecker::ProbeResults results;
      checker.Probe(blocks.data(), kGradientPrecision, &results);
      ASSERT_TRUE(results.return_value) << skeleton.joint(j).name;
      ASSERT_EQ(results.local_jacobians.size(), blocks.size());
      ExpectJacobiansMatchAtBlockScale(results, kGradientPrecision,
                                       skeleton.joint(j).name);
    }
  }
}

struct Recovery {
  std::vector<double> true_scales;
  BoneCalibration::Summary summary;
  Skeleton calibrated;
  std::vector<Pose> poses;
  std::vector<Pose> motion;
  Skeleton truth_skeleton;
};

Recovery Recover(const Skeleton& skeleton, ObservedSet set, double noise_mm,
                 double prior_weight, int num_frames) {
  Recovery r;
  r.true_scales = RandomScales(skeleton, 5);
  std::string error;
  EXPECT_TRUE(
      ScaleSkeletonOffsets(skeleton, r.true_scales, &r.truth_skeleton, &error));
  r.motion = Motion(r.truth_skeleton, num_frames, 8);
  const std::vector<Observations> observations =
      ObservationsFromMotion(r.truth_skeleton, r.motion,
                             SelectObservedJoints(skeleton, set), noise_mm, 9);
  BoneCalibration::Options options;
  options.prior_weight = prior_weight;
  options.initialisation.chunk_size = 0;
  BoneCalibration::Calibrate(options, skeleton, observations, &r.calibrated,
                             &r.poses, &r.summary);
  return r;
}

// Issue 5 item 5: a synthetic sequence of a skeleton with bones scaled by
// known factors in [0.9, 1.1], fitted with the unscaled skeleton: the
// calibration recovers the factors and the per-joint error drops to ~0.
TEST(BoneCalibration, RecoversKnownScalesNoiseFree) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const Recovery r = Recover(skeleton, ObservedSet::kAll, 0.0, 1.0, 20);
  ASSERT_TRUE(r.summary.IsSolutionUsable()) << r.summary.FullReport();
  EXPECT_TRUE(r.summary.initialised_by_sequence_solver);
  EXPECT_EQ(r.summary.num_frames, 20);
  EXPECT_EQ(r.summary.num_scales, skeleton.num_joints() - 1);
  for (const BoneCalibration::BoneScale& b : r.summary.bones) {
    EXPECT_NEAR(b.scale, r.true_scales[b.joint], kScaleTolerance) << b.name;
    EXPECT_NEAR(r.calibrated.joint(b.joint).offset.norm(),
                b.calibrated_length_mm, 1e-9);
  }
  // The error before is that of a wrong skeleton (several mm); after,
  // round-off plus the prior's bias.
  EXPECT_GT(r.summary.initial_joint_error_mean_mm, 1.0);
  EXPECT_LT(r.summary.final_joint_error_mean_mm, 0.05);
  EXPECT_LT(r.summary.final_cost_mean_mm, r.summary.initial_cost_mean_mm);
  // The recovered joints against the recorded motion of the true skeleton.
  const JointErrorReport errors =
      CompareJointPositions(r.truth_skeleton, r.poses, r.motion);
  EXPECT_LT(errors.mean_mm, 0.05);
  EXPECT_NE(r.summary.FullReport().find(skeleton.joint(1).name),
            std::string::npos);
}

// With noise the factors are still recovered to ~1e-2 over 40 frames.
TEST(BoneCalibration, RecoversScalesWithNoise) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const Recovery r = Recover(skeleton, ObservedSet::kAll, 2.0, 1.0, 40);
  ASSERT_TRUE(r.summary.IsSolutionUsable()) << r.summary.FullReport();
  double max_error = 0.0;
  for (const BoneCalibration::BoneScale& b : r.summary.bones) {
    max_error = std::max(max_error, std::abs(b.scale - r.true_scales[b.joint]));
  }
  EXPECT_LT(max_error, 0.03);
  EXPECT_LT(r.summary.final_joint_error_mean_mm,
            r.summary.initial_joint_error_mean_mm);
}

// The prior: a huge weight pins every scale at 1 (the calibrated skeleton is
// the input one); a weak one lets the data recover the truth, a strong one
// biases it; unobservable scales stay at 1.
TEST(BoneCalibration, PriorWeightBehaviour) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  const Recovery pinned = Recover(skeleton, ObservedSet::kAll, 0.0, 1e12, 8);
  ASSERT_TRUE(pinned.summary.IsSolutionUsable());
  for (const BoneCalibration::BoneScale& b : pinned.summary.bones) {
    EXPECT_NEAR(b.scale, 1.0, 1e-4) << b.name;
  }
  EXPECT_NEAR(pinned.summary.final_cost_mean_mm,
              pinned.summary.initial_cost_mean_mm,
              0.05 * pinned.summary.initial_cost_mean_mm);

  // Weak and strong prior, all observed: deviation from the truth grows
  // with the weight.
  const Recovery weak = Recover(skeleton, ObservedSet::kAll, 0.0, 1.0, 8);
  const Recovery medium = Recover(skeleton, ObservedSet::kAll, 0.0, 1e6, 8);
  double weak_error = 0.0, medium_error = 0.0;
  for (size_t k = 0; k < weak.summary.bones.size(); ++k) {
    const int j = weak.summary.bones[k].joint;
    weak_error = std::max(weak_error, std::abs(weak.summary.bones[k].scale -
                                               weak.true_scales[j]));
    medium_error = std::max(
        medium_error,
        std::abs(medium.summary.bones[k].scale - medium.true_scales[j]));
  }
  EXPECT_LT(weak_error, kScaleTolerance);
  EXPECT_GT(medium_error, weak_error);

  // Root and fingertips only: the unscaled hand already fits them exactly
  // (its angles absorb the bone lengths), so the data says nothing about the
  // scales and the prior keeps them at 1 while the fit stays exact.
  const Recovery end = Recover(skeleton, ObservedSet::kEnd, 0.0, 1.0, 20);
  ASSERT_TRUE(end.summary.IsSolutionUsable());
  // Exact at the project's threshold: the initial poses come from SDP-IK,
  // whose SDP stage stops at a wall-clock limit on this machine, so the
  // last digits of the initial fit vary from run to run.
  ASSERT_LT(end.summary.initial_cost_mean_mm, kExactFitMm);
  EXPECT_LT(end.summary.final_cost_mean_mm, kExactFitMm);
  for (const BoneCalibration::BoneScale& b : end.summary.bones) {
    EXPECT_NEAR(b.scale, 1.0, 1e-3) << b.name;
  }
}

TEST(BoneCalibration, InvalidInput) {
  const Skeleton skeleton = LoadProjectSkeleton("hand.json");
  BoneCalibration::Options options;
  Skeleton calibrated;
  std::vector<Pose> poses;
  BoneCalibration::Summary summary;
  BoneCalibration::Calibrate(options, skeleton, {}, &calibrated, &poses,
                             &summary);
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_EQ(summary.message, "no frames");
  BoneCalibration::Calibrate(options, skeleton, {Observations()}, &calibrated,
                             &poses, &summary);
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_NE(summary.message.find("frame 0"), std::string::npos);
}

}  // namespace
}  // namespace ceres_ik

namespace ceres_ik {
namespace {

// STB hand keypoints (shared data, README there): 21 joints per line, order
// root; thumb, index, middle, ring, little from the MCP outwards. The root
// is the wrist, not the palm centre: in the palm frame (x radial, y to the
// middle MCP, z palmar) the index..little MCPs sit 70-76 mm distal of it,
// like data/hand.json's wrist (84 mm), where a palm centre would be ~35 mm
// away; and the fingers curl toward +z, so it is a right hand as
// data/hand.json is (measured over the first sequence, docs/sequences.md).
constexpr const char* kStbJoints[21] = {
    "wrist",      "thumb_mcp",  "thumb_pip",  "thumb_dip",  "thumb_tip",
    "index_mcp",  "index_pip",  "index_dip",  "index_tip",  "middle_mcp",
    "middle_pip", "middle_dip", "middle_tip", "ring_mcp",   "ring_pip",
    "ring_dip",   "ring_tip",   "little_mcp", "little_pip", "little_dip",
    "little_tip"};
constexpr int kStbFirstSequenceFrames = 1500;

// False (with the reason) if the shared file is absent.
bool LoadStbFirstSequence(const Skeleton& hand,
                          std::vector<Observations>* frames,
                          std::string* reason) {
  const std::string path = std::string(CERES_IK_SHARED_DIR) +
                           "/data/hand_stb/stb_test_joints_mm.txt";
  std::ifstream file(path);
  if (!file) {
    *reason = path + " not found (shared data absent)";
    return false;
  }
  std::vector<int> joints;
  for (const char* name : kStbJoints) {
    joints.push_back(hand.FindJoint(name));
    EXPECT_GE(joints.back(), 0) << name;
  }
  std::string line;
  while (std::getline(file, line) &&
         static_cast<int>(frames->size()) < kStbFirstSequenceFrames) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream numbers(line);
    Observations observations;
    for (int k = 0; k < 21; ++k) {
      JointObservation o;
      o.joint = joints[k];
      numbers >> o.position.x() >> o.position.y() >> o.position.z();
      observations.joints.push_back(o);
    }
    EXPECT_FALSE(numbers.fail()) << "frame " << frames->size();
    frames->push_back(observations);
  }
  EXPECT_EQ(static_cast<int>(frames->size()), kStbFirstSequenceFrames);
  return true;
}

// Issue 5, "Done when": the hand skeleton fitted to the first STB sequence
// with and without bone calibration; calibration must reduce the mean
// per-joint error (the numbers go to docs/sequences.md).
TEST(BoneCalibrationStb, CalibrationReducesThePerJointError) {
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  std::vector<Observations> frames;
  std::string reason;
  if (!LoadStbFirstSequence(hand, &frames, &reason)) {
    GTEST_SKIP() << reason;
  }
  SequenceSolver::Options options;
  options.chunk_size = 0;
  std::vector<SequenceSolver::FrameReport> reports;
  SequenceSolver::Summary tracking;
  SequenceSolver::Solve(options, hand, frames, &reports, &tracking);
  ASSERT_TRUE(tracking.IsSolutionUsable()) << tracking.FullReport();
  std::vector<Pose> poses;
  for (const SequenceSolver::FrameReport& r : reports) poses.push_back(r.pose);
  const JointErrorReport before = CompareToObservations(hand, poses, frames);

  BoneCalibration::Options calibration_options;
  Skeleton calibrated;
  BoneCalibration::Summary calibration;
  BoneCalibration::Calibrate(calibration_options, hand, frames, &calibrated,
                             &poses, &calibration);
  ASSERT_TRUE(calibration.IsSolutionUsable()) << calibration.FullReport();
  const JointErrorReport after =
      CompareToObservations(calibrated, poses, frames);

  // The calibrated skeleton also tracks the sequence by itself.
  SequenceSolver::Summary retracking;
  SequenceSolver::Solve(options, calibrated, frames, &reports, &retracking);
  ASSERT_TRUE(retracking.IsSolutionUsable());
  std::vector<Pose> retracked;
  for (const SequenceSolver::FrameReport& r : reports) {
    retracked.push_back(r.pose);
  }
  const JointErrorReport tracked_after =
      CompareToObservations(calibrated, retracked, frames);

  std::printf("STB first sequence, %d frames, 21 joints observed\n",
              static_cast<int>(frames.size()));
  std::printf("  data/hand.json:   %s\n", tracking.BriefReport().c_str());
  std::printf("  tracking: %.1f tracked frames/s, median %.3f ms/frame\n",
              tracking.tracking_frames_per_second,
              tracking.tracking_time_median_ms);
  std::printf(
      "  mean per-joint error: uncalibrated %.3f mm (max %.3f), "
      "calibrated %.3f mm (max %.3f), calibrated re-tracked %.3f mm\n",
      before.mean_mm, before.max_mm, after.mean_mm, after.max_mm,
      tracked_after.mean_mm);
  std::printf("  calibrated re-tracking: %s\n",
              retracking.BriefReport().c_str());
  std::printf("%s", calibration.FullReport().c_str());
  EXPECT_LT(after.mean_mm, before.mean_mm);
  EXPECT_LT(tracked_after.mean_mm, before.mean_mm);
  EXPECT_NEAR(after.mean_mm, calibration.final_joint_error_mean_mm, 1e-9);
}

}  // namespace
}  // namespace ceres_ik
