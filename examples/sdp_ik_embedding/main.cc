// SdpIkProblem inside your own Ceres problem (use (b) of
// ceres_ik/sdp_ik_problem.h): the SDP finds the globally best pose for the 3D
// joint observations, AddToProblem puts that pose, its FK residuals and the
// limit penalty (angles bounded to their limits) into a ceres::Problem you
// own, you add your own residuals on the same parameter blocks and call
// ceres::Solve once.
//
// A two-frame synthetic hand sequence (data/hand.json), one SDP solve each:
//
//   frame 0: all 21 joints seen by a noisy 3D detector (r_max 10 mm, paper
//            Sec. 5.3) and the five fingertips seen, exactly, by a pinhole
//            camera. User residual: the 2D reprojection error (pixels).
//   frame 1: the hand moved a little; only wrist and fingertips detected in
//            3D (noisy, ambiguous). User residual: a temporal prior pulling
//            each joint's angles toward frame 0's answer.
//
// Each user term must pull the answer its way: the reprojection error and
// the distance to the previous frame both drop, at a small price in the 3D
// fit. The program checks that and prints "sdp_ik_embedding: PASS".
//
//   sdp_ik_embedding data/hand.json
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/sdp_ik_problem.h"
#include "ceres_ik/synthetic.h"

namespace {

constexpr double kDegPerRad = 180.0 / M_PI;

// A pinhole camera at world_p_camera looking along world +z, x right, y
// down the image: u = f x / z + cx, v = f y / z + cy in camera coordinates.
struct PinholeCamera {
  double focal_px = 600.0;
  double cx = 320.0;
  double cy = 240.0;
  Eigen::Vector3d world_p_camera = Eigen::Vector3d(0.0, 0.0, -600.0);

  template <typename T>
  Eigen::Matrix<T, 2, 1> Project(const ceres_ik::Vector3<T>& world_p) const {
    const ceres_ik::Vector3<T> p = world_p - world_p_camera.cast<T>();
    return Eigen::Matrix<T, 2, 1>(T(focal_px) * p.x() / p.z() + T(cx),
                                  T(focal_px) * p.y() / p.z() + T(cy));
  }
};

// r = sqrt(w) (project(x_j(Theta)) - uv), pixels. Parameter blocks as
// ceres_ik::JointPositionResidual: world_t_root (3), world_R_root xyzw (4),
// then the angle block of each joint in skeleton.moving_ancestors(j).
class ReprojectionResidual {
 public:
  ReprojectionResidual(const ceres_ik::Skeleton* skeleton, int joint,
                       const PinholeCamera& camera, const Eigen::Vector2d& uv,
                       double weight)
      : skeleton_(skeleton),
        joint_(joint),
        camera_(camera),
        uv_(uv),
        sqrt_weight_(std::sqrt(weight)) {}

  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    const ceres_ik::Matrix3<T> world_R_root =
        ceres_ik::QuaternionXyzwToRotation(parameters[1]);
    const ceres_ik::Vector3<T> x = ceres_ik::ChainJointPosition<T>(
        *skeleton_, joint_, parameters[0], world_R_root, parameters + 2);
    const Eigen::Matrix<T, 2, 1> uv = camera_.Project(x);
    residuals[0] = T(sqrt_weight_) * (uv.x() - T(uv_.x()));
    residuals[1] = T(sqrt_weight_) * (uv.y() - T(uv_.y()));
    return true;
  }

  static ceres::CostFunction* Create(const ceres_ik::Skeleton* skeleton,
                                     int joint, const PinholeCamera& camera,
                                     const Eigen::Vector2d& uv, double weight) {
    auto* cost =
        new ceres::DynamicAutoDiffCostFunction<ReprojectionResidual, 16>(
            new ReprojectionResidual(skeleton, joint, camera, uv, weight));
    cost->AddParameterBlock(3);
    cost->AddParameterBlock(4);
    for (int a : skeleton->moving_ancestors(joint)) {
      cost->AddParameterBlock(skeleton->num_dofs_of(a));
    }
    cost->SetNumResiduals(2);
    return cost;
  }

