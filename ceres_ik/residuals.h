// Ceres residuals of the paper's local IK problem, eq. (16):
//
//   min  sum_j w_j ||y_j - x_j(Theta)||^2 + lambda sum_i dist(theta_i, I_i)^2
//
// Ceres minimises 1/2 sum ||r||^2, so with r_j = sqrt(w_j) (x_j - y_j) and
// r_i = sqrt(lambda) dist(theta_i, I_i) its cost is half of eq. (16).
//
// Parameter blocks live in a Pose: world_t_root (3), world_R_root as Eigen
// (x, y, z, w) coefficients (4, on ceres::EigenQuaternionManifold), and one
// block per joint with DOF holding that joint's angles (1 to 3).
#ifndef CERES_IK_RESIDUALS_H_
#define CERES_IK_RESIDUALS_H_

#include <limits>
#include <vector>

#include "Eigen/Core"
#include "ceres/ceres.h"
#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

// r = sqrt(w) (x_j(Theta) - y_j) for one observed joint j, by chain FK over
// the joint's ancestors only. Parameter blocks, in order:
//   world_t_root, world_R_root (xyzw), then the angle block of every joint
//   in skeleton.moving_ancestors(j).
class JointPositionResidual {
 public:
  // Derivatives per auto-diff pass: a hand fingertip depends on 3 + 4 + 4
  // parameters, a body hand on ~20, so 16 takes one or two passes.
  static constexpr int kStride = 16;

  JointPositionResidual(const Skeleton* skeleton, int joint,
                        const Eigen::Vector3d& observed, double weight)
      : skeleton_(skeleton),
        joint_(joint),
        chain_(skeleton->position_chain(joint)),
        observed_(observed),
        sqrt_weight_(std::sqrt(weight)) {}

  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    const Matrix3<T> world_R_root = QuaternionXyzwToRotation(parameters[1]);
    const Vector3<T> x = ChainJointPosition<T>(
        *skeleton_, chain_, parameters[0], world_R_root, parameters + 2);
    for (int k = 0; k < 3; ++k) {
      residuals[k] = T(sqrt_weight_) * (x[k] - T(observed_[k]));
    }
    return true;
  }

  // `skeleton` must outlive the cost function.
  static ceres::CostFunction* Create(const Skeleton* skeleton, int joint,
                                     const Eigen::Vector3d& observed,
                                     double weight) {
    auto* cost =
        new ceres::DynamicAutoDiffCostFunction<JointPositionResidual, kStride>(
            new JointPositionResidual(skeleton, joint, observed, weight));
    cost->AddParameterBlock(3);
    cost->AddParameterBlock(4);
    for (int a : skeleton->moving_ancestors(joint)) {
      cost->AddParameterBlock(skeleton->num_dofs_of(a));
    }
    cost->SetNumResiduals(3);
    return cost;
  }

  // The parameter blocks of joint j's residual, pointing into `pose`.
  static std::vector<double*> ParameterBlocks(const Skeleton& skeleton,
                                              int joint, Pose* pose) {
    std::vector<double*> blocks = {pose->world_t_root.data(),
                                   pose->world_R_root.coeffs().data()};
    for (int a : skeleton.moving_ancestors(joint)) {
      blocks.push_back(pose->angles.data() + skeleton.first_dof(a));
    }
    return blocks;
  }

 private:
  const Skeleton* skeleton_;
  int joint_;
  std::vector<int> chain_;  // skeleton_->position_chain(joint_).
  Eigen::Vector3d observed_;
  double sqrt_weight_;
};

// The same residual as JointPositionResidual with a closed-form Jacobian,
// the classic geometric Jacobian of a revolute chain:
//
//   d x_j / d t        = I
//   d x_j / d theta_i  = omega_i x (x_j - o_i)
//
// with omega_i the DOF's axis in the world frame and o_i its joint's
// position; the root quaternion's 3x4 ambient Jacobian is that of
// R(q) u = u + 2 w (v x u) + 2 v x (v x u), q = (v, w), projected on the
// tangent space of the unit sphere, which is what the auto-diff residual's
// normalisation gives. Tests check it against JointPositionResidual.
class JointPositionCostFunction : public ceres::CostFunction {
 public:
  // `skeleton` must outlive the cost function.
  JointPositionCostFunction(const Skeleton* skeleton, int joint,
                            const Eigen::Vector3d& observed, double weight);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const Skeleton* skeleton_;
  int joint_;
  std::vector<int> chain_;      // skeleton_->position_chain(joint_).
  std::vector<int> ancestors_;  // skeleton_->moving_ancestors(joint_).
  Eigen::Vector3d observed_;
  double sqrt_weight_;
};

// r_k = sqrt(lambda) dist(theta_k, [lower_k, upper_k]) for the kNumDofs
// angles of one joint. dist^2 is C1, so the penalty is smooth enough for
// Gauss-Newton.
template <int kNumDofs>
class JointLimitPenalty {
 public:
  JointLimitPenalty(const Skeleton& skeleton, int joint, double lambda)
      : sqrt_lambda_(std::sqrt(lambda)) {
    for (int k = 0; k < kNumDofs; ++k) {
      const DofInfo& dof = skeleton.dof(skeleton.first_dof(joint) + k);
      // A full circle is no limit: the angle is periodic (the solvers wrap
      // it back into [lower, upper] afterwards).
      const bool full_circle = IsFullCircle(dof);
      lower_[k] =
          full_circle ? -std::numeric_limits<double>::infinity() : dof.lower;
      upper_[k] =
          full_circle ? std::numeric_limits<double>::infinity() : dof.upper;
    }
  }

  template <typename T>
  bool operator()(const T* angles, T* residuals) const {
    for (int k = 0; k < kNumDofs; ++k) {
      if (angles[k] < T(lower_[k])) {
        residuals[k] = T(sqrt_lambda_) * (T(lower_[k]) - angles[k]);
      } else if (angles[k] > T(upper_[k])) {
        residuals[k] = T(sqrt_lambda_) * (angles[k] - T(upper_[k]));
      } else {
        residuals[k] = T(0.0);
      }
    }
    return true;
  }

 private:
  double sqrt_lambda_;
  double lower_[kNumDofs];
  double upper_[kNumDofs];
};

// The penalty cost function for joint j (which must have 1 to 3 DOF).
ceres::CostFunction* CreateJointLimitPenalty(const Skeleton& skeleton,
                                             int joint, double lambda);

}  // namespace ceres_ik

#endif  // CERES_IK_RESIDUALS_H_
