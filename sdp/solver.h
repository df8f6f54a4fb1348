// Burer-Monteiro SDP solver with a Riemannian staircase and a dual
// certificate (docs/sdp_solver.md; design: ../shared/docs/sdp_design.md
// Sec. 3).
//
// Each PSD block is factored X_k = Y_k Y_k^T with Y_k of size n_k x r_k
// (eq. 3); a diagonal (LP) block is x_k = Y_k .^ 2 with Y_k of size n_k x 1.
// Identity sub-blocks (and fixed diagonal entries, including every SDPA
// constraint of the form a * X_jj = b) are kept exactly by the factor's
// manifold: the rows Y_I satisfy Y_I Y_I^T = t I (sphere for one row, scaled
// Stiefel for several; a block with all diagonal entries fixed is the
// oblique manifold). All other constraints go into an augmented Lagrangian
// (eq. 4)
//
//   L(Y; y, sigma) = <C, X> - y^T (A(X) - b) + sigma/2 ||A(X) - b||^2,
//
// minimised over the manifold by Riemannian L-BFGS; y <- y - sigma (A(X) - b)
// after each inner solve. At a stationary point the certificate
// S = C - sum_i y_i A_i - sum_g E_g Lambda_g E_g^T (eq. 6) is formed per
// block; lambda_min(S_k) >= -tol proves optimality, otherwise the rank of
// the offending blocks is raised and the iterate escapes along the most
// negative eigenvector (eq. 7). The dual bound (eq. 8) is b^T y corrected by
// lambda_min times a trace bound when one is implied by the constraints, and
// is therefore a valid bound whenever it is finite, also after early
// termination.
//
// Usage:
//   sdp::Solver::Options options;
//   sdp::Solution solution;          // empty: cold start
//   sdp::Solver::Summary summary;
//   sdp::Solver::Solve(options, problem, &solution, &summary);
//   if (summary.IsSolutionUsable()) { ... solution.factors[k] ... }
//   // Next, slightly changed problem (same structure): warm start.
//   sdp::Solver::Solve(options, problem2, &solution, &summary);
//   // Many problems with the same constraints and new objectives (an IK
//   // relaxation per frame): a caller-owned cache compiles the constraints
//   // once (summary.compiled_from_cache says when it did).
//   sdp::Solver::Cache cache;
//   sdp::Solver::Solve(options, problem3, &solution, &summary, &cache);
//
// Sign convention for y and S follows the problem's sense: for kMinimize
// S = C - sum y_i A_i >= 0 and b^T y <= optimum; for kMaximize (SDPA files)
// S = sum y_i A_i - C >= 0 and b^T y >= optimum (y is SDPA's x).
#ifndef CERES_IK_SDP_SOLVER_H_
#define CERES_IK_SDP_SOLVER_H_

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "sdp/iteration_callback.h"
#include "sdp/problem.h"
#include "sdp/solution.h"

