#include "ceres_ik/residuals.h"

namespace ceres_ik {

JointPositionCostFunction::JointPositionCostFunction(
    const Skeleton* skeleton, int joint, const Eigen::Vector3d& observed,
    double weight)
    : skeleton_(skeleton),
      joint_(joint),
      chain_(skeleton->position_chain(joint)),
      ancestors_(skeleton->moving_ancestors(joint)),
      observed_(observed),
      sqrt_weight_(std::sqrt(weight)) {
  mutable_parameter_block_sizes()->push_back(3);
  mutable_parameter_block_sizes()->push_back(4);
  for (int a : ancestors_) {
    mutable_parameter_block_sizes()->push_back(skeleton->num_dofs_of(a));
  }
  set_num_residuals(3);
}

bool JointPositionCostFunction::Evaluate(double const* const* parameters,
                                         double* residuals,
                                         double** jacobians) const {
  const Skeleton& skeleton = *skeleton_;
  const double* xyzw = parameters[1];
  const double norm = std::sqrt(xyzw[0] * xyzw[0] + xyzw[1] * xyzw[1] +
                                xyzw[2] * xyzw[2] + xyzw[3] * xyzw[3]);
  if (!(norm > 0.0) || !std::isfinite(norm)) return false;
  const Eigen::Quaterniond q(xyzw[3] / norm, xyzw[0] / norm, xyzw[1] / norm,
                             xyzw[2] / norm);
  const Eigen::Matrix3d world_R_root = q.toRotationMatrix();
  const Eigen::Vector3d world_t_root(parameters[0][0], parameters[0][1],
                                     parameters[0][2]);

  // Chain FK, remembering each DOF's world axis and origin. A chain has at
  // most 3 DOF per joint, so a fixed buffer per call is enough for any tree
  // depth the Skeleton accepts; it is sized from the chain.
  const std::vector<int>& chain = chain_;
  const int max_dofs = 3 * static_cast<int>(chain.size());
  Eigen::Matrix<double, 3, Eigen::Dynamic> omega(3, max_dofs);
  Eigen::Matrix<double, 3, Eigen::Dynamic> origin(3, max_dofs);
  Eigen::Vector3d p = world_t_root;
  Eigen::Matrix3d world_R = world_R_root;
  int num_dofs = 0;
  int ancestor = -1;
  int last_joint = -1;
  for (size_t i = 0; i < chain.size(); ++i) {
    const OneDofFrame& frame = skeleton.frame(chain[i]);
    p += world_R * frame.offset;
    if (i + 1 == chain.size()) break;
    if (frame.has_rest_rotation) world_R = world_R * frame.parent_R_rest;
    if (frame.dof < 0) continue;
    if (frame.joint != last_joint) {
      ++ancestor;
      last_joint = frame.joint;
    }
    const double theta =
        parameters[2 + ancestor][skeleton.dof(frame.dof).index_in_joint];
    omega.col(num_dofs) = world_R * frame.axis;
    origin.col(num_dofs) = p;
    ++num_dofs;
    world_R = world_R * AxisRotation<double>(frame.axis, std::cos(theta),
                                             std::sin(theta));
  }
  const Eigen::Vector3d error = p - observed_;
  for (int k = 0; k < 3; ++k) residuals[k] = sqrt_weight_ * error[k];
  if (jacobians == nullptr) return true;

  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> j(jacobians[0]);
    j = sqrt_weight_ * Eigen::Matrix3d::Identity();
  }
  if (jacobians[1] != nullptr) {
    // u: the joint in the root frame; R(q) u = p - t.
    const Eigen::Vector3d u = world_R_root.transpose() * (p - world_t_root);
    const Eigen::Vector3d v = q.vec();
    const double w = q.w();
    Eigen::Matrix<double, 3, 4> d;  // Columns x, y, z, w.
    Eigen::Matrix3d u_cross;
    u_cross << 0.0, -u.z(), u.y(), u.z(), 0.0, -u.x(), -u.y(), u.x(), 0.0;
    d.leftCols<3>() = -2.0 * w * u_cross +
                      2.0 * (v.dot(u) * Eigen::Matrix3d::Identity() +
                             v * u.transpose() - 2.0 * u * v.transpose());
    d.col(3) = 2.0 * v.cross(u);
    // Chain rule through q / |q|: (I - q q^T) / |q| in (x, y, z, w) order.
    const Eigen::Vector4d qv(q.x(), q.y(), q.z(), q.w());
    const Eigen::Matrix4d projection =
        (Eigen::Matrix4d::Identity() - qv * qv.transpose()) / norm;
    Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> j(jacobians[1]);
    j = sqrt_weight_ * d * projection;
  }
  // Angle blocks: column k of block a is DOF k of moving_ancestors[a].
  int column = 0;
  const std::vector<int>& ancestors = ancestors_;
  for (size_t a = 0; a < ancestors.size(); ++a) {
    const int k = skeleton.num_dofs_of(ancestors[a]);
    double* block = jacobians[2 + a];
    for (int d = 0; d < k; ++d, ++column) {
      if (block == nullptr) continue;
      const Eigen::Vector3d dx =
          sqrt_weight_ * omega.col(column).cross(p - origin.col(column));
      // Row-major 3 x k.
      for (int r = 0; r < 3; ++r) block[r * k + d] = dx[r];
    }
  }
  return true;
}

}  // namespace ceres_ik
