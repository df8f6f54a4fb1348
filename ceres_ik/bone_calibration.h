// Bone-length calibration (issue 5, item 5; beyond the paper, whose model
// has fixed bone lengths): over a sequence of observations of one subject,
// estimate one scale factor s_b per bone, shared across frames, jointly
// with every frame's pose, in one Ceres problem (docs/sequences.md).
//
// The model. Bone b is the offset v_b of joint b (skeleton.h); calibration
// replaces it by s_b v_b, so the FK of eq. (5) becomes
//
//   p_j = p_p + world_R_p * (s_j v_j)
//
// and the problem over the poses Theta_1..Theta_F and the scales s is
//
//   min  sum_f sum_j w_j || y_fj - x_j(Theta_f; s) ||^2          (eq. 4)
//      + lambda sum_f sum_i dist(theta_fi, I_i)^2                (eq. 16)
//      + prior_weight sum_b (s_b - 1)^2                          (prior)
//
// with s_b in [min_scale, max_scale] and, by default, every angle also
// bounded to its limits. The prior keeps unobservable scales at 1 (a chain
// observed only at its end trades its bone lengths against its angles); its
// weight is in mm^2, the unit of the data term, so the default weight of 1
// makes a 10% scale change cost as much as a 0.1 mm error at one joint in
// one frame: weak against the data of even a few frames. It biases an
// observable scale by about prior_weight |s - 1| / (F L^2) for F frames of a
// bone of length L (1e-5 for 20 frames of an 18 mm fingertip).
//
// Only joints whose offset is longer than min_offset_mm get a scale (zero
// offsets, as of Acclaim children of the root, have nothing to scale). The
// poses start from `poses` if given, otherwise from SequenceSolver with the
// unscaled skeleton. The result is a calibrated Skeleton (the same joints
// with offsets s_b v_b) and the refined poses.
#ifndef CERES_IK_BONE_CALIBRATION_H_
#define CERES_IK_BONE_CALIBRATION_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "ceres/cost_function.h"
#include "ceres/types.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/sequence_solver.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

class BoneCalibration {
 public:
  struct Options {
    // Weight of the prior sqrt(prior_weight) (s_b - 1) (mm^2, >= 0).
    double prior_weight = 1.0;
    // Bounds on every scale: 0 < min_scale <= 1 <= max_scale.
    double min_scale = 0.5;
    double max_scale = 2.0;
    // Offsets at most this long get no scale (mm, >= 0).
    double min_offset_mm = 1e-9;
    // lambda of eq. (16) (mm^2 / rad^2, >= 0), and whether the angles are
    // bounded to their limits (the default, as SequenceSolver's tracking
    // is), so the calibrated poses satisfy them exactly; false leaves only
    // the penalty (eq. 16).
    double limit_weight = 100.0;
    bool hard_limits = true;
    // The joint Ceres solve (Levenberg-Marquardt, sparse normal Cholesky).
    int max_iterations = 100;            // > 0.
    double max_time_seconds = 600.0;     // > 0.
    double function_tolerance = 1e-12;   // > 0.
    double gradient_tolerance = 1e-12;   // > 0.
    double parameter_tolerance = 1e-10;  // > 0.
    int num_threads = 1;  // Ceres' Jacobian evaluation threads (>= 1).
    // The initial poses when none are given (unscaled skeleton).
    SequenceSolver::Options initialisation;

    bool IsValid(std::string* error) const;
  };

  // One calibrated bone.
  struct BoneScale {
    int joint = -1;  // The joint whose offset is scaled.
    std::string name;
    double scale = 1.0;
    double length_mm = 0.0;             // |v_b| of the input skeleton.
    double calibrated_length_mm = 0.0;  // scale * length_mm.
  };

  struct Summary {
    int num_frames = 0;
    int num_scales = 0;
    int num_residual_blocks = 0;
    std::vector<BoneScale> bones;  // One per scaled joint, in joint order.
    // Before (initial poses, input skeleton) and after (refined poses,
    // calibrated skeleton): mean over frames of cost (15), and the mean over
    // frames and observed joints of || x_j - y_j || (mm).
    double initial_cost_mean_mm = -1.0;
    double final_cost_mean_mm = -1.0;
    double initial_joint_error_mean_mm = -1.0;
    double final_joint_error_mean_mm = -1.0;
    // The initialisation (when SequenceSolver ran) and the joint solve.
    SequenceSolver::Summary initialisation;
    bool initialised_by_sequence_solver = false;
    int iterations = 0;
    ceres::TerminationType termination_type = ceres::FAILURE;
    std::string ceres_report;  // ceres::Solver::Summary::BriefReport().
    double initialisation_time_s = 0.0;
    double calibration_time_s = 0.0;
    std::string message = "not solved";

    std::string BriefReport() const;
    std::string FullReport() const;
    // A calibrated skeleton and finite poses were returned.
    bool IsSolutionUsable() const;
  };

  // Calibrates `skeleton` on `observations` (one entry per frame, each
  // valid). `poses` (in/out): the initial poses if it has one valid pose per
  // frame, else it is filled by SequenceSolver; on return the refined
  // poses, valid for `calibrated`. On failure (invalid options or input)
  // summary->message says why and the outputs are unspecified.
  static void Calibrate(const Options& options, const Skeleton& skeleton,
                        const std::vector<Observations>& observations,
                        Skeleton* calibrated, std::vector<Pose>* poses,
                        Summary* summary);
};

// The calibration residual r = sqrt(w) (x_j(Theta; s) - y_j) of one observed
// joint j (auto-diff), for tests and for users' own problems. scale_index
// has one entry per joint: the index of its scale in the caller's scale
// vector, or -1 for an unscaled offset. Parameter blocks, in order:
// world_t_root (3), world_R_root (xyzw, 4), the angle block of every joint
// in skeleton->moving_ancestors(joint), then one 1-parameter block per scale
// on the chain, root side first; `scale_blocks` gets their scale indices in
// that order. `skeleton` must outlive the cost function.
ceres::CostFunction* CreateCalibratedPositionResidual(
    const Skeleton* skeleton, int joint, const std::vector<int>& scale_index,
    const Eigen::Vector3d& observed, double weight,
    std::vector<int>* scale_blocks);

// `skeleton` with the offset of joint j multiplied by scales[j] (one entry
// per joint; the root's is ignored). Same joints, order, DOFs and limits.
// False with a message if a scale is not finite and > 0.
bool ScaleSkeletonOffsets(const Skeleton& skeleton,
                          const std::vector<double>& scales, Skeleton* scaled,
                          std::string* error);

}  // namespace ceres_ik

#endif  // CERES_IK_BONE_CALIBRATION_H_