namespace ceres_ik {
namespace sdp {

enum class InnerSolverType {
  // L-BFGS when every constraint is kept by the manifold (no augmented
  // Lagrangian: max-cut-like problems, 3-5x faster there, measured on
  // SDPLIB mcp*), trust region otherwise (L-BFGS needs > 10x more
  // iterations on theta*).
  kAutomatic,
  kTrustRegion,  // Riemannian trust region, truncated CG, exact Hessian
  kLbfgs,        // Riemannian L-BFGS with Armijo backtracking
};
const char* InnerSolverTypeToString(InnerSolverType type);

// How the general linear constraints are handled (docs/sdp_solver.md Sec.
// 3.4).
enum class ConstraintMethod {
  // The manifold where it applies (every block free rows or a trace
  // sphere, no other row groups, no a^T Y = 0, no boundary constraint) and
  // m <= manifold_max_constraints (each trust-region step factorises the
  // dense m x m Gram matrix: theta1, m = 103, 120 -> 20 ms; theta2,
  // m = 497, 140 -> 237 ms), the augmented Lagrangian otherwise. Blocks
  // with identity groups (sphere rows, Stiefel groups: the IK relaxations)
  // are supported by kManifold but not chosen here: the IK exports fail
  // LICQ on M (docs/sdp_solver.md Sec. 7.7).
  kAutomatic,
  kAugmentedLagrangian,  // eq. (4): penalty and multiplier updates
  // All constraints on the factor manifold, {Y : A(Y Y^T) = b}, where the
  // structure allows it (free rows, identity groups of any size or one
  // trace sphere per block, no a^T Y = 0, no boundary constraint,
  // m <= 1000);
  // falls back to the augmented Lagrangian where J J^T is singular or
  // ill-conditioned (LICQ fails) at an iterate.
  kManifold,
};
const char* ConstraintMethodToString(ConstraintMethod method);

enum class TerminationType {
  kConvergence,       // certificate, gap and feasibility within tolerance
  kNoConvergence,     // iteration / time / rank limit reached first
  kNumericalFailure,  // NaN or a line search that could not make progress
  kInvalidProblem,    // Problem::Validate or Options::IsValid failed
  kUserSuccess,       // an IterationCallback returned kTerminateSuccessfully
  kUserFailure,       // an IterationCallback returned kAbort
  // The constraints have no feasible point, proven by a Farkas certificate
  // (Summary::farkas_bound > 0; docs/sdp_solver.md Sec. 4.1).
  kPrimalInfeasible,
};
const char* TerminationTypeToString(TerminationType type);
bool StringToTerminationType(const std::string& s, TerminationType* type);

class Solver {
 public:
  struct Options {
    // Relative primal infeasibility ||A(X) - b|| / (1 + ||b||) accepted at
    // convergence (A includes the auto-detected fixed diagonals; identity
    // sub-blocks are kept exactly).
    double feasibility_tolerance = 1e-8;
    // Relative duality gap |p - d| / (1 + |p| + |d|) with d the corrected
    // dual bound (eq. 8) accepted at convergence.
    double gap_tolerance = 1e-8;
    // lambda_min(S_k) >= -certificate_tolerance * (1 + ||C||_max) counts as
    // PSD (the rank is then not raised).
    double certificate_tolerance = 1e-7;
    // Inner L-BFGS stops when the Riemannian gradient norm of the scaled
    // Lagrangian is below this (relative to 1 + |L|) ...
    double gradient_tolerance = 1e-9;
    // ... or after this many iterations per inner solve.
    int max_inner_iterations = 5000;
    // Inner solver for the augmented Lagrangian subproblems.
    InnerSolverType inner_solver = InnerSolverType::kAutomatic;
    // L-BFGS memory.
    int lbfgs_memory = 8;
    // General constraints: augmented Lagrangian or on the manifold
    // (docs/sdp_solver.md Sec. 3.4), and the largest m for which
    // kAutomatic picks the manifold.
    ConstraintMethod constraint_method = ConstraintMethod::kAutomatic;
    int manifold_max_constraints = 200;
    // Trust region (docs/sdp_solver.md Sec. 3.3): truncated CG
    // preconditioned by M = I + (sigma / c) J_t^T J_t (the penalty part of
    // the Hessian, J_t the tangent-projected constraint Jacobian, applied
    // by a sparse (dense when it fills) Cholesky factorisation of
    // c / sigma I + J_t J_t^T), with c = preconditioner_curvature * the RMS
    // eigenvalue of 2 S_lambda; not used when J_t is much denser than the
    // data (a large block with a^T Y = 0; on a trace sphere the rows of J
    // are used unprojected). Formed anew after preconditioner_refresh
    // accepted steps and when sigma changes.
    bool preconditioner = true;
    double preconditioner_curvature = 0.3;
    int preconditioner_refresh = 3;
    // The preconditioner is first formed once an unpreconditioned truncated
    // CG needed at least this many iterations (0: from the first step). One
    // set-up costs about 25 Hessian-vector products. SDP-IK sets 25: its
    // exact-fit relaxations are well conditioned in the 4-16 inner
    // iterations after which it stops them (hand SDP stage 1.6 -> 0.5 ms);
    // as a default 25 made gpp100 2x and truss3 1.5x slower.
    int preconditioner_min_cg_iterations = 0;
    // Truncated CG of the trust region stops at a relative residual of
    // max(cg_relative_tolerance, min(|grad|, 0.1)) (the superlinear target
    // min(|grad|, 0.1) alone ran CG to its cap once |grad| was small).
    double cg_relative_tolerance = 0.05;
    // A preconditioned trust-region inner solve also stops when, checked
    // every stall_window steps (0: never), its best gradient norm did not
    // halve over the last window and L fell by less than stall_fraction of
    // its decrease in this solve (then the multipliers are updated as
    // usual; such a solve does not count as converged for the saddle test).
    int stall_window = 20;
    double stall_fraction = 0.05;
    // Outer (multiplier update) iterations per staircase level.
    int max_outer_iterations = 200;
    // Total inner iterations over the whole solve.
    int max_iterations = 200000;
    // Wall-clock limit in seconds (> 0). The default, infinity, sets none:
    // then every result is decided by the input, the options and the
    // iteration limits above (max_inner_iterations, max_outer_iterations,
    // max_iterations), and is the same on a busy machine. With a finite
    // limit that ends the solve, the best iterate seen is reported (the
    // last one within the feasibility tolerance, else the least
    // infeasible), not the last.
    double max_time_seconds = std::numeric_limits<double>::infinity();
    // Initial rank of every PSD block; 0 = automatic: p + 2 for a block
    // whose rows are all in identity groups (a Stiefel product, p the
    // largest group size), else the smallest r with r (r + 1) / 2 > m_k
    // (Barvinok-Pataki, m_k the constraints touching block k), capped at
    // n_k and at 2 * sqrt(n_k) + 2 for speed.
    int initial_rank = 0;
    // Staircase: rank increase per level for blocks whose certificate fails.
    int rank_increment = 1;
    // Maximum rank (0 = block size).
    int max_rank = 0;
    // Initial penalty sigma of the scaled problem (0 = automatic), its
    // growth factor when the infeasibility stalls, and its cap.
    double initial_penalty = 0.0;
    double penalty_growth = 4.0;
    double max_penalty = 1e10;
    // Start from Solution::factors/y when they match the problem's sizes.
    bool warm_start = true;
    // Seed of the random initial factors (deterministic for a seed).
    unsigned int seed = 1;
    // Boundary constraints (docs/sdp_solver.md Sec. 3.1): <A, X> = b with A
    // a rank-one coupling u v^T of two identity groups P, Q and b the
    // largest value <A, X> takes on the manifold, i.e. Y_P^T u = Y_Q^T v
    // (a hinge axis shared by two rotations). Their gradient vanishes on the
    // feasible set, so the plain augmented Lagrangian stalls; instead they
    // get the multiplier max(y, boundary_multiplier) (scaled units, any
    // y >= y* is dual optimal for them) and a vector multiplier for the
    // linear constraint Y_P^T u - Y_Q^T v = 0. 0 disables the detection.
    double boundary_multiplier = 10.0;
    // Newton-KKT polish (docs/sdp_solver.md Sec. 3.2): once the relative
    // infeasibility of an augmented-Lagrangian iterate is below
    // kkt_newton_infeasibility, Newton's method on the KKT system of the
    // factored problem (dense; variables + ALM constraints <= 800, at most
    // as much time as the rest of the solve) is tried
    // for up to max_kkt_iterations steps; its iterate is kept only when it
    // converges, and the threshold drops 10x after a refused attempt.
    bool kkt_newton = true;
    double kkt_newton_infeasibility = 1e-3;
    int max_kkt_iterations = 30;
    // PSD blocks up to this size use the dense eigensolver for lambda_min
    // (a transient n x n matrix). Lanczos on the clustered spectrum of S at
    // a low-rank optimum (rank(X) eigenvalues ~0) was 30x slower for
    // n = 161 (arch0: 1.66 s vs 51 ms of certificates per solve).
    int dense_eigen_max_size = 200;
    // 0: silent; 1: one VLOG(1)-equivalent line per level; 2: per outer
    // iteration. Messages go to glog at INFO.
    int verbosity = 0;
    // Called in order after every outer iteration that does not end the
    // solve (iteration_callback.h); the first that does not return
    // kContinue stops the solve (kUserSuccess / kUserFailure). Not owned,
    // must not be null. Empty: no per-iteration cost.
    std::vector<IterationCallback*> callbacks;
    // Also call them after every N-th inner iteration (counted over the
    // solve); 0 = only after outer iterations.
    int callback_inner_interval = 0;
    // Form the certificate and bound at the point where a callback stopped
    // the solve. false: skip it (Summary::min_eigenvalues then stays empty
    // and dual_bound is the best bound formed before the stop, or -+inf),
    // for callers that certify by other means, e.g. an exact fit of a sum of
    // squares certified by 0 (SDP-IK: the dense eigensolver of that
    // certificate was 15% of a noise-free hand solve).
    bool certify_after_callback_stop = true;

