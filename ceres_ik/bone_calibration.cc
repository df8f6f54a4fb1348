#include "ceres_ik/bone_calibration.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "ceres/ceres.h"
#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/internal/ceres_settings_check.h"
#include "ceres_ik/internal/multi_frame_inputs.h"
#include "ceres_ik/residuals.h"
#include "sdp/internal/logging.h"

namespace ceres_ik {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// r = sqrt(w) (x_j(Theta; s) - y_j): JointPositionResidual (residuals.h)
// with every offset on joint j's chain multiplied by its bone's scale.
// Parameter blocks, in order: world_t_root (3), world_R_root (xyzw, 4), the
// angle block of every joint in skeleton.moving_ancestors(j), then one
// 1-parameter scale block per scaled offset on the chain, root side first
// (ScaleBlocks()).
class CalibratedPositionResidual {
 public:
  // A hand fingertip: 3 + 4 + 4 angles + 4 scales = 15, one pass.
  static constexpr int kStride = 16;

  // scale_index[j]: the index of joint j's scale, or -1 if unscaled.
  CalibratedPositionResidual(const Skeleton* skeleton, int joint,
                             const std::vector<int>& scale_index,
                             const Eigen::Vector3d& observed, double weight)
      : skeleton_(skeleton),
        joint_(joint),
        chain_(skeleton->position_chain(joint)),
        observed_(observed),
        sqrt_weight_(std::sqrt(weight)) {
    const std::vector<int>& chain = chain_;
    const int first_scale_block = 2 + skeleton->num_moving_ancestors(joint);
    chain_scale_block_.assign(chain.size(), -1);
    for (size_t i = 0; i < chain.size(); ++i) {
      const OneDofFrame& frame = skeleton->frame(chain[i]);
      if (skeleton->position_frame(frame.joint) != chain[i]) continue;
      const int s = scale_index[frame.joint];
      if (s < 0) continue;
      chain_scale_block_[i] =
          first_scale_block + static_cast<int>(scales_.size());
      scales_.push_back(s);
    }
  }

  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    Matrix3<T> world_R = QuaternionXyzwToRotation(parameters[1]);
    Vector3<T> p(parameters[0][0], parameters[0][1], parameters[0][2]);
    const std::vector<int>& chain = chain_;
    int ancestor = 1;  // Angle blocks start at parameters[2].
    int last_joint = -1;
    for (size_t i = 0; i < chain.size(); ++i) {
      const OneDofFrame& frame = skeleton_->frame(chain[i]);
      if (chain_scale_block_[i] >= 0) {
        const T scale = parameters[chain_scale_block_[i]][0];
        p += world_R * (frame.offset.cast<T>() * scale);
      } else {
        p += world_R * frame.offset.cast<T>();
      }
      if (i + 1 == chain.size()) break;  // Joint j's own rotation: unused.
      if (frame.dof >= 0) {
        if (frame.joint != last_joint) {
          ++ancestor;
          last_joint = frame.joint;
        }
        const DofInfo& dof = skeleton_->dof(frame.dof);
        world_R = ChildRotation<T>(frame, world_R,
                                   parameters[ancestor][dof.index_in_joint]);
      } else {
        world_R = ChildRotation<T>(frame, world_R, T(0.0));
      }
    }
    for (int k = 0; k < 3; ++k) {
      residuals[k] = T(sqrt_weight_) * (p[k] - T(observed_[k]));
    }
    return true;
  }

  // The scale indices of the scale blocks, in block order.
  const std::vector<int>& ScaleBlocks() const { return scales_; }

  // `skeleton` must outlive the cost function. `functor` is taken over.
  static ceres::CostFunction* Create(CalibratedPositionResidual* functor) {
    auto* cost =
        new ceres::DynamicAutoDiffCostFunction<CalibratedPositionResidual,
                                               kStride>(functor);
    cost->AddParameterBlock(3);
    cost->AddParameterBlock(4);
    for (int a : functor->skeleton_->moving_ancestors(functor->joint_)) {
      cost->AddParameterBlock(functor->skeleton_->num_dofs_of(a));
    }
    for (size_t k = 0; k < functor->scales_.size(); ++k) {
      cost->AddParameterBlock(1);
    }
    cost->SetNumResiduals(3);
    return cost;
  }