 private:
  const ceres_ik::Skeleton* skeleton_;
  int joint_;
  PinholeCamera camera_;
  Eigen::Vector2d uv_;
  double sqrt_weight_;
};

// r = scale (theta - theta_previous) on one joint's angle block: a temporal
// prior in "mm per rad", so scale = 1 mm / 1 deg makes a 1 degree change
// cost as much as a 1 mm joint position error.
class TemporalPrior {
 public:
  TemporalPrior(const double* previous, int size, double scale)
      : previous_(previous, previous + size), scale_(scale) {}

  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    for (size_t i = 0; i < previous_.size(); ++i) {
      residuals[i] = T(scale_) * (parameters[0][i] - T(previous_[i]));
    }
    return true;
  }

  static ceres::CostFunction* Create(const double* previous, int size,
                                     double scale) {
    auto* cost = new ceres::DynamicAutoDiffCostFunction<TemporalPrior, 4>(
        new TemporalPrior(previous, size, scale));
    cost->AddParameterBlock(size);
    cost->SetNumResiduals(size);
    return cost;
  }

 private:
  std::vector<double> previous_;
  double scale_;
};

std::vector<double*> ChainBlocks(const ceres_ik::SdpIkProblem& sdp_ik,
                                 const ceres_ik::Skeleton& skeleton, int joint,
                                 ceres_ik::Pose* pose) {
  std::vector<double*> blocks = {pose->world_t_root.data(),
                                 pose->world_R_root.coeffs().data()};
  for (int a : skeleton.moving_ancestors(joint)) {
    blocks.push_back(sdp_ik.JointAngles(a, pose));
  }
  return blocks;
}

// 1/2 sum ||r||^2 over some residual blocks, as Ceres counts cost.
double Cost(ceres::Problem* problem,
            const std::vector<ceres::ResidualBlockId>& ids) {
  ceres::Problem::EvaluateOptions options;
  options.residual_blocks = ids;
  double cost = 0.0;
  problem->Evaluate(options, &cost, nullptr, nullptr, nullptr);
  return cost;
}

std::vector<ceres::ResidualBlockId> IkResiduals(
    const ceres_ik::IkProblemBlocks& blocks) {
  std::vector<ceres::ResidualBlockId> ids = blocks.position_residuals;
  ids.insert(ids.end(), blocks.limit_residuals.begin(),
             blocks.limit_residuals.end());
  return ids;
}

// RMS over the fingertips of the image distance (px).
double ReprojectionRms(const ceres_ik::Skeleton& skeleton,
                       const ceres_ik::Pose& pose, const PinholeCamera& camera,
                       const std::vector<int>& tips,
                       const std::vector<Eigen::Vector2d>& uv) {
  const std::vector<Eigen::Vector3d> x =
      ceres_ik::JointPositions(skeleton, pose);
  double sum = 0.0;
  for (size_t i = 0; i < tips.size(); ++i) {
    sum += (camera.Project<double>(x[tips[i]]) - uv[i]).squaredNorm();
  }
  return std::sqrt(sum / tips.size());
}

// RMS angle difference (deg) over all DOFs.
double AngleRmsDeg(const ceres_ik::Pose& a, const ceres_ik::Pose& b) {
  double sum = 0.0;
  for (size_t i = 0; i < a.angles.size(); ++i) {
    sum += std::pow(a.angles[i] - b.angles[i], 2);
  }
  return std::sqrt(sum / a.angles.size()) * kDegPerRad;
}

ceres::Solver::Summary SolveJointly(ceres::Problem* problem) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 100;
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
  return summary;
}

