#include "ceres_ik/skeleton.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "ceres_ik/internal/safe_normalize.h"
#include "sdp/internal/quote.h"

namespace ceres_ik {
namespace {

// Rest quaternions within this of unit length count as unit; anything else is
// normalised (a user may write an unnormalised quaternion).
constexpr double kMinQuaternionNorm = 1e-12;
// Interval widths up to 2 pi plus round-off of a degree-to-radian conversion.
constexpr double kFullCircleSlack = 1e-9;

bool AllFinite(const Eigen::Vector3d& v) { return v.allFinite(); }

std::string JointLabel(const JointSpec& joint, int index) {
  std::ostringstream s;
  if (joint.name.empty()) {
    s << "joint #" << index;
  } else {
    s << "joint " << sdp::internal::Quote(joint.name);
  }
  return s.str();
}

bool SetError(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

// Validates everything that can be checked on one joint alone.
bool ValidateJoint(const JointSpec& joint, int index, bool is_root,
                   std::string* error) {
  const std::string label = JointLabel(joint, index);
  if (joint.name.empty()) {
    return SetError(error, label + ": field 'name' is empty");
  }
  if (!AllFinite(joint.offset)) {
    return SetError(error, label + ": field 'offset' is not finite");
  }
  if (joint.offset.cwiseAbs().maxCoeff() > kMaxLengthMm) {
    return SetError(error,
                    label + ": field 'offset' is out of range (|x| <= 1e9 mm)");
  }
  if (!joint.rest_rotation.coeffs().allFinite()) {
    return SetError(error, label + ": field 'rest_rotation' is not finite");
  }
  // The largest coefficient, not the norm: the norm of a finite quaternion
  // with coefficients near 1e308 overflows.
  if (joint.rest_rotation.coeffs().cwiseAbs().maxCoeff() < kMinQuaternionNorm) {
    return SetError(error,
                    label + ": field 'rest_rotation' is a zero quaternion");
  }
  if (joint.dofs.size() > 3) {
    return SetError(error, label + ": field 'dofs' has " +
                               std::to_string(joint.dofs.size()) +
                               " entries; at most 3 rotations are allowed");
  }
  if (is_root) {
    if (!joint.dofs.empty()) {
      return SetError(error, label +
                                 ": the root must not list 'dofs' (its 6 DOF, "
                                 "translation and rotation, are implicit)");
    }
    if (joint.offset.norm() != 0.0) {
      return SetError(error, label +
                                 ": the root's 'offset' must be zero (its "
                                 "position is the free root translation)");
    }
  }
  for (size_t k = 0; k < joint.dofs.size(); ++k) {
    const DofSpec& dof = joint.dofs[k];
    const std::string dof_label =
        label + ": dofs[" + std::to_string(k) + "]" +
        (dof.name.empty() ? "" : " (" + sdp::internal::Quote(dof.name) + ")");
    if (!AllFinite(dof.axis)) {
      return SetError(error, dof_label + ": field 'axis' is not finite");
    }
    if (internal::IsZeroVector(dof.axis)) {
      return SetError(error, dof_label + ": field 'axis' is the zero vector");
    }
    if (!std::isfinite(dof.lower) || !std::isfinite(dof.upper)) {
      return SetError(error, dof_label + ": field 'limits' is not finite");
    }
    if (dof.lower > dof.upper) {
      return SetError(error, dof_label + ": field 'limits' has lower > upper");
    }
    if (dof.upper - dof.lower > 2.0 * M_PI + kFullCircleSlack) {
      return SetError(error, dof_label +
                                 ": field 'limits' is wider than a full circle "
                                 "(360 degrees)");
    }
  }
  return true;
}

}  // namespace

bool Skeleton::Create(const std::string& name,
                      const std::vector<JointSpec>& joints, Skeleton* skeleton,
                      std::string* error) {
  if (skeleton == nullptr) return SetError(error, "skeleton is null");
  if (joints.empty()) return SetError(error, "the skeleton has no joints");

  std::map<std::string, int> index_of;
  std::vector<int> roots;
  for (int i = 0; i < static_cast<int>(joints.size()); ++i) {
    const JointSpec& joint = joints[i];
    if (joint.name.empty()) {
      return SetError(error, JointLabel(joint, i) + ": field 'name' is empty");
    }
    if (!index_of.emplace(joint.name, i).second) {
      return SetError(error, JointLabel(joint, i) + ": duplicate joint name");
    }
    if (joint.parent.empty()) roots.push_back(i);
  }
  if (roots.empty()) {
    return SetError(error,
                    "no root joint: every joint has a field 'parent', so the "
                    "parent links form a cycle");
  }
  if (roots.size() > 1) {
    return SetError(error, "several root joints (without field 'parent'): " +
                               sdp::internal::Quote(joints[roots[0]].name) +
                               " and " +
                               sdp::internal::Quote(joints[roots[1]].name));
  }
  std::vector<int> input_parent(joints.size(), -1);
  for (int i = 0; i < static_cast<int>(joints.size()); ++i) {
    const JointSpec& joint = joints[i];
    if (joint.parent.empty()) continue;
    auto it = index_of.find(joint.parent);
    if (it == index_of.end()) {
      return SetError(error, JointLabel(joint, i) +
                                 ": field 'parent' names unknown joint " +
                                 sdp::internal::Quote(joint.parent));
    }
    if (it->second == i) {
      return SetError(error, JointLabel(joint, i) +
                                 ": field 'parent' is the joint "
                                 "itself (cycle)");
    }
    input_parent[i] = it->second;
  }
  for (int i = 0; i < static_cast<int>(joints.size()); ++i) {
    if (!ValidateJoint(joints[i], i, i == roots[0], error)) return false;
  }

  // Order parents before children as repeated sweeps of the input order
  // would (which keeps an already topological order unchanged), in O(n):
  // joint i is placed in sweep sweep[i] = sweep[p] if its parent p comes
  // before it in the input, else sweep[p] + 1, and within a sweep in input
  // order.
  const int num_joints = static_cast<int>(joints.size());
  std::vector<std::vector<int>> input_children(joints.size());
  for (int i = 0; i < num_joints; ++i) {
    if (input_parent[i] >= 0) input_children[input_parent[i]].push_back(i);
  }
  std::vector<int> sweep(joints.size(), -1);
  int num_sweeps = 1;
  {
    std::vector<int> stack = {roots[0]};
    sweep[roots[0]] = 0;
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      for (int c : input_children[p]) {
        sweep[c] = c > p ? sweep[p] : sweep[p] + 1;
        num_sweeps = std::max(num_sweeps, sweep[c] + 1);
        stack.push_back(c);
      }
    }
  }
  for (int i = 0; i < num_joints; ++i) {
    if (sweep[i] < 0) {
      return SetError(error, JointLabel(joints[i], i) +
                                 ": field 'parent' is part of a cycle "
                                 "(the joint is not connected to the root)");
    }
  }
  std::vector<int> sweep_start(num_sweeps + 1, 0);
  for (int i = 0; i < num_joints; ++i) ++sweep_start[sweep[i] + 1];
  for (int k = 0; k < num_sweeps; ++k) sweep_start[k + 1] += sweep_start[k];
  std::vector<int> order(joints.size());
  std::vector<int> new_index(joints.size(), -1);
  for (int i = 0; i < num_joints; ++i) {
    new_index[i] = sweep_start[sweep[i]]++;
    order[new_index[i]] = i;
  }

