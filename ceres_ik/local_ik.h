// Local IK on Ceres: the paper's baseline (eq. 16, Sec. 5.1), from a given
// start or from K random starts within the limits (best kept).
//
//   ceres_ik::LocalIkSolver::Options options;
//   options.num_starts = 20;
//   ceres_ik::LocalIkSolver::Summary summary;
//   ceres_ik::Pose pose;
//   ceres_ik::LocalIkSolver::SolveFromRandomStarts(options, skeleton,
//                                                  observations, &pose,
//                                                  &summary);
//   std::cout << summary.BriefReport() << "\n";
#ifndef CERES_IK_LOCAL_IK_H_
#define CERES_IK_LOCAL_IK_H_

#include <cstdint>
#include <string>
#include <vector>

#include "ceres/types.h"
#include "ceres_ik/ik_problem.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

// The Ceres minimisers of the paper's Fig. 3 comparison.
enum class LocalMethod {
  kLevenbergMarquardt,          // Trust region (the paper's TR).
  kDogleg,                      // Trust region, Powell's dogleg.
  kSteepestDescent,             // Line search (the paper's GD).
  kNonlinearConjugateGradient,  // Line search (the paper's CG).
  kLbfgs,                       // Line search (the paper's L-BFGS).
  kBfgs,                        // Line search.
};
const char* LocalMethodToString(LocalMethod method);
// Accepts "lm", "dogleg", "steepest_descent", "ncg", "lbfgs", "bfgs".
bool LocalMethodFromString(const std::string& text, LocalMethod* method);

class LocalIkSolver {
 public:
  struct Options {
    LocalMethod method = LocalMethod::kLevenbergMarquardt;
    // Jacobian of the FK residual (same values; analytic is faster).
    FkJacobian jacobian = FkJacobian::kAnalytic;
    // lambda of eq. (16), mm^2 / rad^2; the paper fixes 100. >= 0. Inside
    // the limits the penalty is 0, so with hard_limits it has no effect.
    double limit_weight = 100.0;
    // The joint limits are constraints (true, the default): every angle is
    // bounded to its interval (Ceres' bounds; trust-region methods only), a
    // start outside is first moved in (ProjectAnglesIntoLimits), and the
    // result satisfies the limits exactly. False: only the eq. (16) penalty,
    // the paper's local baseline (Sec. 5.1), whose answers may leave the
    // limits where that lowers f: their cost is then not a valid pose's.
    bool hard_limits = true;
    // Per start. > 0.
    int max_iterations = 200;
    // Per start, seconds; the paper allowed 30 s. > 0.
    double max_time_seconds = 30.0;
    // Ceres convergence tolerances (relative). > 0.
    double function_tolerance = 1e-12;
    double gradient_tolerance = 1e-12;
    double parameter_tolerance = 1e-10;
    // SolveFromRandomStarts: number of random starts (>= 1) and their seed.
    int num_starts = 1;
    uint64_t seed = 0;
    // A start whose largest per-joint error ||x_j - y_j|| is <= this counts
    // as an exact fit (mm, >= 0): every target, not the RMS cost (15).
    double exact_fit_tolerance_mm = 0.01;

    bool IsValid(std::string* error) const;
  };

  // One start of a multi-start run.
  struct StartReport {
    double cost_mm = -1.0;  // Eq. (15) at the end of this start.
    // Largest ||x_j - y_j|| over the observed joints (mm).
    double max_error_mm = -1.0;
    int iterations = 0;
    double time_ms = 0.0;
    ceres::TerminationType termination_type = ceres::FAILURE;
  };

  struct Summary {
    // Eq. (15) of the returned pose (mm); -1 until a solve ran.
    double cost_mm = -1.0;
    // Eq. (4) weighted, mm^2.
    double objective_f_mm2 = -1.0;
    // Largest per-joint error ||x_j - y_j|| of the returned pose (mm).
    double max_error_mm = -1.0;
    // Largest limit violation of the returned pose as a rotation
    // (MaxLimitViolation, rad): 0 with hard_limits; the penalty of eq. (16)
    // allows violations that trade off against the fit.
    double max_limit_violation_rad = 0.0;
    bool hard_limits = true;  // The option the solve ran with.
    // Of the best start.
    int iterations = 0;
    ceres::TerminationType termination_type = ceres::FAILURE;
    std::string message = "not solved";
    // Whole call (all starts), ms.
    double time_ms = 0.0;
    int num_starts = 0;
    int best_start = -1;
    // Starts whose max_error_mm <= exact_fit_tolerance_mm.
    int num_exact_starts = 0;
    double exact_fit_tolerance_mm = 0.0;
    std::vector<StartReport> starts;

    std::string BriefReport() const;
    std::string FullReport() const;
    // A finite pose was returned (Ceres did not fail on every start).
    bool IsSolutionUsable() const;
  };

  // Refines `pose` (in/out) from its current value: one start (with
  // hard_limits, first moved into the limits). The returned angles are
  // wrapped by 2 pi into their intervals where the pose allows it. If the
  // options or inputs are invalid, `pose` is left as given and
  // summary->message says why; if Ceres fails, `pose` is the start.
  static void Solve(const Options& options, const Skeleton& skeleton,
                    const Observations& observations, Pose* pose,
                    Summary* summary);

  // options.num_starts random starts (seeded by options.seed); the best is
  // returned in `pose`.
  static void SolveFromRandomStarts(const Options& options,
                                    const Skeleton& skeleton,
                                    const Observations& observations,
                                    Pose* pose, Summary* summary);
};

// A random start: angles uniform in their limits, root rotation uniform on
// SO(3), root translation at the observed root (or the weighted centroid).
class Random;
Pose RandomStart(const Skeleton& skeleton, const Observations& observations,
                 Random* random);

}  // namespace ceres_ik

#endif  // CERES_IK_LOCAL_IK_H_