 private:
  const Skeleton* skeleton_;
  int joint_;
  std::vector<int> chain_;  // skeleton_->position_chain(joint_).
  Eigen::Vector3d observed_;
  double sqrt_weight_;
  std::vector<int> chain_scale_block_;  // Per chain entry: block or -1.
  std::vector<int> scales_;
};

// r = sqrt(prior_weight) (s - 1).
struct ScalePrior {
  explicit ScalePrior(double weight) : sqrt_weight(std::sqrt(weight)) {}
  template <typename T>
  bool operator()(const T* scale, T* residual) const {
    residual[0] = T(sqrt_weight) * (scale[0] - T(1.0));
    return true;
  }
  double sqrt_weight;
};

double MeanCost(const Skeleton& skeleton,
                const std::vector<Observations>& observations,
                const std::vector<Pose>& poses) {
  double sum = 0.0;
  for (size_t f = 0; f < poses.size(); ++f) {
    sum += Cost15(skeleton, observations[f], poses[f]);
  }
  return poses.empty() ? 0.0 : sum / poses.size();
}

bool PosesValid(const Skeleton& skeleton, const std::vector<Pose>& poses,
                size_t num_frames) {
  if (poses.size() != num_frames) return false;
  for (const Pose& p : poses) {
    if (!p.IsValidFor(skeleton)) return false;
  }
  return true;
}

}  // namespace

ceres::CostFunction* CreateCalibratedPositionResidual(
    const Skeleton* skeleton, int joint, const std::vector<int>& scale_index,
    const Eigen::Vector3d& observed, double weight,
    std::vector<int>* scale_blocks) {
  CHECK(skeleton != nullptr && scale_blocks != nullptr);
  CHECK_EQ(static_cast<int>(scale_index.size()), skeleton->num_joints());
  auto* functor = new CalibratedPositionResidual(skeleton, joint, scale_index,
                                                 observed, weight);
  *scale_blocks = functor->ScaleBlocks();
  return CalibratedPositionResidual::Create(functor);
}

bool BoneCalibration::Options::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  if (!(prior_weight >= 0.0) || !std::isfinite(prior_weight)) {
    return fail("prior_weight must be finite and >= 0");
  }
  if (!(min_scale > 0.0 && min_scale <= 1.0)) {
    return fail("min_scale must be in (0, 1]");
  }
  if (!(max_scale >= 1.0) || !std::isfinite(max_scale)) {
    return fail("max_scale must be finite and >= 1");
  }
  if (!(min_offset_mm >= 0.0)) return fail("min_offset_mm must be >= 0");
  std::string settings;
  if (!internal::CheckCeresSettings(*this, &settings)) return fail(settings);
  if (num_threads < 1) return fail("num_threads must be >= 1");
  std::string inner;
  if (!initialisation.IsValid(&inner)) {
    return fail("initialisation: " + inner);
  }
  return true;
}

bool ScaleSkeletonOffsets(const Skeleton& skeleton,
                          const std::vector<double>& scales, Skeleton* scaled,
                          std::string* error) {
  CHECK(scaled != nullptr);
  if (static_cast<int>(scales.size()) != skeleton.num_joints()) {
    if (error != nullptr) *error = "one scale per joint expected";
    return false;
  }
  std::vector<JointSpec> joints = skeleton.joints();
  for (int j = 1; j < skeleton.num_joints(); ++j) {
    if (!std::isfinite(scales[j]) || !(scales[j] > 0.0)) {
      if (error != nullptr) {
        *error = "joint '" + joints[j].name + "': scale must be finite and > 0";
      }
      return false;
    }
    joints[j].offset *= scales[j];
  }
  return Skeleton::Create(skeleton.name(), joints, scaled, error);
}

