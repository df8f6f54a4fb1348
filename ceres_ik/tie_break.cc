#include "ceres_ik/tie_break.h"

#include <cmath>

#include "ceres_ik/forward_kinematics.h"

namespace ceres_ik {

int TieBreak::num_fixed() const {
  int n = 0;
  for (bool f : fixed) n += f ? 1 : 0;
  return n;
}

TieBreak FixUnobservableDofs(const Skeleton& skeleton,
                             const Observations& observations,
                             double axis_alignment_tolerance) {
  const int num_dofs = skeleton.num_dofs();
  TieBreak out;
  out.fixed.assign(num_dofs, false);
  out.value.assign(num_dofs, 0.0);
  // Reverse frame order, so a DOF fixed below counts as a constant rotation
  // in the test of the DOFs above it.
  for (int d = num_dofs - 1; d >= 0; --d) {
    const DofInfo& info = skeleton.dof(d);
    const OneDofFrame& frame = skeleton.frame(info.frame);
    bool flat = true;
    for (const JointObservation& o : observations.joints) {
      const std::vector<int>& chain = skeleton.position_chain(o.joint);
      size_t i = 0;
      while (i < chain.size() && chain[i] != info.frame) ++i;
      if (i + 1 >= chain.size()) continue;  // Not moved by this DOF.
      // w: the observed joint relative to this joint, in the frame after
      // this DOF's rotation, if no varying DOF lies in between.
      Eigen::Vector3d w = Eigen::Vector3d::Zero();
      Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
      bool constant = true;
      for (size_t k = i + 1; k < chain.size(); ++k) {
        const OneDofFrame& next = skeleton.frame(chain[k]);
        w += rotation * next.offset;
        if (k + 1 == chain.size()) break;
        rotation = rotation * next.parent_R_rest;
        if (next.dof >= 0) {
          if (!out.fixed[next.dof]) {
            constant = false;
            break;
          }
          const double m = out.value[next.dof];
          rotation = rotation *
                     AxisRotation<double>(next.axis, std::cos(m), std::sin(m));
        }
      }
      if (!constant || frame.axis.cross(w).norm() >
                           axis_alignment_tolerance * std::max(1.0, w.norm())) {
        flat = false;
        break;
      }
    }
    if (flat) {
      out.fixed[d] = true;
      out.value[d] = 0.5 * (info.lower + info.upper);
    }
  }
  return out;
}

}  // namespace ceres_ik
