// SDP-IK: initialisation-free global IK with a certificate (paper Sec. 4,
// beyond it in speed and certification; docs/sdp_ik.md). One solve, top to
// bottom:
//
//   skeleton + observations
//     -> relaxation                 (Options::relaxation_type: the Gram
//                                    matrix of relaxation.h, or the moments
//                                    of moment_relaxation.h; ik_relaxation.h)
//     -> sdp::Solver::Solve         (Burer-Monteiro + Riemannian staircase)
//     -> certificate                (rigorous lower bound d on min f)
//     -> IkRelaxation::Round        (several candidates)
//     -> Ceres refinement           (ik_problem.h, hard limits)
//     -> Pose + Summary             (f, d, gap f - d, certified or not)
//
// Two ways to use it:
//
//   (a) end to end:
//     ceres_ik::SdpIkProblem sdp_ik(&skeleton);
//     ceres_ik::SdpIkProblem::Summary summary;
//     ceres_ik::Pose pose;
//     sdp_ik.Solve(observations, &pose, &summary);
//     std::cout << summary.BriefReport() << "\n";
//
//   (b) inside your own Ceres problem: AddToProblem() runs the SDP and the
//     rounding, writes the best rounded (and, by default, refined) pose into
//     `pose`, and adds pose's parameter blocks (angles bounded to their
//     limits), the FK residuals and the limit penalty to your problem; add
//     your own residuals on the same blocks (JointAngles(),
//     pose->world_t_root.data(), ...), solve, and re-check the pose with
//     EvaluatePose (pose_evaluation.h).
//
// The Skeleton is shared and immutable; an SdpIkProblem keeps the previous
// SDP solution to warm-start the next one (tracking), so use one instance
// per thread.
#ifndef CERES_IK_SDP_IK_PROBLEM_H_
#define CERES_IK_SDP_IK_PROBLEM_H_

#include <functional>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_ik/ik_problem.h"
#include "ceres_ik/ik_relaxation.h"
#include "ceres_ik/moment_relaxation.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/relaxation.h"
#include "ceres_ik/rounding.h"
#include "ceres_ik/skeleton.h"
#include "sdp/solver.h"