void BoneCalibration::Calibrate(const Options& options,
                                const Skeleton& skeleton,
                                const std::vector<Observations>& observations,
                                Skeleton* calibrated, std::vector<Pose>* poses,
                                Summary* summary) {
  CHECK(calibrated != nullptr && poses != nullptr && summary != nullptr);
  if (!internal::CheckMultiFrameInputs(options, observations.size(), summary)) {
    return;
  }
  std::string error;
  for (size_t f = 0; f < observations.size(); ++f) {
    if (!ValidateObservations(skeleton, observations[f], &error)) {
      summary->message =
          "frame " + std::to_string(f) + ": invalid observations: " + error;
      return;
    }
  }
  const int num_frames = static_cast<int>(observations.size());
  summary->num_frames = num_frames;

  // Initial poses.
  const Clock::time_point init_start = Clock::now();
  if (!PosesValid(skeleton, *poses, observations.size())) {
    std::vector<SequenceSolver::FrameReport> frames;
    SequenceSolver::Solve(options.initialisation, skeleton, observations,
                          &frames, &summary->initialisation);
    if (!summary->initialisation.IsSolutionUsable()) {
      summary->message =
          "initialisation failed: " + summary->initialisation.message;
      return;
    }
    poses->clear();
    for (const SequenceSolver::FrameReport& r : frames) {
      poses->push_back(r.pose);
    }
    summary->initialised_by_sequence_solver = true;
  }
  summary->initialisation_time_s = SecondsSince(init_start);
  summary->initial_cost_mean_mm = MeanCost(skeleton, observations, *poses);
  summary->initial_joint_error_mean_mm =
      CompareToObservations(skeleton, *poses, observations).mean_mm;

  // One scale per joint with a non-trivial offset.
  const Clock::time_point start = Clock::now();
  std::vector<int> scale_index(skeleton.num_joints(), -1);
  std::vector<double> scales;
  for (int j = 1; j < skeleton.num_joints(); ++j) {
    const double length = skeleton.joint(j).offset.norm();
    if (length <= options.min_offset_mm) continue;
    scale_index[j] = static_cast<int>(scales.size());
    scales.push_back(1.0);
    BoneScale bone;
    bone.joint = j;
    bone.name = skeleton.joint(j).name;
    bone.length_mm = length;
    summary->bones.push_back(bone);
  }
  summary->num_scales = static_cast<int>(scales.size());

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (double& s : scales) {
    problem.AddParameterBlock(&s, 1);
    problem.SetParameterLowerBound(&s, 0, options.min_scale);
    problem.SetParameterUpperBound(&s, 0, options.max_scale);
    if (options.prior_weight > 0.0) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<ScalePrior, 1, 1>(
              new ScalePrior(options.prior_weight)),
          nullptr, &s);
    }
  }
  for (int f = 0; f < num_frames; ++f) {
    Pose& pose = (*poses)[f];
    problem.AddParameterBlock(pose.world_t_root.data(), 3);
    problem.AddParameterBlock(pose.world_R_root.coeffs().data(), 4,
                              new ceres::EigenQuaternionManifold);
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      const int k = skeleton.num_dofs_of(j);
      if (k == 0) continue;
      double* angles = pose.angles.data() + skeleton.first_dof(j);
      problem.AddParameterBlock(angles, k);
      if (options.limit_weight > 0.0) {
        problem.AddResidualBlock(
            CreateJointLimitPenalty(skeleton, j, options.limit_weight), nullptr,
            angles);
      }
      if (options.hard_limits) {
        for (int d = 0; d < k; ++d) {
          const DofInfo& dof = skeleton.dof(skeleton.first_dof(j) + d);
          // A given initial pose may sit outside; Ceres needs a feasible
          // start (the same rotation a turn away first, then clamped).
          angles[d] = std::min(std::max(EquivalentAngleNearestLimits(
                                            angles[d], dof.lower, dof.upper),
                                        dof.lower),
                               dof.upper);
          // A bound at +-pi would stop the angle from passing through it.
          if (IsFullCircle(dof)) continue;
          problem.SetParameterLowerBound(angles, d, dof.lower);
          problem.SetParameterUpperBound(angles, d, dof.upper);
        }
      }
    }
    for (const JointObservation& o : observations[f].joints) {
      std::vector<int> scale_blocks;
      ceres::CostFunction* cost = CreateCalibratedPositionResidual(
          &skeleton, o.joint, scale_index, o.position, o.weight, &scale_blocks);
      std::vector<double*> blocks =
          JointPositionResidual::ParameterBlocks(skeleton, o.joint, &pose);
      for (int s : scale_blocks) blocks.push_back(&scales[s]);
      problem.AddResidualBlock(cost, nullptr, blocks);
      ++summary->num_residual_blocks;
    }
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(
          solver_options.sparse_linear_algebra_library_type)) {
    solver_options.linear_solver_type = ceres::ITERATIVE_SCHUR;
  }
  internal::SetCeresSettings(options, &solver_options);
  solver_options.num_threads = options.num_threads;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, &problem, &ceres_summary);
  summary->iterations = static_cast<int>(ceres_summary.iterations.size());
  summary->termination_type = ceres_summary.termination_type;
  summary->ceres_report = ceres_summary.BriefReport();
  for (Pose& p : *poses) {
    p.world_R_root.normalize();
    WrapAnglesTowardLimits(skeleton, &p);
  }

  std::vector<double> joint_scales(skeleton.num_joints(), 1.0);
  for (BoneScale& bone : summary->bones) {
    bone.scale = scales[scale_index[bone.joint]];
    bone.calibrated_length_mm = bone.scale * bone.length_mm;
    joint_scales[bone.joint] = bone.scale;
  }
  if (!ScaleSkeletonOffsets(skeleton, joint_scales, calibrated, &error)) {
    summary->message = "calibrated skeleton: " + error;
    summary->termination_type = ceres::FAILURE;
    return;
  }
  if (!PosesValid(*calibrated, *poses, observations.size())) {
    summary->message = "Ceres produced a non-finite pose";
    summary->termination_type = ceres::FAILURE;
    return;
  }
  summary->final_cost_mean_mm = MeanCost(*calibrated, observations, *poses);
  summary->final_joint_error_mean_mm =
      CompareToObservations(*calibrated, *poses, observations).mean_mm;
  summary->calibration_time_s = SecondsSince(start);
  summary->message = ceres_summary.message;
}

