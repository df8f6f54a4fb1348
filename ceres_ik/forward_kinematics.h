// Forward kinematics of a Skeleton, templated on the scalar so the same code
// runs on double and on ceres::Jet (auto-diff). Paper eq. (3), (5), (6):
//
//   p_f         = p_parent + world_R_parent * offset_f
//   world_R_f   = world_R_parent * parent_R_rest_f * K(a_f, theta_f)
//   K(a, theta) = I + sin(theta) [a]x + (1 - cos(theta)) [a]x^2       (eq. 2)
//
// over the one-DOF frames, root frame 0 at (world_t_root, world_R_root).
#ifndef CERES_IK_FORWARD_KINEMATICS_H_
#define CERES_IK_FORWARD_KINEMATICS_H_

#include <cmath>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "ceres/jet.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

template <typename T>
using Vector3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Matrix3 = Eigen::Matrix<T, 3, 3>;

// K(a, theta) of eq. (2), given cos and sin of theta. Exact for any theta (no
// singular point), so Jets stay finite.
template <typename T>
Matrix3<T> AxisRotation(const Eigen::Vector3d& a, const T& cos_theta,
                        const T& sin_theta) {
  const T one_minus_cos = T(1.0) - cos_theta;
  Matrix3<T> k;
  k(0, 0) = cos_theta + one_minus_cos * (a.x() * a.x());
  k(1, 1) = cos_theta + one_minus_cos * (a.y() * a.y());
  k(2, 2) = cos_theta + one_minus_cos * (a.z() * a.z());
  k(0, 1) = one_minus_cos * (a.x() * a.y()) - sin_theta * a.z();
  k(1, 0) = one_minus_cos * (a.x() * a.y()) + sin_theta * a.z();
  k(0, 2) = one_minus_cos * (a.x() * a.z()) + sin_theta * a.y();
  k(2, 0) = one_minus_cos * (a.x() * a.z()) - sin_theta * a.y();
  k(1, 2) = one_minus_cos * (a.y() * a.z()) - sin_theta * a.x();
  k(2, 1) = one_minus_cos * (a.y() * a.z()) + sin_theta * a.x();
  return k;
}

// world_R_frame = world_R_parent * parent_R_rest * K(axis, theta) for one
// frame; theta is ignored for a fixed frame.
template <typename T>
Matrix3<T> ChildRotation(const OneDofFrame& frame,
                         const Matrix3<T>& world_R_parent, const T& theta) {
  Matrix3<T> world_R_rest =
      frame.has_rest_rotation
          ? Matrix3<T>(world_R_parent * frame.parent_R_rest.cast<T>())
          : world_R_parent;
  if (frame.dof < 0) return world_R_rest;
  using std::cos;
  using std::sin;
  return world_R_rest * AxisRotation<T>(frame.axis, cos(theta), sin(theta));
}

// Rotation matrix of a possibly unnormalised quaternion given as Eigen's
// (x, y, z, w) coefficients. The normalisation keeps auto-diff exact when a
// solver steps slightly off the unit sphere.
template <typename T>
Matrix3<T> QuaternionXyzwToRotation(const T* xyzw) {
  using std::sqrt;
  const T norm = sqrt(xyzw[0] * xyzw[0] + xyzw[1] * xyzw[1] +
                      xyzw[2] * xyzw[2] + xyzw[3] * xyzw[3]);
  const Eigen::Quaternion<T> q(xyzw[3] / norm, xyzw[0] / norm, xyzw[1] / norm,
                               xyzw[2] / norm);
  return q.toRotationMatrix();
}

// Caller-owned FK results, one entry per one-DOF frame (Pinocchio's "data").
template <typename T>
struct ForwardKinematicsData {
  std::vector<Vector3<T>> world_p_frame;
  std::vector<Matrix3<T>> world_R_frame;
};

// Full forward kinematics. `angles` has skeleton.num_dofs() entries.
template <typename T>
void ComputeForwardKinematics(const Skeleton& skeleton, const T* world_t_root,
                              const T* world_R_root_xyzw, const T* angles,
                              ForwardKinematicsData<T>* data) {
  const int n = skeleton.num_frames();
  data->world_p_frame.resize(n);
  data->world_R_frame.resize(n);
  data->world_p_frame[0] =
      Vector3<T>(world_t_root[0], world_t_root[1], world_t_root[2]);
  data->world_R_frame[0] = QuaternionXyzwToRotation(world_R_root_xyzw);
  for (int f = 1; f < n; ++f) {
    const OneDofFrame& frame = skeleton.frame(f);
    const Matrix3<T>& world_R_parent = data->world_R_frame[frame.parent];
    data->world_p_frame[f] = data->world_p_frame[frame.parent] +
                             world_R_parent * frame.offset.cast<T>();
    data->world_R_frame[f] = ChildRotation<T>(
        frame, world_R_parent, frame.dof < 0 ? T(0.0) : angles[frame.dof]);
  }
}

// Double-precision convenience: FK of a Pose.
inline void ComputeForwardKinematics(const Skeleton& skeleton, const Pose& pose,
                                     ForwardKinematicsData<double>* data) {
  ComputeForwardKinematics<double>(skeleton, pose.world_t_root.data(),
                                   pose.world_R_root.coeffs().data(),
                                   pose.angles.data(), data);
}

// Positions of all user joints (mm), in joint order.
inline std::vector<Eigen::Vector3d> JointPositions(const Skeleton& skeleton,
                                                   const Pose& pose) {
  ForwardKinematicsData<double> data;
  ComputeForwardKinematics(skeleton, pose, &data);
  std::vector<Eigen::Vector3d> positions(skeleton.num_joints());
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    positions[j] = data.world_p_frame[skeleton.position_frame(j)];
  }
  return positions;
}

// Position of joint j only, walking its chain `chain` =
// skeleton.position_chain(j) (O(depth), not O(frames)). joint_angles[k]
// points at the DOF angles of moving_ancestors(j)[k]. Used by the per-joint
// auto-diff residual, which keeps the chain.
template <typename T>
Vector3<T> ChainJointPosition(const Skeleton& skeleton,
                              const std::vector<int>& chain,
                              const T* world_t_root,
                              const Matrix3<T>& world_R_root,
                              const T* const* joint_angles) {
  Vector3<T> p(world_t_root[0], world_t_root[1], world_t_root[2]);
  Matrix3<T> world_R = world_R_root;
  int ancestor = -1;
  int last_joint = -1;
  for (size_t i = 0; i < chain.size(); ++i) {
    const OneDofFrame& frame = skeleton.frame(chain[i]);
    p += world_R * frame.offset.cast<T>();
    if (i + 1 == chain.size()) break;  // Joint j's own rotation moves nothing.
    if (frame.dof >= 0) {
      if (frame.joint != last_joint) {
        ++ancestor;
        last_joint = frame.joint;
      }
      const DofInfo& dof = skeleton.dof(frame.dof);
      world_R = ChildRotation<T>(frame, world_R,
                                 joint_angles[ancestor][dof.index_in_joint]);
    } else {
      world_R = ChildRotation<T>(frame, world_R, T(0.0));
    }
  }
  return p;
}

// The same for joint j, computing its chain (one allocation per call).
template <typename T>
Vector3<T> ChainJointPosition(const Skeleton& skeleton, int j,
                              const T* world_t_root,
                              const Matrix3<T>& world_R_root,
                              const T* const* joint_angles) {
  return ChainJointPosition<T>(skeleton, skeleton.position_chain(j),
                               world_t_root, world_R_root, joint_angles);
}

}  // namespace ceres_ik

#endif  // CERES_IK_FORWARD_KINEMATICS_H_