namespace ceres_ik {

class SdpIkProblem {
 public:
  struct Options {
    Options();
    // Which relaxation the SDP stage solves: kGram (one Gram matrix of the
    // rotations' rows; exact fits stop after a few iterations; rarely tight
    // on inexact data) or kMoment (degree-2 moments; tight on most noisy
    // hands, its SDP about 10x larger and slow to solve today, docs/sdp_ik.md
    // Sec. 8).
    RelaxationType relaxation_type = RelaxationType::kGram;
    RelaxationOptions relaxation;               // kGram
    MomentRelaxationOptions moment_relaxation;  // kMoment
    // The Burer-Monteiro solver for kGram; the constructor sets tolerances
    // suited to IK (see docs/sdp_ik.md).
    sdp::Solver::Options sdp;
    // ... and for kMoment: the same tolerances, limited by work (inner
    // iterations), not by time.
    sdp::Solver::Options moment_sdp;
    // Warm-start the SDP from the previous Solve (same skeleton and
    // observed joints).
    bool warm_start = true;
    // Early stops (docs/sdp_ik.md Sec. 3.1): after these many inner iterations
    // of the SDP (ascending), its iterate is rounded and the best candidate
    // refined; when that is an exact fit (f within a thousandth of the
    // certificate's tolerance of 0, which bounds f below) the SDP stops
    // there. Empty: the SDP always runs to convergence (as the paper).
    std::vector<int> early_stop_iterations = {4, 8, 16, 32, 64, 128, 256};
    // Rounding candidates refined at an early stop (lowest rounded cost
    // first, until an exact fit; >= 1). The second and later only when the
    // first did not end at the best f of the earlier stops (a repeated f is
    // a noisy fit or a stable local minimum). Measured, 3 against 1: body,
    // all observed, noise-free, 100 poses: mean time 73 -> 50 ms, p75 133 ->
    // 51 ms, median unchanged; but body, end observed, 100 mm noise: CPU
    // +27% (docs/sdp_ik.md Sec. 3.1).
    int early_stop_candidates = 1;
    // At an early stop whose best refined pose misses by f <=
    // early_stop_redraw_relative L^2 (L the relaxation's length scale), this
    // many more starts with one joint near the worst-fitted observation
    // redrawn (as the fallback below) before the SDP goes on. 1e-2 against
    // the earlier 1e-5 (near misses only), 100 noise-free poses: body, all
    // observed, CPU 7.0-7.5 -> 3.8 s, median 20-28 -> 14 ms; end-observed
    // and noisy medians the same or lower, noisy end-observed CPU +30-40%
    // (docs/sdp_ik.md Sec. 3.1).
    int early_stop_redraws = 3;
    double early_stop_redraw_relative = 1e-2;
    // Refine the rounding candidates in order of rounded cost until f - d is
    // within a thousandth of the certificate's tolerance (true), or only the
    // one with the lowest rounded cost (false).
    bool refine_all_candidates = true;
    // The refinement (docs/sdp_ik.md Sec. 5): Levenberg-Marquardt on
    // eq. (16) with penalty weight lambda = refinement_penalty_relative * L^2
    // per rad^2 (L the relaxation's length scale: 105 mm^2 / rad^2 on the
    // hand, about the paper's 100), raised 100x twice, then the angles
    // bounded to their limits, so the result satisfies them exactly.
    double refinement_penalty_relative = 3e-3;  // > 0.
    int max_refinement_iterations = 100;        // Per LM solve, > 0.
    // lambda of eq. (16) in the problem AddToProblem builds (mm^2 / rad^2,
    // >= 0; inside the limits the penalty is 0).
    double limit_weight = 100.0;
    // AddToProblem bounds every angle to its limits (true), so the user's
    // solve keeps the pose inside them, as SDP-IK's own refinement does and
    // as its lower bound assumes; false adds only the penalty.
    bool add_to_problem_hard_limits = true;
    // When the certificate fails (relaxation not tight, or a rounding that
    // refines into a local minimum), also refine up to this many seeded
    // starts, in turn: the best pose so far with one joint near the
    // worst-fitted observation redrawn within its limits, the best pose so
    // far with every angle perturbed by N(0, fallback_perturbation_rad), and
    // a uniform random pose; keeping the best and stopping once the
    // certificate holds. 0 disables.
    int fallback_random_starts = 60;
    // ... and, where the lower bound d is at least f / 2, stop after this
    // many starts in a row that did not lower f by more than the
    // certificate's tolerance (>= 1): on noisy all-joint hands (d = 0.95 f)
    // all 60 starts ended at the same f. Noisy body, all observed, 100
    // poses, within 0.1 mm of the best of 20 local starts: 15 gave 97/100,
    // 30 gave 100/100 as all 60 do (median 1.20 -> 1.06 s).
    int fallback_patience = 30;
    double fallback_perturbation_rad = 0.3;
    uint64_t seed = 1;
    // Certified when f - d <= gap_tolerance_relative * (L^2 + f), L the
    // relaxation's length scale (mm) and f, d in mm^2: the SDP is solved to
    // a relative accuracy, so the tolerance scales with the problem.
    double gap_tolerance_relative = 2e-8;

    bool IsValid(std::string* error) const;
  };

  enum class Status {
    kCertifiedGlobalOptimum,  // f - d within tolerance: globally optimal.
    kNotCertified,            // Best pose returned; message says why.
    kFailure,                 // No pose (invalid input); message says why.
  };
  static const char* StatusToString(Status status);

  struct Candidate {
    RoundingMethod method = RoundingMethod::kHinge;
    // Inner iterations of the SDP iterate it was rounded from (-1: not a
    // rounding).
    int sdp_iterations = -1;
    double rounded_cost_mm = -1.0;  // Eq. (15) before refinement.
    double refined_cost_mm = -1.0;  // After (-1 if not refined).
    // A fallback start after the SDP (not a rounding, not a redraw at an
    // early stop).
    bool is_fallback_start() const {
      return method == RoundingMethod::kRandomStart && sdp_iterations < 0;
    }
  };