    bool IsValid(std::string* error) const;
  };

  // One staircase level.
  struct LevelSummary {
    std::vector<int> ranks;  // r_k of PSD blocks (1 for diagonal blocks)
    double primal_objective = 0.0;
    double dual_bound = 0.0;
    double infeasibility = 0.0;
    double min_eigenvalue = 0.0;  // min over blocks of lambda_min(S_k)
    int outer_iterations = 0;
    int inner_iterations = 0;
    double time_seconds = 0.0;
  };

  struct Summary {
    TerminationType termination_type = TerminationType::kInvalidProblem;
    std::string message = "Solve not called";
    Sense sense = Sense::kMinimize;
    // <C, X> in the problem's sense.
    double primal_objective = 0.0;
    // Rigorous bound (lower for kMinimize, upper for kMaximize), the
    // tightest of every certificate formed during the solve (each is valid
    // by weak duality); +-infinity when no finite bound can be certified (a
    // negative lambda_min and no trace bound implied by the constraints).
    double dual_bound = 0.0;
    // |primal_objective - dual_bound| / (1 + |primal| + |dual|).
    double relative_gap = 0.0;
    // ||A(X) - b|| / (1 + ||b||), all m constraints and identity sub-blocks.
    double primal_infeasibility = 0.0;
    // lambda_min(S_k) per block and the trace bound used for the correction
    // (infinity when none).
    std::vector<double> min_eigenvalues;
    double trace_bound = 0.0;
    // Where the solve ended infeasible: the rigorous lower bound on
    // min <0, X> over the constraints at the best unit-norm Farkas direction
    // y (scaled constraint units); > 0 (kPrimalInfeasible) proves there is
    // no feasible X. -inf where no test ran or it gave no bound.
    double farkas_bound = -std::numeric_limits<double>::infinity();
    std::vector<int> final_ranks;
    std::vector<LevelSummary> levels;
    int outer_iterations = 0;
    int inner_iterations = 0;
    int kkt_iterations = 0;  // Newton-KKT steps (Sec. 3.2)
    // Truncated-CG steps (Hessian-vector products) of the trust region.
    long cg_iterations = 0;
    double total_time_seconds = 0.0;
    double certificate_time_seconds = 0.0;
    int num_blocks = 0;
    int num_constraints = 0;           // m as given
    int num_manifold_constraints = 0;  // handled by the manifold
    // The solve started with every constraint on the manifold (Sec. 3.4),
    // and it fell back to the augmented Lagrangian (LICQ failed).
    bool constraints_on_manifold = false;
    bool manifold_fallback = false;
    bool warm_started = false;
    // The constraints came compiled from a Solver::Cache.
    bool compiled_from_cache = false;