  Skeleton s;
  s.name_ = name;
  const int n = static_cast<int>(joints.size());
  s.joints_.reserve(n);
  s.parents_.assign(n, -1);
  s.children_.assign(n, {});
  s.first_dof_.assign(n, 0);
  s.position_frame_.assign(n, -1);
  s.rotation_frame_.assign(n, -1);
  s.num_moving_ancestors_.assign(n, 0);
  for (int k = 0; k < n; ++k) {
    JointSpec joint = joints[order[k]];
    internal::SafeNormalize(&joint.rest_rotation.coeffs());
    for (DofSpec& dof : joint.dofs) internal::SafeNormalize(&dof.axis);
    s.joints_.push_back(joint);
    const int p = input_parent[order[k]];
    s.parents_[k] = p < 0 ? -1 : new_index[p];
    if (s.parents_[k] >= 0) s.children_[s.parents_[k]].push_back(k);
  }

  // The one-DOF representation.
  for (int j = 0; j < n; ++j) {
    const JointSpec& joint = s.joints_[j];
    const int p = s.parents_[j];
    s.first_dof_[j] = static_cast<int>(s.dofs_.size());
    const Eigen::Matrix3d parent_R_rest =
        joint.rest_rotation.toRotationMatrix();
    // Exact test: only a truly fixed identity lets solvers skip the product.
    const bool has_rest =
        (parent_R_rest - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() >
        0.0;
    const int num_frames = std::max<int>(1, joint.dofs.size());
    for (int k = 0; k < num_frames; ++k) {
      OneDofFrame frame;
      frame.joint = j;
      if (k == 0) {
        frame.parent = p < 0 ? -1 : s.rotation_frame_[p];
        frame.offset = joint.offset;
        frame.parent_R_rest = parent_R_rest;
        frame.has_rest_rotation = has_rest;
      } else {
        frame.parent = static_cast<int>(s.frames_.size()) - 1;
      }
      if (k < static_cast<int>(joint.dofs.size())) {
        frame.dof = static_cast<int>(s.dofs_.size());
        frame.axis = joint.dofs[k].axis;
        DofInfo info;
        info.joint = j;
        info.index_in_joint = k;
        info.frame = static_cast<int>(s.frames_.size());
        info.lower = joint.dofs[k].lower;
        info.upper = joint.dofs[k].upper;
        s.dofs_.push_back(info);
      }
      if (k == 0) s.position_frame_[j] = static_cast<int>(s.frames_.size());
      s.frames_.push_back(frame);
    }
    s.rotation_frame_[j] = static_cast<int>(s.frames_.size()) - 1;
    if (p >= 0) {
      s.num_moving_ancestors_[j] =
          s.num_moving_ancestors_[p] + (s.joints_[p].dofs.empty() ? 0 : 1);
    }
  }
  s.joints_by_name_.resize(n);
  for (int j = 0; j < n; ++j) s.joints_by_name_[j] = j;
  std::sort(
      s.joints_by_name_.begin(), s.joints_by_name_.end(),
      [&s](int a, int b) { return s.joints_[a].name < s.joints_[b].name; });
  *skeleton = std::move(s);
  return true;
}

int Skeleton::FindJoint(const std::string& name) const {
  const auto it = std::lower_bound(
      joints_by_name_.begin(), joints_by_name_.end(), name,
      [this](int j, const std::string& n) { return joints_[j].name < n; });
  if (it == joints_by_name_.end() || joints_[*it].name != name) return -1;
  return *it;
}

std::vector<int> Skeleton::position_chain(int j) const {
  std::vector<int> chain;
  for (int f = position_frame_[j]; f > 0; f = frames_[f].parent) {
    chain.push_back(f);
  }
  std::reverse(chain.begin(), chain.end());
  return chain;
}

std::vector<int> Skeleton::moving_ancestors(int j) const {
  std::vector<int> ancestors(num_moving_ancestors_[j]);
  int k = num_moving_ancestors_[j];
  for (int a = parents_[j]; a >= 0; a = parents_[a]) {
    if (!joints_[a].dofs.empty()) ancestors[--k] = a;
  }
  return ancestors;
}

std::string Skeleton::DofName(int i) const {
  const DofInfo& info = dofs_[i];
  const JointSpec& joint = joints_[info.joint];
  const std::string& dof_name = joint.dofs[info.index_in_joint].name;
  return joint.name + "." +
         (dof_name.empty() ? "dof" + std::to_string(info.index_in_joint)
                           : dof_name);
}

}  // namespace ceres_ik