  struct Summary {
    Status status = Status::kFailure;
    std::string message = "not solved";
    bool certified = false;
    // Eq. (15) and (4) of the returned pose, mm and mm^2.
    double cost_mm = -1.0;
    double objective_f_mm2 = -1.0;
    // Rigorous lower bound d on min f over the hard limits (mm^2):
    // max(0, the relaxation's dual bound), since f >= 0. Then the gap f - d
    // and the tolerance it was held to.
    double lower_bound_mm2 = -1.0;
    // The relaxation's own bound (mm^2; -inf if the SDP gave none).
    double sdp_lower_bound_mm2 = -1.0;
    double gap_mm2 = -1.0;
    double gap_tolerance_mm2 = 0.0;
    // The relaxation's value <C, X> in the units of the exported SDPA file
    // (lengths / length_scale_mm), and that scale.
    double sdp_objective = 0.0;
    double length_scale_mm = 1.0;
    RelaxationType relaxation_type = RelaxationType::kGram;
    // Largest limit violation of the returned pose (rad; 0 by construction).
    double max_limit_violation_rad = 0.0;
    int num_fixed_dofs = 0;  // Tie-break (relaxation.h).
    std::vector<Candidate> candidates;
    int best_candidate = -1;
    int fallback_starts_used = 0;
    sdp::Solver::Summary sdp_summary;
    bool sdp_warm_started = false;
    // Inner iterations at which the SDP stopped early on an exact fit (-1:
    // it did not; Options::early_stop_iterations).
    int sdp_early_stop_iterations = -1;
    // Per stage, ms.
    double relaxation_ms = 0.0;
    double sdp_ms = 0.0;
    double rounding_ms = 0.0;
    double refinement_ms = 0.0;
    double total_ms = 0.0;

    std::string BriefReport() const;
    std::string FullReport() const;
    bool IsSolutionUsable() const { return status != Status::kFailure; }
  };

  // `skeleton` must outlive this object.
  explicit SdpIkProblem(const Skeleton* skeleton,
                        const Options& options = Options());

  // End to end. Returns summary->IsSolutionUsable(); `pose` is written only
  // then.
  bool Solve(const Observations& observations, Pose* pose, Summary* summary);

  // Embedding in a user-owned ceres::Problem (see the file comment). With
  // `refine` false only the SDP and the rounding run (the user's solve does
  // the refinement). The angle blocks are bounded to the limits
  // (Options::add_to_problem_hard_limits), so use a trust-region minimiser.
  // After the solve, EvaluatePose (pose_evaluation.h) with this `summary`
  // re-checks the final pose: f, limit violation, and whether the lower
  // bound still certifies it. `pose` must outlive `problem`.
  bool AddToProblem(const Observations& observations, Pose* pose,
                    ceres::Problem* problem, Summary* summary,
                    bool refine = true, IkProblemBlocks* blocks = nullptr);

  // The angle parameter block of joint j inside `pose` (nullptr for a
  // joint without DOF), for residuals users add on top.
  double* JointAngles(int joint, Pose* pose) const;

  // The relaxation of the last Solve / AddToProblem (for export): the one
  // options().relaxation_type names.
  const IkRelaxation& relaxation() const;
  const Options& options() const { return options_; }
  // Forget the warm start.
  void ResetWarmStart() {
    for (sdp::Solution& w : warm_start_) w = sdp::Solution();
  }

 private:
  // Rounds and refines an SDP iterate after `iterations` inner iterations;
  // true stops the SDP.
  using Checkpoint =
      std::function<bool(const sdp::Solution& iterate, int iterations)>;

  bool Run(const Observations& observations, bool refine, Pose* pose,
           Summary* summary);
  // The SDP stage: sdp::Solver::Solve with `checkpoint` called (from an
  // sdp::IterationCallback) once the solve has done each of
  // `early_stop_iterations` inner iterations; true stops the SDP there
  // (kUserSuccess). Fills sdp_summary, sdp_ms (without the checkpoints'
  // time) and sdp_early_stop_iterations.
  void SolveSdp(const IkRelaxation& relaxation,
                const std::vector<int>& early_stop_iterations,
                const Checkpoint& checkpoint, sdp::Solution* solution,
                Summary* summary);

  // The relaxation of options_.relaxation_type, built or updated for
  // `observations`; nullptr with *error set when it cannot be built.
  IkRelaxation* PrepareRelaxation(const Observations& observations,
                                  std::string* error);
  int relaxation_index() const {
    return options_.relaxation_type == RelaxationType::kMoment ? 1 : 0;
  }

  const Skeleton* skeleton_;
  Options options_;
  Relaxation gram_relaxation_;
  MomentRelaxation moment_relaxation_;
  // Per relaxation (index relaxation_index()): the warm start and the
  // compiled constraints (caller-owned scratch of sdp::Solver, kept across
  // solves of the same observed joints).
  sdp::Solution warm_start_[2];
  sdp::Solver::Cache sdp_cache_[2];
};

}  // namespace ceres_ik

#endif  // CERES_IK_SDP_IK_PROBLEM_H_