bool Check(bool ok, const char* what, int* failures) {
  std::printf("  check: %s: %s\n", what, ok ? "ok" : "FAILED");
  if (!ok) ++*failures;
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: sdp_ik_embedding data/hand.json\n");
    return 2;
  }
  ceres_ik::Skeleton skeleton;
  std::string error;
  if (!ceres_ik::LoadSkeletonJson(argv[1], &skeleton, &error)) {
    std::fprintf(stderr, "sdp_ik_embedding: %s\n", error.c_str());
    return 1;
  }

  // ---- The synthetic sequence. ----
  ceres_ik::Random random(2024);
  ceres_ik::RandomPoseOptions pose_options;
  pose_options.root_translation_range_mm = 50.0;
  const ceres_ik::Pose truth0 =
      ceres_ik::RandomPose(skeleton, pose_options, &random);
  ceres_ik::Pose truth1 = truth0;  // Frame 1: every angle moves <= 5 deg.
  truth1.world_t_root += Eigen::Vector3d(3.0, -2.0, 1.0);
  for (int i = 0; i < skeleton.num_dofs(); ++i) {
    const ceres_ik::DofInfo& dof = skeleton.dof(i);
    truth1.angles[i] = std::min(
        dof.upper,
        std::max(dof.lower,
                 truth0.angles[i] + random.Uniform(-5.0, 5.0) / kDegPerRad));
  }
  const double kNoiseMm = 10.0;  // Paper Sec. 5.3, hand.
  const std::vector<int> all =
      ceres_ik::SelectObservedJoints(skeleton, ceres_ik::ObservedSet::kAll);
  const std::vector<int> end =
      ceres_ik::SelectObservedJoints(skeleton, ceres_ik::ObservedSet::kEnd);
  const ceres_ik::Observations observations0 =
      ceres_ik::SyntheticObservations(skeleton, truth0, all, kNoiseMm, &random);
  const ceres_ik::Observations observations1 =
      ceres_ik::SyntheticObservations(skeleton, truth1, end, kNoiseMm, &random);
  std::vector<int> tips;
  for (int j : end) {
    if (j != ceres_ik::Skeleton::kRoot) tips.push_back(j);
  }
  const PinholeCamera camera;
  std::vector<Eigen::Vector2d> tip_uv;
  const std::vector<Eigen::Vector3d> x0 =
      ceres_ik::JointPositions(skeleton, truth0);
  for (int j : tips) tip_uv.push_back(camera.Project<double>(x0[j]));

  ceres_ik::SdpIkProblem sdp_ik(&skeleton);  // Warm-starts frame 1.
  int failures = 0;

  // ---- Frame 0: SDP-IK + 2D reprojection of the fingertips. ----
  std::printf(
      "frame 0: %zu joints observed in 3D (noise r_max %g mm), %zu "
      "fingertips in the image\n",
      observations0.joints.size(), kNoiseMm, tips.size());
  ceres::Problem problem0;
  ceres_ik::Pose pose0;
  ceres_ik::SdpIkProblem::Summary sdp_summary0;
  ceres_ik::IkProblemBlocks ik_blocks0;
  if (!sdp_ik.AddToProblem(observations0, &pose0, &problem0, &sdp_summary0,
                           /*refine=*/true, &ik_blocks0)) {
    std::printf("sdp_ik_embedding: FAIL: %s\n", sdp_summary0.message.c_str());
    return 1;
  }
  std::printf("  SDP-IK alone: %s\n", sdp_summary0.BriefReport().c_str());
  const ceres_ik::Pose sdp_pose0 = pose0;
  std::vector<ceres::ResidualBlockId> user0;
  // The camera is exact here and trusted more than the 3D detector: one
  // pixel (about 1 mm at this depth, f / z ~ 1 px/mm) weighs as 10 mm^2.
  const double kPixelWeight = 10.0;
  for (size_t i = 0; i < tips.size(); ++i) {
    user0.push_back(problem0.AddResidualBlock(
        ReprojectionResidual::Create(&skeleton, tips[i], camera, tip_uv[i],
                                     kPixelWeight),
        nullptr, ChainBlocks(sdp_ik, skeleton, tips[i], &pose0)));
  }
  const std::vector<ceres::ResidualBlockId> ik0 = IkResiduals(ik_blocks0);
  const double ik_before0 = Cost(&problem0, ik0);
  const double user_before0 = Cost(&problem0, user0);
  const ceres::Solver::Summary solve0 = SolveJointly(&problem0);
  std::printf("  joint solve: %s\n", solve0.BriefReport().c_str());
  std::printf(
      "  Ceres cost: total %.4f -> %.4f (IK term %.4f -> %.4f, "
      "reprojection term %.4f -> %.4f)\n",
      solve0.initial_cost, solve0.final_cost, ik_before0, Cost(&problem0, ik0),
      user_before0, Cost(&problem0, user0));
  const double rms_before =
      ReprojectionRms(skeleton, sdp_pose0, camera, tips, tip_uv);
  const double rms_after =
      ReprojectionRms(skeleton, pose0, camera, tips, tip_uv);
  const double cost15_before =
      ceres_ik::Cost15(skeleton, observations0, sdp_pose0);
  const double cost15_after = ceres_ik::Cost15(skeleton, observations0, pose0);
  std::printf("  fingertip reprojection RMS: %.3f px -> %.3f px\n", rms_before,
              rms_after);
  // The price: SDP-IK's pose was the best for the 3D term alone.
  std::printf("  3D cost (15): %.3f mm -> %.3f mm\n", cost15_before,
              cost15_after);
  Check(solve0.IsSolutionUsable() && solve0.final_cost < solve0.initial_cost,
        "the joint solve lowered the total cost", &failures);
  Check(rms_after < rms_before,
        "the reprojection residual pulled the fingertips onto their pixels",
        &failures);

  // ---- Frame 1: SDP-IK (warm-started) + temporal prior toward frame 0. ----
  std::printf(
      "frame 1: %zu joints observed in 3D (noise r_max %g mm), "
      "temporal prior toward frame 0\n",
      observations1.joints.size(), kNoiseMm);
  ceres::Problem problem1;
  ceres_ik::Pose pose1;
  ceres_ik::SdpIkProblem::Summary sdp_summary1;
  ceres_ik::IkProblemBlocks ik_blocks1;
  if (!sdp_ik.AddToProblem(observations1, &pose1, &problem1, &sdp_summary1,
                           /*refine=*/true, &ik_blocks1)) {
    std::printf("sdp_ik_embedding: FAIL: %s\n", sdp_summary1.message.c_str());
    return 1;
  }
  std::printf("  SDP-IK alone: %s\n", sdp_summary1.BriefReport().c_str());
  const ceres_ik::Pose sdp_pose1 = pose1;
  const double kPriorScale = kDegPerRad;  // 1 mm per degree.
  std::vector<ceres::ResidualBlockId> user1;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    double* angles = sdp_ik.JointAngles(j, &pose1);
    if (angles == nullptr) continue;
    const double* previous = pose0.angles.data() + skeleton.first_dof(j);
    user1.push_back(problem1.AddResidualBlock(
        TemporalPrior::Create(previous, skeleton.num_dofs_of(j), kPriorScale),
        nullptr, angles));
  }
  const std::vector<ceres::ResidualBlockId> ik1 = IkResiduals(ik_blocks1);
  const double ik_before1 = Cost(&problem1, ik1);
  const double user_before1 = Cost(&problem1, user1);
  const ceres::Solver::Summary solve1 = SolveJointly(&problem1);
  std::printf("  joint solve: %s\n", solve1.BriefReport().c_str());
  std::printf(
      "  Ceres cost: total %.4f -> %.4f (IK term %.4f -> %.4f, "
      "prior term %.4f -> %.4f)\n",
      solve1.initial_cost, solve1.final_cost, ik_before1, Cost(&problem1, ik1),
      user_before1, Cost(&problem1, user1));
  const double step_before = AngleRmsDeg(sdp_pose1, pose0);
  const double step_after = AngleRmsDeg(pose1, pose0);
  std::printf(
      "  RMS angle change from frame 0: %.2f deg -> %.2f deg (true "
      "motion %.2f deg)\n",
      step_before, step_after, AngleRmsDeg(truth1, truth0));
  std::printf("  RMS angle error vs the true frame 1: %.2f deg -> %.2f deg\n",
              AngleRmsDeg(sdp_pose1, truth1), AngleRmsDeg(pose1, truth1));
  Check(solve1.IsSolutionUsable() && solve1.final_cost < solve1.initial_cost,
        "the joint solve lowered the total cost", &failures);
  Check(step_after < step_before,
        "the temporal prior pulled the angles toward frame 0", &failures);

  if (failures > 0) {
    std::printf("sdp_ik_embedding: FAIL (%d check(s))\n", failures);
    return 1;
  }
  std::printf("sdp_ik_embedding: PASS\n");
  return 0;
}