    std::string BriefReport() const;
    std::string FullReport() const;
    // kConvergence, kNoConvergence or kUserSuccess (as in Ceres).
    bool IsSolutionUsable() const;
  };

  // Caller-owned data kept between solves (the model / data split of
  // Pinocchio): the compiled form of the last problem solved with it. A
  // solve whose problem has the same constraints (Problem::
  // HasSameConstraints, checked in O(nnz)) and an objective of the same
  // sparsity pattern recompiles only the objective, with bit-for-bit the
  // same result as without the cache. One cache per thread; it holds no
  // reference to the problem.
  class Cache {
   public:
    Cache();
    ~Cache();
    // A copy starts empty (the cache is scratch, so that its owners, e.g.
    // SdpIkProblem, stay copyable).
    Cache(const Cache&);
    Cache& operator=(const Cache&);
    Cache(Cache&&) noexcept;
    Cache& operator=(Cache&&) noexcept;
    // Forgets the compiled problem (the next solve compiles in full).
    void Clear();

    struct Impl;  // solver.cc

   private:
    friend class Solver;
    std::unique_ptr<Impl> impl_;
  };

  static void Solve(const Options& options, const Problem& problem,
                    Solution* solution, Summary* summary);
  // The same, reusing and updating `cache` (may be null).
  static void Solve(const Options& options, const Problem& problem,
                    Solution* solution, Summary* summary, Cache* cache);
};

}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_SOLVER_H_
