// The kinematic skeleton: an immutable tree of named joints (paper Sec. 3.1).
//
// Two views of the same model:
//
//  * The user view: joints with names, a parent, a bone vector (offset), an
//    optional rest rotation and 0 to 3 rotational degrees of freedom (DOF),
//    each a rotation about a unit axis by an angle in [lower, upper]. The
//    root joint has 6 implicit DOF: the translation world_t_root and a free
//    rotation world_R_root. Angles are radians, lengths millimetres.
//
//  * The solver view (the paper's "one-DOF representation"): a joint with k
//    DOF becomes k one-DOF joints at the same position; a 0-DOF joint is a
//    fixed frame. Frame 0 is the root frame.
//
// Kinematics (eq. 5 and 6 with a rest rotation), for joint j with parent p
// and DOF axes a_1..a_k, angles theta_1..theta_k:
//
//   p_j         = p_p + world_R_p * offset_j
//   world_R_j   = world_R_p * parent_R_rest_j * K(a_1, theta_1) ... K(a_k,
//   theta_k)
//
// where K(a, theta) = I + sin(theta) [a]x + (1 - cos(theta)) [a]x^2 (eq. 2).
// Axes are expressed in the joint's rest frame, each after the rotations
// before it (intrinsic order, as BVH channels and ASF "order" read).
//
// A Skeleton is created once by Skeleton::Create, which validates the input,
// and never changes afterwards, so threads and const functors share it
// (Pinocchio's model/data split: scratch memory is owned by the caller).
#ifndef CERES_IK_SKELETON_H_
#define CERES_IK_SKELETON_H_

#include <cmath>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"

namespace ceres_ik {

// Largest |coordinate| (mm) of a bone offset or an observed position: 1000 km
// is beyond any skeleton, robot or capture volume, and keeps every squared
// distance of a fit (and sums of them) far from overflow.
constexpr double kMaxLengthMm = 1e9;

// One rotational DOF of a joint. Angles in radians.
struct DofSpec {
  std::string name;  // e.g. "flexion"; may be empty.
  Eigen::Vector3d axis =
      Eigen::Vector3d::UnitX();  // Non-zero; normalised by Create.
  double lower = 0.0;            // lower <= upper,
  double upper = 0.0;            // upper - lower <= 2 pi.
};

// A joint as the user describes it.
struct JointSpec {
  std::string name;
  std::string parent;  // Empty for the root.
  // Bone vector v_j: this joint's position in the parent's frame (mm),
  // |coordinates| <= kMaxLengthMm.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  // parent_R_rest: this joint's frame in the parent's frame at zero angles.
  Eigen::Quaterniond rest_rotation = Eigen::Quaterniond::Identity();
  std::vector<DofSpec> dofs;  // 0 to 3; the root has none (its 6 are implicit).
};

// One DOF in the flat DOF vector (Pose::angles). DOFs are numbered joint by
// joint, in the skeleton's joint order, and within a joint in spec order, so
// the DOFs of one joint are contiguous.
struct DofInfo {
  int joint = -1;          // Owning joint.
  int index_in_joint = 0;  // 0..2.
  int frame = -1;          // The one-DOF frame this DOF rotates.
  double lower = 0.0;      // Radians.
  double upper = 0.0;
};

// True for a DOF whose interval is a whole turn (e.g. a URDF continuous
// joint, a BVH channel): it constrains nothing, the angle is periodic.
inline bool IsFullCircle(const DofInfo& dof) {
  return dof.upper - dof.lower >= 2.0 * M_PI - 1e-9;
}

// One frame of the one-DOF representation (paper Sec. 3.1).
struct OneDofFrame {
  int parent = -1;  // Parent frame; -1 only for the root frame 0.
  int joint = -1;   // The user joint this frame belongs to.
  int dof = -1;     // Index into the flat DOF vector, or -1 for a fixed frame.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // In the parent frame, mm.
  Eigen::Matrix3d parent_R_rest = Eigen::Matrix3d::Identity();
  bool has_rest_rotation = false;  // parent_R_rest != identity.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  // Unit, rest frame.
};

class Skeleton {
 public:
  // Validates `joints` and builds the skeleton. Joints may be given in any
  // order; they are stored parents-before-children, keeping the given order
  // where it already is one. On failure returns false and sets `error` to a
  // message naming the joint and the field. `name` is informational.
  static bool Create(const std::string& name,
                     const std::vector<JointSpec>& joints, Skeleton* skeleton,
                     std::string* error);

  Skeleton() = default;

  const std::string& name() const { return name_; }

  // ---- User view -------------------------------------------------------
  int num_joints() const { return static_cast<int>(joints_.size()); }
  const JointSpec& joint(int j) const { return joints_[j]; }
  const std::vector<JointSpec>& joints() const { return joints_; }
  // Index of the joint with this name, or -1. O(log n).
  int FindJoint(const std::string& name) const;
  int parent(int j) const { return parents_[j]; }  // -1 for the root.
  const std::vector<int>& children(int j) const { return children_[j]; }
  // The root is always joint 0.
  static constexpr int kRoot = 0;
  // A joint without children (fingertips, head, feet).
  bool IsEndEffector(int j) const { return children_[j].empty(); }

  // Number of rotational DOF below the root (the root's 6 are not counted).
  int num_dofs() const { return static_cast<int>(dofs_.size()); }
  const DofInfo& dof(int i) const { return dofs_[i]; }
  // First DOF of joint j in the flat vector and the joint's DOF count.
  int first_dof(int j) const { return first_dof_[j]; }
  int num_dofs_of(int j) const {
    return static_cast<int>(joints_[j].dofs.size());
  }
  // "joint.dofname" or "joint.dof<k>" when the DOF has no name.
  std::string DofName(int i) const;

  // ---- Solver view (one-DOF representation) ----------------------------
  int num_frames() const { return static_cast<int>(frames_.size()); }
  const OneDofFrame& frame(int f) const { return frames_[f]; }
  const std::vector<OneDofFrame>& frames() const { return frames_; }
  // The frame whose origin is joint j's position: its first frame.
  int position_frame(int j) const { return position_frame_[j]; }
  // The frame whose rotation is joint j's rotation: its last frame.
  int rotation_frame(int j) const { return rotation_frame_[j]; }
  // Frames from the root (exclusive) to position_frame(j) (inclusive), in
  // order: the chain FK of joint j's position walks these. Computed on each
  // call in O(depth of j) by walking the parent links (the skeleton stores
  // no per-joint chains, so that it is linear in the number of joints); keep
  // the vector where a loop needs it repeatedly (e.g. a residual's
  // Evaluate).
  std::vector<int> position_chain(int j) const;
  // Joints with DOF whose angles move joint j's position (strict ancestors
  // with at least one DOF), root side first. O(depth of j) per call, as
  // position_chain.
  std::vector<int> moving_ancestors(int j) const;
  // moving_ancestors(j).size(), in O(1).
  int num_moving_ancestors(int j) const { return num_moving_ancestors_[j]; }

 private:
  std::string name_;
  std::vector<JointSpec> joints_;
  std::vector<int> parents_;
  std::vector<std::vector<int>> children_;
  std::vector<DofInfo> dofs_;
  std::vector<int> first_dof_;
  std::vector<OneDofFrame> frames_;
  std::vector<int> position_frame_;
  std::vector<int> rotation_frame_;
  std::vector<int> num_moving_ancestors_;
  // Joint indices sorted by name, for FindJoint in O(log n).
  std::vector<int> joints_by_name_;
};

}  // namespace ceres_ik

#endif  // CERES_IK_SKELETON_H_
