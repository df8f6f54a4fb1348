// What the SDP-IK pipeline (sdp_ik_problem.h) needs of a relaxation, so that
// both relaxations run through the same stages:
//
//   Relaxation        (relaxation.h)         one Gram matrix of the rotations'
//                                            rows: small, fast, exact on
//                                            exact fits, loose on noisy ones;
//   MomentRelaxation  (moment_relaxation.h)  degree-2 moments of the
//                                            vectorised rotations: larger,
//                                            tight on noisy fits.
//
// Each is built from a skeleton and observations (its own static Build) and
// then presents an sdp::Problem whose minimum, times length_scale_mm()^2, is
// a lower bound on min f over the joint limits (mm^2), the poses its
// solutions round to, and the closed-form root translation its objective
// eliminated.
#ifndef CERES_IK_IK_RELAXATION_H_
#define CERES_IK_IK_RELAXATION_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "ceres_ik/observations.h"
#include "ceres_ik/pose.h"
#include "sdp/problem.h"
#include "sdp/solution.h"

namespace ceres_ik {

// Ways a relaxation's solution becomes a starting pose (rounding.h).
enum class RoundingMethod {
  kHinge,         // Gram: theta = atan2(s, c) of the hinge entries.
  kGlobal,        // Gram: world rotations projected to SO(3).
  kRank3,         // Gram: the factor's best rank-3 approximation.
  kFirstMoments,  // Moment: X_0j, the relaxation's estimate of x.
  kEigenvector,   // Moment: X's leading eigenvector scaled to x_0 = 1.
  kRandomStart,   // Not a rounding: SdpIkProblem's fallback (see there).
};
const char* RoundingMethodToString(RoundingMethod method);

struct RoundedPose {
  RoundingMethod method = RoundingMethod::kHinge;
  Pose pose;
};

// Which relaxation SDP-IK solves.
enum class RelaxationType {
  kGram,    // relaxation.h
  kMoment,  // moment_relaxation.h
};
const char* RelaxationTypeToString(RelaxationType type);
bool RelaxationTypeFromString(const std::string& text, RelaxationType* type);

class IkRelaxation {
 public:
  virtual ~IkRelaxation() = default;

  virtual RelaxationType type() const = 0;
  virtual const sdp::Problem& problem() const = 0;
  // The length unit of problem() (mm); SDP values * unit^2 are mm^2.
  virtual double length_scale_mm() const = 0;
  double ToMm2(double sdp_value) const {
    return sdp_value * length_scale_mm() * length_scale_mm();
  }
  // DOFs fixed by the tie-break (tie_break.h).
  virtual int num_fixed_dofs() const = 0;
  // Same joints as the last build: rebuild only the objective (false,
  // unchanged, otherwise: then build anew).
  virtual bool UpdateObservations(const Observations& observations) = 0;
  // Starting poses from a solution (or iterate) of problem(), each within
  // the limits with the optimal root translation.
  virtual std::vector<RoundedPose> Round(
      const sdp::Solution& solution) const = 0;
  // The root translation optimal for the pose's rotations.
  virtual Eigen::Vector3d OptimalRootTranslation(const Pose& pose) const = 0;
  // The feasible point a pose within the limits stands for.
  virtual sdp::Solution Lift(const Pose& pose) const = 0;
};

}  // namespace ceres_ik

#endif  // CERES_IK_IK_RELAXATION_H_
