#include "ceres_ik/rounding.h"

#include <cmath>

#include "Eigen/SVD"
#include "ceres_ik/internal/enum_names.h"

namespace ceres_ik {
namespace {

// Angles of the free DOFs from per-variable world rotations; fixed DOFs take
// their tie-break value.
Pose PoseFromWorldRotations(const Skeleton& skeleton,
                            const Relaxation& relaxation,
                            const std::vector<Eigen::Matrix3d>& world_R) {
  Pose pose = Pose::Zero(skeleton);
  pose.world_R_root = Eigen::Quaterniond(world_R[1]).normalized();
  for (int d = 0; d < skeleton.num_dofs(); ++d) {
    if (relaxation.dof_is_fixed(d)) pose.angles[d] = relaxation.fixed_value(d);
  }
  for (const Relaxation::Hinge& h : relaxation.hinges()) {
    // K = B^T world_R_p^T world_R_v (R2).
    const Eigen::Matrix3d k = h.b_matrix.transpose() *
                              world_R[h.parent_variable].transpose() *
                              world_R[h.variable];
    pose.angles[h.dof] = std::atan2(h.e.dot(k * h.b), h.b.dot(k * h.b));
  }
  return pose;
}

void Finish(const Skeleton& skeleton, const Relaxation& relaxation,
            Pose* pose) {
  WrapPoseIntoLimits(skeleton, pose);
  pose->world_t_root = relaxation.OptimalRootTranslation(*pose);
}

Eigen::Matrix3d ProjectToO3(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(
      m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

}  // namespace

const char* RoundingMethodToString(RoundingMethod method) {
  switch (method) {
    case RoundingMethod::kHinge:
      return "hinge";
    case RoundingMethod::kGlobal:
      return "global";
    case RoundingMethod::kRank3:
      return "rank3";
    case RoundingMethod::kFirstMoments:
      return "first_moments";
    case RoundingMethod::kEigenvector:
      return "eigenvector";
    case RoundingMethod::kRandomStart:
      return "random_start";
  }
  return "unknown";
}

constexpr internal::EnumName<RelaxationType> kRelaxationTypeNames[] = {
    {RelaxationType::kGram, "gram"},
    {RelaxationType::kMoment, "moment"},
};

const char* RelaxationTypeToString(RelaxationType type) {
  return internal::EnumToString(kRelaxationTypeNames, type);
}

bool RelaxationTypeFromString(const std::string& text, RelaxationType* type) {
  return internal::EnumFromString(kRelaxationTypeNames, text, type);
}

Eigen::Matrix3d ProjectToSO3(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(
      m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) {
    d(2, 2) = -1.0;
  }
  return svd.matrixU() * d * svd.matrixV().transpose();
}

double WrapIntoLimits(double theta, double lower, double upper) {
  if (!std::isfinite(theta)) return 0.5 * (lower + upper);
  const double two_pi = 2.0 * M_PI;
  double t = lower + std::fmod(theta - lower, two_pi);
  if (t < lower) t += two_pi;
  if (t <= upper) return t;
  // Outside the arc: the nearer end, going either way round the circle.
  return (t - upper) <= (lower + two_pi - t) ? upper : lower;
}

void WrapPoseIntoLimits(const Skeleton& skeleton, Pose* pose) {
  for (int d = 0; d < skeleton.num_dofs(); ++d) {
    pose->angles[d] = WrapIntoLimits(pose->angles[d], skeleton.dof(d).lower,
                                     skeleton.dof(d).upper);
  }
}

std::vector<RoundedPose> RoundSolution(const Skeleton& skeleton,
                                       const Relaxation& relaxation,
                                       const sdp::Solution& solution) {
  const Eigen::MatrixXd y = relaxation.VirtualFactor(solution);
  const Eigen::MatrixXd gram = y * y.transpose();
  const int num_variables = relaxation.num_variables();
  std::vector<RoundedPose> candidates;

  {  // kHinge.
    RoundedPose c;
    c.method = RoundingMethod::kHinge;
    c.pose = Pose::Zero(skeleton);
    c.pose.world_R_root =
        Eigen::Quaterniond(ProjectToSO3(gram.block<3, 3>(0, 3))).normalized();
    for (int d = 0; d < skeleton.num_dofs(); ++d) {
      if (relaxation.dof_is_fixed(d)) {
        c.pose.angles[d] = relaxation.fixed_value(d);
      } else {
        double cs = 0.0, sn = 0.0;
        relaxation.CosSin(gram, d, &cs, &sn);
        c.pose.angles[d] = std::atan2(sn, cs);
      }
    }
    Finish(skeleton, relaxation, &c.pose);
    candidates.push_back(c);
  }
  {  // kGlobal.
    std::vector<Eigen::Matrix3d> world_R(num_variables);
    for (int v = 0; v < num_variables; ++v) {
      world_R[v] = ProjectToSO3(gram.block<3, 3>(0, 3 * v));
    }
    RoundedPose c;
    c.method = RoundingMethod::kGlobal;
    c.pose = PoseFromWorldRotations(skeleton, relaxation, world_R);
    Finish(skeleton, relaxation, &c.pose);
    candidates.push_back(c);
  }
  {  // kRank3.
    Eigen::MatrixXd y3 = y;
    if (y.cols() > 3) {
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(y, Eigen::ComputeThinU);
      y3 =
          svd.matrixU().leftCols(3) * svd.singularValues().head(3).asDiagonal();
    } else if (y.cols() < 3) {
      y3 = Eigen::MatrixXd::Zero(y.rows(), 3);
      y3.leftCols(y.cols()) = y;
    }
    std::vector<Eigen::Matrix3d> lifted(num_variables);
    for (int v = 0; v < num_variables; ++v) {
      lifted[v] = ProjectToO3(y3.block<3, 3>(3 * v, 0));
    }
    std::vector<Eigen::Matrix3d> world_R(num_variables);
    for (int v = 0; v < num_variables; ++v) {
      // G_{w,v} = Y_w Y_v^T in the solver's row convention.
      world_R[v] = ProjectToSO3(lifted[0] * lifted[v].transpose());
    }
    RoundedPose c;
    c.method = RoundingMethod::kRank3;
    c.pose = PoseFromWorldRotations(skeleton, relaxation, world_R);
    Finish(skeleton, relaxation, &c.pose);
    candidates.push_back(c);
  }
  return candidates;
}

}  // namespace ceres_ik