bool BoneCalibration::Summary::IsSolutionUsable() const {
  return termination_type != ceres::FAILURE && final_cost_mean_mm >= 0.0;
}

std::string BoneCalibration::Summary::BriefReport() const {
  char buffer[512];
  std::snprintf(buffer, sizeof(buffer),
                "Bone calibration: %d frames, %d scales, mean cost %.4g -> "
                "%.4g mm, mean joint error %.4g -> %.4g mm, %d iterations, "
                "%.3g s (+ %.3g s initialisation)",
                num_frames, num_scales, initial_cost_mean_mm,
                final_cost_mean_mm, initial_joint_error_mean_mm,
                final_joint_error_mean_mm, iterations, calibration_time_s,
                initialisation_time_s);
  return buffer;
}

std::string BoneCalibration::Summary::FullReport() const {
  std::string out = "BoneCalibration summary\n";
  char line[256];
  std::snprintf(line, sizeof(line),
                "  frames %d, scales %d, residual blocks %d\n"
                "  mean cost (15)       %.6g -> %.6g mm\n"
                "  mean joint error     %.6g -> %.6g mm\n"
                "  Ceres                %d iterations, %s\n",
                num_frames, num_scales, num_residual_blocks,
                initial_cost_mean_mm, final_cost_mean_mm,
                initial_joint_error_mean_mm, final_joint_error_mean_mm,
                iterations, ceres::TerminationTypeToString(termination_type));
  out += line;
  if (initialised_by_sequence_solver) {
    out += "  initialisation       " + initialisation.BriefReport() + "\n";
  }
  out += "  bone                  scale   length_mm  calibrated_mm\n";
  for (const BoneScale& b : bones) {
    std::snprintf(line, sizeof(line), "  %-20s %7.4f %11.3f %14.3f\n",
                  b.name.c_str(), b.scale, b.length_mm, b.calibrated_length_mm);
    out += line;
  }
  out += "  message              " + message + "\n";
  return out;
}

}  // namespace ceres_ik
