// The inner solvers of the augmented Lagrangian (docs/sdp_solver.md Sec. 3):
// minimise L(Y; y, sigma) (eq. 4) over the factor manifold at fixed (y,
// sigma). Implementations: LbfgsSolver (lbfgs.h), TrustRegionSolver
// (trust_region.h).
#ifndef CERES_IK_SDP_INTERNAL_INNER_SOLVER_H_
#define CERES_IK_SDP_INTERNAL_INNER_SOLVER_H_

#include <Eigen/Core>

#include "sdp/internal/clock.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

struct InnerResult {
  int iterations = 0;
  double gradient_norm = 0.0;  // Riemannian, at exit
  double value = 0.0;          // L at exit
  bool numerical_failure = false;
  bool stopped = false;  // InnerObserver::Continue returned false
  bool stalled = false;  // no progress of the gradient norm
};

// Sees the iterate after every inner iteration (accepted or not); false
// stops the inner solve at that iterate (InnerResult::stopped).
class InnerObserver {
 public:
  virtual ~InnerObserver() = default;
  // iterations: of this Minimize call so far (>= 1).
  virtual bool Continue(int iterations, const Eigen::VectorXd& x) = 0;
};

class InnerSolver {
 public:
  virtual ~InnerSolver() = default;
  // Iterates from *x until the Riemannian gradient norm is <= tolerance,
  // max_iterations steps were taken, the deadline passed, or no progress is
  // possible at this accuracy, or `observer` (may be null) said stop; *x
  // stays on the manifold.
  virtual InnerResult Minimize(Eigen::VectorXd* x, const Eigen::VectorXd& y,
                               double sigma, double tolerance,
                               int max_iterations, Clock::time_point deadline,
                               InnerObserver* observer) = 0;
};

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_INNER_SOLVER_H_
