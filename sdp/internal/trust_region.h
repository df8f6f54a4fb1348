// Riemannian trust region with truncated CG (Steihaug-Toint) and the exact
// Hessian of the augmented Lagrangian (hessian.h) for the subproblems
// (docs/sdp_solver.md Sec. 3, InnerSolverType::kTrustRegion).
#ifndef CERES_IK_SDP_INTERNAL_TRUST_REGION_H_
#define CERES_IK_SDP_INTERNAL_TRUST_REGION_H_

#include <Eigen/Core>
#include <vector>

#include "sdp/internal/hessian.h"
#include "sdp/internal/inner_solver.h"
#include "sdp/internal/model.h"
#include "sdp/internal/preconditioner.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

struct TrustRegionOptions {
  // Preconditioned truncated CG (PenaltyPreconditioner) where it applies;
  // its c = preconditioner_curvature * RMS eigenvalue of 2 S_lambda, formed
  // anew after preconditioner_refresh accepted steps or a new sigma (a
  // dense one: RenewalDue).
  bool preconditioner = true;
  double preconditioner_curvature = 0.3;
  int preconditioner_refresh = 3;
  // Not formed before an unpreconditioned CG took this many iterations.
  int preconditioner_min_cg_iterations = 0;
  // Truncated CG stops at a relative residual of
  // max(cg_relative_tolerance, min(|g|, 0.1)).
  double cg_relative_tolerance = 0.05;
  // Stall test every stall_window steps (0: none), see Minimize.
  int stall_window = 20;
  double stall_fraction = 0.05;
  // After a rejected step, cut the recorded preconditioned CG path at the
  // smaller radius instead of running the CG again (ReplayPcg; the same
  // steps, no Hessian-vector products).
  bool replay_rejected = true;
};

class TrustRegionSolver : public InnerSolver {
 public:
  // `model` must outlive the solver.
  TrustRegionSolver(const Model& model, const TrustRegionOptions& options);

  // The radius carries over calls (ResetRadius: sqrt(sum_k n_k) / 8 at the
  // next call). Also returns (InnerResult::stalled) when, checked every
  // stall_window steps, the best gradient norm did not halve over the last
  // window and L fell by less than stall_fraction of its decrease in this
  // call.
  InnerResult Minimize(Eigen::VectorXd* x, const Eigen::VectorXd& y,
                       double sigma, double tolerance, int max_iterations,
                       Clock::time_point deadline,
                       InnerObserver* observer) override;

  // Hessian-vector products so far, over all calls.
  long cg_iterations() const { return cg_iterations_; }
  // CG steps taken from a recorded path after a rejection (ReplayPcg).
  long replayed_steps() const { return replayed_work_ / 2; }
  // Work so far in Hessian-vector products: products, preconditioner
  // applications (about one product each on the IK relaxations) and
  // preconditioner set-ups (about 25 products each, measured 160 us against
  // 7 us on the IK hand).
  // Replayed CG steps (ReplayPcg) count as the products and applications
  // they stand in for, so that decisions based on this balance (the
  // Newton-KKT polish, Amortized) do not depend on the replay.
  double work() const {
    return static_cast<double>(cg_iterations_ + preconditioner_applies_ +
                               replayed_work_) +
           25.0 * static_cast<double>(preconditioner_setups_);
  }
  void ResetRadius() { radius_ = 0.0; }
  // Preconditioner set-ups so far, and whether the current one is dense.
  long preconditioner_setups() const { return preconditioner_setups_; }
  bool preconditioner_dense() const { return preconditioner_.dense(); }

 private:
  // Steihaug-Toint CG on Hess eta = -g within the radius (at most
  // min(num_vars, 500) steps, relative residual max(cg_relative_tolerance,
  // min(|g|, 0.1))); heta = Hess eta.
  void TruncatedCg(const Eigen::VectorXd& g, Eigen::VectorXd* eta,
                   Eigen::VectorXd* heta);
  // The same with the preconditioner M (PenaltyPreconditioner, formed by
  // the caller) and the trust region in the M-norm (Steihaug-Toint with the
  // M-norm recurrences); x is the current iterate. Returns ||eta||_M^2.
  double TruncatedPcg(const Eigen::VectorXd& x, const Eigen::VectorXd& g,
                      Eigen::VectorXd* eta, Eigen::VectorXd* heta);
  // After a rejected step (same x, g, Hessian and M, a smaller radius) the
  // preconditioned CG would take the same steps up to the new boundary:
  // TruncatedPcg records them (up to kMaxReplaySteps) and ReplayPcg cuts
  // the recorded path at the current radius without a Hessian-vector
  // product. Returns ||eta||_M^2, the same value and eta as TruncatedPcg.
  double ReplayPcg(Eigen::VectorXd* eta, Eigen::VectorXd* heta);

  // The work since the last preconditioner set-up (Hessian-vector products
  // and applications, at an estimate of the flops of one product) is at
  // least that of the set-up (PenaltyPreconditioner::setup_flops): only
  // then is a refresh due after preconditioner_refresh steps, and only then
  // is it formed anew in a new solve. On the IK relaxations a set-up costs
  // a few products (always amortized: unchanged behaviour); on theta2 the
  // dense factorisation of m = 497 costs ~600 (it was 30% of the solve with
  // a set-up every 3 steps and every solve).
  bool Amortized() const;
  // Flops of one Hessian-vector product (an estimate, Amortized).
  double ProductFlops() const;
  // When to re-form a dense factor (Sec. 7.10): kept across steps, solves
  // and sigma changes until the work of the last preconditioned CG (its
  // products and applications) is at least the average work per CG since
  // the set-up, the set-up included (setup_flops in products): the renewal
  // rule that minimises the average cost per step when the CG steps grow
  // with the factor's age and sigma. A sparse factor (cheap) keeps the
  // rules of Minimize.
  bool RenewalDue() const;

  const Model& model_;
  TrustRegionOptions options_;
  AugmentedLagrangianHessian hessian_;
  PenaltyPreconditioner preconditioner_;
  double radius_ = 0.0;
  long cg_iterations_ = 0;
  long preconditioner_applies_ = 0, preconditioner_setups_ = 0;
  bool prec_valid_ = false;
  // Set once an unpreconditioned CG reached preconditioner_min_cg_iterations;
  // stays set for the life of the solver (one sdp::Solver::Solve).
  bool prec_wanted_ = false;
  int prec_age_ = 0;  // accepted steps since the preconditioner was formed
  double prec_sigma_ = 0.0;
  // Ranks (num_vars) and work (products + applications) at the last set-up.
  int x_prec_size_ = -1;
  long work_at_setup_ = 0;
  // For RenewalDue: products + applications at the last set-up, the
  // preconditioned CG runs since (replays not counted) and the work of the
  // last one.
  long real_work_at_setup_ = 0, pcg_runs_ = 0, last_pcg_work_ = 0;
  // The recorded CG steps of the last TruncatedPcg (ReplayPcg): per step
  // its direction, Hess direction, and the scalars of the boundary test.
  struct CgStep {
    double kappa, alpha, e_pe, e_pd, d_pd;
  };
  std::vector<CgStep> cg_steps_;
  std::vector<Eigen::VectorXd> cg_d_, cg_hd_;
  bool replay_valid_ = false;
  double replay_radius_ = 0.0;
  long replayed_work_ = 0;
  // Stall test state (Minimize).
  double window_start_ = 0.0, window_best_ = 0.0, window_f_ = 0.0;
  double f_start_ = 0.0;
  Eigen::VectorXd eta_try_, r_, dlt_, hd_, z_;  // CG scratch
};

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_TRUST_REGION_H_
