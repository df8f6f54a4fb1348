// Solver::Solve: the Riemannian staircase around the augmented Lagrangian
// (docs/sdp_solver.md Sec. 3-4). One solve, top to bottom (SolveRun::Run):
//
//   compile the problem (internal::Model)
//   -> initial ranks, factors and multipliers (cold start or warm start)
//   -> staircase levels (RunLevel), each a sequence of outer iterations
//      (OuterIteration): inner solve of L(Y; y, sigma), multiplier update,
//      Newton-KKT polish, early saddle check, certificate
//   -> at a saddle: raise the ranks and step along the most negative
//      eigenvector of S (EscapeSaddle), next level
//   -> where feasibility is out of reach: a Farkas certificate of primal
//      infeasibility (ProvedInfeasible)
//   -> final certificate and bound, Summary and Solution in user units.
//
// The pieces live in sdp/internal/: model (compiled problem, scaling),
// manifold, augmented_lagrangian, inner solvers (lbfgs, trust_region),
// gradient_polish, kkt_newton, certificate, infeasibility.
#include "sdp/solver.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "sdp/eigensolver.h"
#include "sdp/internal/certificate.h"
#include "sdp/internal/clock.h"
#include "sdp/internal/constrained_manifold.h"
#include "sdp/internal/dual_correction.h"
#include "sdp/internal/format.h"
#include "sdp/internal/gradient_polish.h"
#include "sdp/internal/infeasibility.h"
#include "sdp/internal/inner_solver.h"
#include "sdp/internal/kkt_newton.h"
#include "sdp/internal/lbfgs.h"
#include "sdp/internal/logging.h"
#include "sdp/internal/model.h"
#include "sdp/internal/trust_region.h"

namespace ceres_ik {
namespace sdp {

// Solver::Cache's contents: the constraints the model was compiled from
// (objective cleared) and the model.
struct Solver::Cache::Impl {
  bool valid = false;
  bool boundary = false;
  Problem constraints;
  internal::Model model;
};

namespace {

using SolverCacheData = Solver::Cache::Impl;
using internal::Block;
using internal::Certificate;
using internal::Clock;
using internal::ComputeCertificate;
using internal::FormatRanks;
using internal::Group;
using internal::GroupMultipliers;
using internal::InnerResult;
using internal::InnerSolver;
using internal::KktNewtonSolver;
using internal::KktResult;
using internal::LbfgsSolver;
using internal::Model;
using internal::PolishByGradient;
using internal::RowMatrix;
using internal::Seconds;
using internal::SlackMatrix;
using internal::TrustRegionSolver;

constexpr int kMaxBoundaryRaises = 6;
// Early saddle detection (OuterIteration): relative infeasibility below
// which the certificate is formed after every outer iteration, and the
// multiple of the certificate tolerance that lambda_min must fall below.
constexpr double kEarlyEscapeInfeasibility = 1e-5;
constexpr double kEarlyEscapeFactor = 1e3;
// |<C, X>| (user units) below which a problem with C >= 0 is left to the
// trivial dual instead of the Newton-KKT polish.
constexpr double kTrivialObjective = 1e-6;
// Cost of one Hessian-vector product per factor variable (flops; ~6 us for
// the 266 variables of the IK hand, i.e. 25-45 flops per variable here).
constexpr double kHessianFlopsPerVariable = 30.0;
constexpr int kEarlyEscapeHits = 1;
// ... and only after this many multiplier updates at the level: at outer
// iteration 0 the multipliers are still far off (body_end_noisy_3:
// lambda_min -4.7e-4 at infeasibility 4e-6 at a point that was optimal at
// rank 6, and the staircase went up to rank 48).
constexpr int kEarlyEscapeMinOuter = 2;
// At most this many columns per staircase level from the count of negative
// eigenvalues (EscapeSaddle).
constexpr int kMaxRankStep = 4;
// Saddle escapes inside a block already at its maximal rank or with a
// rank-deficient factor, per solve.
constexpr int kMaxInPlaceEscapes = 10;
// Relative singular value of Y_k below which the factor counts as rank
// deficient (SolveRun::RankDeficient). theta1 at rank 14 (optimum rank 7):
// sigma_8.. / sigma_1 = 1e-6 .. 1e-16 at every early saddle test, which
// climbed to rank 17-18 for nothing; the IK Gram factors at their true
// saddles: >= 0.2 (the full-rank 4 x 4 cut blocks are rank deficient).
constexpr double kRankDeficientRatio = 1e-4;
// Certificate polish (PolishCertificate): rounds of the dual correction,
// the margin it lifts negative eigenvalues to (times |lambda_min|), and the
// Gauss-Newton steps of the feasibility restoration.
constexpr int kDualCorrectionRounds = 3;
constexpr double kDualCorrectionMargin = 0.01;
constexpr int kRestoreSteps = 3;
// ... tried only while lambda_min >= kPolishFactor * (-tol) (hinf1, hinf2:
// -2.5 tol), at most kMaxFailedPolishes times per staircase level.
constexpr double kPolishFactor = 10.0;
// Penalty (scaled units) of the augmented Lagrangian after a LICQ fallback
// from the manifold (SolveRun::ManifoldIteration).
constexpr double kFallbackPenalty = 1000.0;
constexpr int kMaxFailedPolishes = 2;
// A Farkas bound must exceed this times (1 + ||b||), scaled units, and the
// feasibility tolerance, to prove infeasibility (ProvedInfeasible).
constexpr double kFarkasMargin = 1e-8;

// Initial rank of a block whose rows are all in identity groups of size
// >= 2 (a Stiefel product, e.g. rotation synchronisation, SE-Sync): p + 2
// for the largest group size p; 0 for other blocks. St(p, p) = O(p) has
// two components, p + 1 connects them, p + 2 leaves room for the staircase
// not to be needed in the common (tight) case.
int StiefelProductRank(const Block& b) {
  if (b.diagonal || b.groups.empty()) return 0;
  int covered = 0, p = 0;
  for (const Group& g : b.groups) {
    if (g.trace || g.size < 2) return 0;
    covered += g.size;
    p = std::max(p, g.size);
  }
  if (covered != b.n) return 0;
  return std::min(b.n, p + 2);
}

internal::TrustRegionOptions TrustRegionSettings(
    const Solver::Options& options) {
  internal::TrustRegionOptions tr;
  tr.preconditioner = options.preconditioner;
  tr.preconditioner_curvature = options.preconditioner_curvature;
  tr.preconditioner_refresh = options.preconditioner_refresh;
  tr.preconditioner_min_cg_iterations =
      options.preconditioner_min_cg_iterations;
  tr.stall_window = options.stall_window;
  tr.stall_fraction = options.stall_fraction;
  tr.cg_relative_tolerance = options.cg_relative_tolerance;
  return tr;
}

// How an outer iteration (and with it a staircase level) ended.
enum class Step {
  kContinue,  // next outer iteration
  kSaddle,    // the level ends at a saddle: climb the staircase
  kStop,      // the solve ends (converged, a limit, a failure)
};

// The state of one Solver::Solve call; see the file comment for the order
// of the steps. Scaled units inside (Model), user units in the Summary and
// Solution.
class SolveRun {
 public:
  SolveRun(const Solver::Options& options, const Problem& problem,
           Solution* solution, Solver::Summary* summary, SolverCacheData* cache)
      : options_(options),
        problem_(problem),
        solution_(solution),
        summary_(summary),
        t0_(Clock::now()),
        cache_(cache),
        model_(cache != nullptr ? cache->model : own_model_),
        lbfgs_(model_, options.lbfgs_memory),
        trust_region_(model_, TrustRegionSettings(options)),
        kkt_(model_, options.verbosity),
        constrained_(model_) {}

  void Run();

 private:
  // Validates the options and compiles the problem; false (Summary filled)
  // when either is invalid.
  bool Compile();
  // Ranks and factors x from Solution (warm start) or random (cold start),
  // then multipliers y and the penalty sigma.
  bool WarmStartUsable() const;
  void InitialRanks(bool warm);
  void InitialFactors(bool warm);
  void InitialMultipliers(bool warm);
  // Tolerances, the trivial-dual test of C and the inner solver choice.
  void PrepareLoop();

  // One staircase level at fixed ranks; appends its LevelSummary.
  Step RunLevel();
  Step OuterIteration(int outer, double* prev_infeas,
                      Solver::LevelSummary* level);
  // The same with every constraint on the manifold (Sec. 3.4): a trust
  // region on {Y : A(Y Y^T) = b} to the level's tolerance, its
  // least-squares multipliers, the certificate. Falls back to the
  // augmented Lagrangian (manifold_ = false) when LICQ fails.
  Step ManifoldIteration(int budget, Solver::LevelSummary* level);
  // Whether the solve starts on the manifold path (Options::
  // constraint_method, the structure and the automatic rule).
  bool UseManifold() const;
  // Newton-KKT polish (docs/sdp_solver.md Sec. 3.2) at the current ALM
  // iterate when it is close enough; true when it converged (and was
  // adopted), with *y_alt the least-squares multipliers.
  bool TryKktPolish(bool trivially_certified, Eigen::VectorXd* y_alt);
  // Early saddle detection: true when lambda_min(S) is clearly negative.
  bool EarlySaddle(int outer, bool kkt_converged, bool trivially_certified);
  // The certificate at a feasible point: kStop when it holds, kSaddle when
  // it fails at a point solved to the level's tolerance, else kContinue
  // with a tightened inner tolerance.
  Step CheckCertificate(double tol, bool inner_converged, bool kkt_converged,
                        const Eigen::VectorXd& y_alt);
  void RecordLevel(Solver::LevelSummary* level, Clock::time_point level_start);
  // Farkas test (Sec. 4.1) at the current iterate along -r and y: true, with
  // termination kPrimalInfeasible, when it proves the constraints empty.
  bool ProvedInfeasible();
  std::unique_ptr<internal::InfeasibilityTest> infeasibility_test_;
  double farkas_bound_ = -std::numeric_limits<double>::infinity();

  // Eq. (7): raises the rank of every block whose certificate fails and
  // steps along its most negative eigenvector; false when no block can
  // grow (rank limit).
  bool EscapeSaddle();
  int MaxRank(int k) const;
  // sigma_min(Y_k) < kRankDeficientRatio sigma_max(Y_k) for a PSD block. A
  // second-order critical point with a rank-deficient factor is optimal
  // (Journee et al. 2010, Boumal et al. 2016), so a negative lambda_min(S_k)
  // there means the level has not converged or, at a first-order point,
  // that a descent direction v z^T (z a null direction of Y_k) exists at
  // the current rank: raising the rank is not needed.
  bool RankDeficient(int k) const;

  // Certificate polish near a certificate (internal/dual_correction.h):
  // up to kDualCorrectionRounds dual corrections at (x_, y_); then, if
  // needed, the same at the feasibility-restored x_. True when one
  // certifies (cert_, y_ and possibly x_ adopted); otherwise the state is
  // unchanged except best_bound_.
  bool PolishCertificate(double lmin_tol);
  // At convergence: where the objective's first-order error |y^T h| is
  // above 0.1 of the gap tolerance (a steep value function, hinf1:
  // multipliers ~1e4, the ALM objective 2.032685 at infeasibility 1e-9,
  // above the bound 2.032643), the feasibility-restored point is returned
  // instead when the gap still holds there.
  void RestoreIfSteep();
  // |y^T (A(X) - b)| relative as the gap: the first-order error of the
  // objective at an infeasible X.
  double ObjectiveError() const;
  bool CorrectedCertificate(double lmin_tol);
  // The certificate at (x_, y) (ComputeCertificate); its bound, valid
  // whatever y is (eq. 8a), updates best_bound_.
  Certificate Certify(const Eigen::VectorXd& y,
                      bool zero_group_multipliers = false);
  // The best rigorous bound so far and cert_'s, whichever is tighter.
  double BestBound() const { return std::max(best_bound_, cert_.dual_bound); }

  // Objective, residual A(X) - b and relative infeasibility at x_.
  void UpdatePrimal();
  double UserInfeasibility(const Eigen::VectorXd& residual) const;
  double RelativeGap(double dual) const;

  // The best iterate seen, for a solve stopped by the iteration or time
  // limit (Options::max_iterations, max_time_seconds): the last iterate
  // within the feasibility tolerance, else the least infeasible one. A stop
  // right after a staircase step would otherwise report the perturbed
  // start of the new level (arch0 at its time limit: infeasibility 1.62,
  // although an earlier level had reached 6.3e-7).
  struct Snapshot {
    bool valid = false;
    Eigen::VectorXd x, y;
    std::vector<int> ranks;
    double sigma = 0.0;
    double infeasibility = std::numeric_limits<double>::infinity();
    int outer_iterations = 0;
  };
  // After an outer iteration: records (x_, y_, ranks, sigma_) when it is the
  // best so far.
  void KeepIfBest();
  // At a limit stop: returns to the best iterate when the last one is
  // outside the feasibility tolerance and the best is less infeasible.
  void RestoreBest();
  Snapshot best_;
  bool limit_stop_ = false;

  // The certificate at the final point if none was formed, then the
  // Summary and the Solution in user units.
  void FinalCertificate();
  void FillSummary();
  void FillSolution();
  // Factors x and the multipliers y_ in user units (FillSolution and the
  // `current` of the callbacks).
  void UserSolution(const Eigen::VectorXd& x, Solution* out) const;

  // Iteration callbacks (iteration_callback.h) at the iterate x (x_ after an
  // outer iteration, the inner iterate otherwise); true when one asked to
  // stop (termination_, message_ set).
  bool InvokeCallbacks(bool outer_step, const Eigen::VectorXd& x);
  // Calls InvokeCallbacks every callback_inner_interval inner iterations.
  class InnerCallbacks : public internal::InnerObserver {
   public:
    explicit InnerCallbacks(SolveRun* run) : run_(run) {}
    bool Continue(int iterations, const Eigen::VectorXd& x) override;

   private:
    SolveRun* run_;
  };

  const Solver::Options& options_;
  const Problem& problem_;
  Solution* solution_;
  Solver::Summary* summary_;
  const Clock::time_point t0_;
  Clock::time_point deadline_;
  int num_blocks_ = 0;
  int num_constraints_ = 0;

  // The compiled problem: the cache's when there is one, else own_model_.
  SolverCacheData* cache_;
  Model own_model_;
  Model& model_;
  LbfgsSolver lbfgs_;
  TrustRegionSolver trust_region_;
  KktNewtonSolver kkt_;
  internal::ConstrainedManifoldSolver constrained_;
  bool manifold_ = false;  // the constraints are on the manifold now
  InnerSolver* inner_ = nullptr;
  MinEigenOptions eig_options_;

  Eigen::VectorXd x_;  // factors, scaled
  Eigen::VectorXd y_;  // ALM multipliers, scaled
  double sigma_ = 0.0;
  double initial_sigma_ = 0.0;

  // Tolerances in scaled units.
  double cert_tol_ = 0.0;      // certificate tolerance (times c_scale)
  double kkt_feas_tol_ = 0.0;  // ||h|| with user infeasibility <= 0.1 tol
  // C >= 0 on every block: the trivial dual (0, 0) bounds the optimum by 0.
  // Formed on first use (a dense eigensolver per block: 9% of an SDP-IK
  // hand solve that a callback stops after a few inner iterations).
  bool CIsPsd();
  int c_is_psd_ = -1;  // -1: not yet formed, else 0 / 1

  // ALM infeasibility below which the Newton-KKT polish is tried; lowered
  // 10x after each refused attempt, reset per staircase level.
  double kkt_next_try_ = 0.0;
  bool kkt_off_ = false;
  double kkt_flops_ = 0.0;                 // work of the polish so far
  Eigen::VectorXd x_pre_kkt_, y_pre_kkt_;  // the ALM iterate before a polish
  int in_place_escapes_ = 0;
  int early_hits_ = 0;
  int failed_polishes_ = 0;  // PolishCertificate failures at this level

  Certificate cert_;
  // Tightest bound of every certificate formed (scaled, minimisation form):
  // each is rigorous (weak duality), so the Summary reports the best one
  // (hinf2: the dual-corrected multipliers give a finite bound at some
  // outer iterations, the final ALM ones none).
  double best_bound_ = -std::numeric_limits<double>::infinity();
  Eigen::VectorXd residual_;
  double primal_ = 0.0;
  double infeas_ = std::numeric_limits<double>::infinity();
  TerminationType termination_ = TerminationType::kNoConvergence;
  std::string message_;
  bool done_ = false;
  double certificate_time_ = 0.0;
  double grad_tol_level_ = 0.0;
  // Set when the trivial dual (y, Lambda) = (0, 0) certified.
  bool zero_group_multipliers_ = false;
  // Inner tolerance follows the infeasibility (loose early, tight late) and
  // carries over staircase levels.
  double inner_tol_ = 1e-3;
  // cert_ was formed at the current (x_, y_).
  bool cert_current_ = false;
  // Summary::inner_iterations before the running inner solve.
  int inner_before_ = 0;
  InnerCallbacks inner_callbacks_{this};
};

void SolveRun::Run() {
  if (!Compile()) return;
  const bool warm = WarmStartUsable();
  InitialRanks(warm);
  InitialFactors(warm);
  InitialMultipliers(warm);
  PrepareLoop();
  while (!done_) {
    const Step end = RunLevel();
    if (done_) break;
    if (end != Step::kSaddle) {
      message_ = "outer iteration limit reached at a staircase level";
      break;
    }
    if (!EscapeSaddle()) {
      message_ = "rank limit reached with lambda_min(S) < -tol";
      break;
    }
  }
  if (limit_stop_ && termination_ == TerminationType::kNoConvergence) {
    RestoreBest();
  }
  if (termination_ == TerminationType::kNoConvergence) ProvedInfeasible();
  FinalCertificate();
  FillSummary();
  FillSolution();
  summary_->total_time_seconds = Seconds(t0_, Clock::now());
}

bool SolveRun::Compile() {
  *summary_ = Solver::Summary();
  summary_->sense = problem_.sense();
  summary_->num_blocks = problem_.num_blocks();
  summary_->num_constraints = problem_.num_constraints();
  std::string error;
  if (!options_.IsValid(&error)) {
    summary_->termination_type = TerminationType::kInvalidProblem;
    summary_->message = error;
    return false;
  }
  const bool boundary = options_.boundary_multiplier > 0.0;
  // With a cache holding these constraints only the objective is compiled
  // (on the IK hand, Build was 12% of an early-stopped SDP-IK solve).
  if (cache_ != nullptr && cache_->valid && cache_->boundary == boundary &&
      problem_.HasSameConstraints(cache_->constraints)) {
    summary_->compiled_from_cache = model_.ReplaceObjective(problem_);
  }
  if (!summary_->compiled_from_cache) {
    if (cache_ != nullptr) cache_->valid = false;
    if (!model_.Build(problem_, boundary, &error)) {
      summary_->termination_type = TerminationType::kInvalidProblem;
      summary_->message = "invalid problem: " + error;
      return false;
    }
    if (cache_ != nullptr) {
      cache_->constraints = problem_;
      cache_->constraints.ClearObjective();
      cache_->boundary = boundary;
      cache_->valid = true;
    }
  }
  summary_->num_manifold_constraints = model_.num_manifold_constraints();
  num_blocks_ = problem_.num_blocks();
  num_constraints_ = problem_.num_constraints();
  // No deadline by default (max_time_seconds = inf): the result then
  // depends on the input and the options only, not on the machine's load.
  // Limits beyond 1e9 s are none too (the cast below would overflow).
  constexpr double kNoDeadlineSeconds = 1e9;
  deadline_ =
      options_.max_time_seconds >= kNoDeadlineSeconds
          ? Clock::time_point::max()
          : t0_ + std::chrono::duration_cast<Clock::duration>(
                      std::chrono::duration<double>(options_.max_time_seconds));
  return true;
}

int SolveRun::MaxRank(int k) const {
  const Block& b = model_.block(k);
  if (b.diagonal) return 1;
  return options_.max_rank > 0 ? std::min(options_.max_rank, b.n) : b.n;
}

bool SolveRun::RankDeficient(int k) const {
  const Block& b = model_.block(k);
  if (b.diagonal || b.rank < 2) return false;
  const auto Yk = model_.Y(x_, k);
  const Eigen::MatrixXd gram = Yk.transpose() * Yk;
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(
                                 gram, Eigen::EigenvaluesOnly)
                                 .eigenvalues();
  return ev(0) < kRankDeficientRatio * kRankDeficientRatio * ev(ev.size() - 1);
}

bool SolveRun::WarmStartUsable() const {
  if (!options_.warm_start ||
      static_cast<int>(solution_->factors.size()) != num_blocks_ ||
      solution_->y.size() != num_constraints_) {
    return false;
  }
  for (int k = 0; k < num_blocks_; ++k) {
    const auto& F = solution_->factors[k];
    const Block& b = model_.block(k);
    if (F.rows() != b.n || F.cols() < 1 || (b.diagonal && F.cols() != 1) ||
        !F.allFinite()) {
      return false;
    }
  }
  return true;
}

void SolveRun::InitialRanks(bool warm) {
  for (int k = 0; k < num_blocks_; ++k) {
    const Block& b = model_.block(k);
    int rank;
    if (b.diagonal) {
      rank = 1;
    } else if (warm) {
      rank =
          std::min(static_cast<int>(solution_->factors[k].cols()), MaxRank(k));
    } else if (options_.initial_rank > 0) {
      rank = std::min(options_.initial_rank, MaxRank(k));
    } else if (StiefelProductRank(b) > 0) {
      rank = std::min(StiefelProductRank(b), MaxRank(k));
    } else {
      int r = 1;
      while (r * (r + 1) / 2 <= model_.block_constraints(k) && r < b.n) ++r;
      const int cap =
          static_cast<int>(2.0 * std::sqrt(static_cast<double>(b.n))) + 2;
      rank = std::max(1, std::min({r, cap, MaxRank(k)}));
    }
    model_.set_rank(k, rank);
  }
  model_.Layout();
}

void SolveRun::InitialFactors(bool warm) {
  x_.resize(model_.num_vars());
  if (warm) {
    for (int k = 0; k < num_blocks_; ++k) {
      model_.Y(x_, k) = solution_->factors[k].leftCols(model_.block(k).rank);
      const std::vector<double>& vs = model_.block(k).var_scale;
      for (size_t j = 0; j < vs.size(); ++j)
        model_.Y(x_, k).row(j) /= std::sqrt(vs[j]);
    }
  } else {
    std::mt19937_64 rng(options_.seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int k = 0; k < num_blocks_; ++k) {
      auto Yk = model_.Y(x_, k);
      const double s =
          1.0 / std::sqrt(static_cast<double>(model_.block(k).rank));
      for (int i = 0; i < Yk.rows(); ++i)
        for (int j = 0; j < Yk.cols(); ++j) Yk(i, j) = s * normal(rng);
    }
  }
  model_.Retract(&x_);
  summary_->warm_started = warm;
}

void SolveRun::InitialMultipliers(bool warm) {
  y_ = Eigen::VectorXd::Zero(model_.num_alm());
  sigma_ =
      options_.initial_penalty > 0.0
          ? options_.initial_penalty
          : std::max(1.0, std::sqrt(static_cast<double>(model_.num_alm())));
  initial_sigma_ = sigma_;
  if (warm) {
    const double s = model_.sense();
    for (int j = 0; j < model_.num_alm(); ++j) {
      y_(j) = s * solution_->y(model_.alm_user(j)) * model_.alm_scale(j) /
              model_.c_scale();
    }
    if (solution_->penalty > 0.0) sigma_ = solution_->penalty;
  }
  if (options_.boundary_multiplier > 0.0) {
    for (int j = 0; j < model_.num_alm(); ++j)
      if (model_.is_boundary(j))
        y_(j) = std::max(y_(j), options_.boundary_multiplier);
  }
  if (options_.verbosity >= 1) {
    LOG(INFO) << "sdp: " << model_.num_alm() << " ALM constraints ("
              << model_.num_boundary() << " boundary), "
              << model_.num_manifold_constraints() << " on the manifold, "
              << model_.num_vars() << " variables";
  }
}

void SolveRun::PrepareLoop() {
  eig_options_.dense_max_size = options_.dense_eigen_max_size;
  kkt_next_try_ = options_.kkt_newton_infeasibility;
  double max_alm_scale = 0.0;
  for (int j = 0; j < model_.num_alm(); ++j)
    max_alm_scale = std::max(max_alm_scale, model_.alm_scale(j));
  kkt_feas_tol_ = 0.1 * options_.feasibility_tolerance *
                  (1.0 + model_.b_norm()) / std::max(1e-300, max_alm_scale);
  const bool use_trust_region =
      options_.inner_solver == InnerSolverType::kTrustRegion ||
      (options_.inner_solver == InnerSolverType::kAutomatic &&
       model_.num_alm() > 0);
  inner_ = use_trust_region ? static_cast<InnerSolver*>(&trust_region_)
                            : static_cast<InnerSolver*>(&lbfgs_);
  cert_tol_ = options_.certificate_tolerance * (1.0 + model_.c_max());
  // EscapeSaddle uses a block's eigenvector only below this value, so the
  // dense eigensolver skips it above (theta1's certificates: 6.8 -> ~2 M
  // instructions; the same values, vectors and paths).
  eig_options_.vector_below = -cert_tol_ / model_.c_scale();
  grad_tol_level_ = options_.gradient_tolerance;
  manifold_ = UseManifold();
  summary_->constraints_on_manifold = manifold_;
}

bool SolveRun::CIsPsd() {
  if (c_is_psd_ >= 0) return c_is_psd_ == 1;
  bool psd = model_.num_alm() > 0;
  if (psd) {
    const Certificate c0 =
        ComputeCertificate(model_, x_, Eigen::VectorXd::Zero(model_.num_alm()),
                           eig_options_, true);
    for (double l : c0.lambda_min)
      psd = psd && l >= -cert_tol_ / model_.c_scale();
  }
  c_is_psd_ = psd ? 1 : 0;
  return psd;
}

double SolveRun::UserInfeasibility(const Eigen::VectorXd& residual) const {
  double s2 = 0.0;
  for (int j = 0; j < model_.num_alm(); ++j) {
    const double r = residual(j) * model_.alm_scale(j);
    s2 += r * r;
  }
  return std::sqrt(s2) / (1.0 + model_.b_norm());
}

void SolveRun::UpdatePrimal() {
  double obj;
  model_.Forward(x_, &obj, &residual_);
  residual_ -= model_.b();
  primal_ = obj;
  infeas_ = UserInfeasibility(residual_);
}

double SolveRun::RelativeGap(double dual) const {
  return std::fabs(primal_ - dual) /
         (1.0 / model_.c_scale() + std::fabs(primal_) + std::fabs(dual));
}

Step SolveRun::RunLevel() {
  Solver::LevelSummary level;
  const Clock::time_point level_start = Clock::now();
  double prev_infeas = std::numeric_limits<double>::infinity();
  Step step = Step::kContinue;
  for (int outer = 0;
       outer < options_.max_outer_iterations && step == Step::kContinue;
       ++outer) {
    step = OuterIteration(outer, &prev_infeas, &level);
    if (!limit_stop_) KeepIfBest();
    if (step != Step::kStop && !options_.callbacks.empty() &&
        InvokeCallbacks(true, x_)) {
      done_ = true;
      step = Step::kStop;
    }
  }
  RecordLevel(&level, level_start);
  return step;
}

Step SolveRun::OuterIteration(int outer, double* prev_infeas,
                              Solver::LevelSummary* level) {
  const int budget =
      std::min(options_.max_inner_iterations,
               options_.max_iterations - summary_->inner_iterations);
  if (budget <= 0 || Clock::now() > deadline_) {
    message_ = budget <= 0 ? "iteration limit reached" : "time limit reached";
    limit_stop_ = true;
    done_ = true;
    return Step::kStop;
  }
  if (manifold_) {
    const Step step = ManifoldIteration(budget, level);
    if (manifold_ || step != Step::kContinue) return step;
    // LICQ failed: this outer iteration continues with the augmented
    // Lagrangian from the last point on the manifold.
  }
  const double tol = model_.num_alm() == 0
                         ? grad_tol_level_
                         : std::max(grad_tol_level_, inner_tol_);
  // Costs nothing without callbacks (no observer).
  internal::InnerObserver* observer =
      !options_.callbacks.empty() && options_.callback_inner_interval > 0
          ? &inner_callbacks_
          : nullptr;
  inner_before_ = summary_->inner_iterations;
  const InnerResult ir =
      inner_->Minimize(&x_, y_, sigma_, tol, budget, deadline_, observer);
  cert_current_ = false;
  summary_->inner_iterations += ir.iterations;
  level->inner_iterations += ir.iterations;
  ++summary_->outer_iterations;
  ++level->outer_iterations;
  if (ir.numerical_failure) {
    termination_ = TerminationType::kNumericalFailure;
    message_ = "non-finite augmented Lagrangian";
    done_ = true;
    return Step::kStop;
  }
  UpdatePrimal();
  if (ir.stopped) {  // by a callback, at the iterate it saw
    done_ = true;
    return Step::kStop;
  }
  // Not while the objective is ~0 and C >= 0: the trivial dual certifies
  // there without accurate multipliers, and the polished point (elsewhere
  // on the large optimal face of an exact IK fit) rounded worse in the CMU
  // sequence test (0.09 mm instead of an exact fit).
  const bool trivially_certified =
      std::fabs(primal_) * model_.c_scale() <= kTrivialObjective && CIsPsd();
  // The inner solver stopped short of tol without using its budget (at the
  // round-off floor of f) at a nearly feasible point: polish by the
  // gradient (PolishByGradient; same exception as above).
  double grad_norm = ir.gradient_norm;
  if (grad_norm > tol && ir.iterations < budget &&
      infeas_ <= options_.feasibility_tolerance && !trivially_certified) {
    grad_norm = PolishByGradient(model_, &x_, y_, sigma_, tol, 20, deadline_);
    UpdatePrimal();
  }
  y_ -= sigma_ * residual_;
  // Second multiplier candidate for the certificate after a converged
  // Newton-KKT polish (KktNewtonSolver::LeastSquaresMultipliers).
  Eigen::VectorXd y_alt;
  const bool kkt_converged = TryKktPolish(trivially_certified, &y_alt);
  if (options_.verbosity >= 2) {
    LOG(INFO) << "  outer " << outer << ": obj "
              << primal_ * model_.c_scale() * model_.sense() << " infeas "
              << infeas_ << " sigma " << sigma_ << " |grad| "
              << ir.gradient_norm << " polished " << grad_norm << " inner "
              << ir.iterations << " cg " << trust_region_.cg_iterations();
  }
  if (EarlySaddle(outer, kkt_converged, trivially_certified)) {
    if (options_.verbosity >= 2)
      LOG(INFO) << "  outer " << outer << ": saddle, climbing early";
    return Step::kSaddle;
  }
  const bool inner_converged = kkt_converged || grad_norm <= tol * 1.0001 ||
                               (ir.iterations < budget && !ir.stalled);
  if (infeas_ <= options_.feasibility_tolerance &&
      (model_.num_alm() == 0 || tol <= grad_tol_level_ * 1.0001 ||
       infeas_ <= 0.1 * options_.feasibility_tolerance || kkt_converged)) {
    const Step step =
        CheckCertificate(tol, inner_converged, kkt_converged, y_alt);
    if (step != Step::kContinue) return step;
  }
  // At the largest penalty an infeasibility that no longer falls is either
  // an ill-posed feasible problem or an empty feasible set: test the latter.
  if (sigma_ >= options_.max_penalty && infeas_ > 0.5 * *prev_infeas &&
      ProvedInfeasible()) {
    return Step::kStop;
  }
  if (infeas_ > 0.25 * *prev_infeas)
    sigma_ = std::min(options_.max_penalty, sigma_ * options_.penalty_growth);
  *prev_infeas = infeas_;
  inner_tol_ = std::max(grad_tol_level_, std::min(inner_tol_, 0.1 * infeas_));
  return Step::kContinue;
}

bool SolveRun::UseManifold() const {
  if (options_.constraint_method == ConstraintMethod::kAugmentedLagrangian ||
      !internal::ConstraintProjector::Applicable(model_))
    return false;
  if (options_.constraint_method == ConstraintMethod::kManifold) return true;
  // Identity groups (the IK relaxations' Stiefel rows) only when forced:
  // on every IK export the restoration onto M ends where J P_b J^T is
  // singular (the 4 x 4 rotation cut's Z = Y Y^T rank-deficient), so the
  // solve hands over at the first point (docs/sdp_solver.md Sec. 7.8).
  return model_.num_alm() <= options_.manifold_max_constraints &&
         !internal::ConstraintProjector::HasIdentityGroups(model_);
}

Step SolveRun::ManifoldIteration(int budget, Solver::LevelSummary* level) {
  Eigen::VectorXd y = y_;
  const internal::ConstrainedResult cr =
      constrained_.Minimize(&x_, &y, grad_tol_level_, budget, deadline_);
  cert_current_ = false;
  summary_->inner_iterations += cr.iterations;
  level->inner_iterations += cr.iterations;
  if (y.size() == model_.num_alm() && y.allFinite()) y_ = y;
  UpdatePrimal();
  if (options_.verbosity >= 2) {
    LOG(INFO) << "  manifold: obj "
              << primal_ * model_.c_scale() * model_.sense() << " infeas "
              << infeas_ << " |grad| " << cr.gradient_norm << " steps "
              << cr.iterations << " cg " << constrained_.cg_iterations()
              << " factorizations " << constrained_.factorizations()
              << (cr.licq_failed ? " LICQ failed" : "");
  }
  if (cr.licq_failed) {
    manifold_ = false;
    summary_->manifold_fallback = true;
    // After progress on M the point is feasible and y accurate: the ALM
    // starts at a large penalty (theta1, seeds 1-5: 414-701 CG steps in 9
    // outer iterations at the initial sigma = 10, 220-239 in 4 at 1000, 217-268
    // in 3 at 3000). A failure at the first point keeps the ALM path as is.
    if (cr.iterations > 0) sigma_ = std::max(sigma_, kFallbackPenalty);
    // The Newton-KKT polish assumes LICQ, which has just failed; after a
    // fallback it converged at optimal points whose least-squares
    // multipliers did not certify, and its dense steps were dearer than the
    // ALM's (12 random theta graphs, n = 20-60, m <= 200, docs/sdp_solver.md
    // Sec. 7.6: geometric mean of the time against the ALM alone 0.49 with
    // the polish, 0.20 without; truss3 13.7 -> 15 ms CPU).
    if (cr.iterations > 0) kkt_off_ = true;
    return Step::kContinue;
  }
  ++summary_->outer_iterations;
  ++level->outer_iterations;
  if (!(infeas_ <= options_.feasibility_tolerance)) return Step::kContinue;
  return CheckCertificate(grad_tol_level_, cr.converged, false,
                          Eigen::VectorXd());
}

bool SolveRun::TryKktPolish(bool trivially_certified, Eigen::VectorXd* y_alt) {
  // Work balance (deterministic, unlike a clock): the polish's dense
  // factorisations (dim^3 / 3 flops each) may cost at most as much as the
  // trust region's work so far (TrustRegionSolver::work(): Hessian-vector
  // products, preconditioner applications and set-ups, at
  // kHessianFlopsPerVariable flops per variable each).
  // theta1 (dimension 803) spent 9 s in 13 polishes of 10-20 dense steps
  // instead of ~1 s in the ALM.
  if (!options_.kkt_newton || kkt_off_ || trivially_certified ||
      !kkt_.Applicable() || !(infeas_ <= kkt_next_try_) ||
      !(kkt_flops_ <= kHessianFlopsPerVariable *
                          static_cast<double>(model_.num_vars()) *
                          (trust_region_.work() + 1000.0))) {
    return false;
  }
  Eigen::VectorXd xk = x_, yk = y_;
  x_pre_kkt_ = x_;
  y_pre_kkt_ = y_;
  const KktResult kr =
      kkt_.Solve(&xk, &yk, options_.gradient_tolerance, kkt_feas_tol_,
                 options_.max_kkt_iterations, deadline_);
  summary_->kkt_iterations += kr.iterations;
  {
    const double dim = model_.num_vars() + model_.num_alm();
    kkt_flops_ += (kr.iterations + 1) * dim * dim * dim / 3.0;
  }
  if (options_.verbosity >= 2) {
    LOG(INFO) << "  kkt newton from infeasibility " << infeas_ << ": "
              << kr.iterations << " steps, |g| " << kr.gradient_norm << " |h| "
              << kr.residual_norm << (kr.converged ? " converged" : " refused");
  }
  if (!kr.converged) {
    kkt_next_try_ = 0.1 * infeas_;
    return false;
  }
  kkt_.LeastSquaresMultipliers(xk, y_, y_alt);
  x_.swap(xk);
  y_.swap(yk);
  UpdatePrimal();
  return true;
}

Certificate SolveRun::Certify(const Eigen::VectorXd& y,
                              bool zero_group_multipliers) {
  Certificate c =
      ComputeCertificate(model_, x_, y, eig_options_, zero_group_multipliers);
  if (std::isfinite(c.dual_bound))
    best_bound_ = std::max(best_bound_, c.dual_bound);
  return c;
}

bool SolveRun::CorrectedCertificate(double lmin_tol) {
  Eigen::VectorXd yc = y_, yn;
  double lc = Certify(yc).MinEigenvalue();
  for (int round = 0; round < kDualCorrectionRounds && lc < 0.0; ++round) {
    if (!internal::CorrectDual(model_, x_, yc, kDualCorrectionMargin * -lc,
                               &yn))
      return false;
    const Certificate cc = Certify(yn);
    if (options_.verbosity >= 2)
      LOG(INFO) << "  dual correction " << round << ": lambda_min "
                << cc.MinEigenvalue() * model_.c_scale() << " dual "
                << cc.dual_bound * model_.c_scale() * model_.sense() << " gap "
                << RelativeGap(BestBound()) << " |dy| " << (yn - yc).norm();
    // A round that lowers lambda_min ends the correction (the linearisation
    // fails on a large cluster: hand_all_noisy_2, -6.7e-5 -> -4.8e-2).
    if (!(cc.MinEigenvalue() > lc)) return false;
    yc = yn;
    lc = cc.MinEigenvalue();
    if (lc >= lmin_tol && RelativeGap(BestBound()) <= options_.gap_tolerance) {
      cert_ = cc;
      y_ = yc;
      return true;
    }
  }
  return false;
}

void SolveRun::RestoreIfSteep() {
  if (!(ObjectiveError() > 0.1 * options_.gap_tolerance)) return;
  Eigen::VectorXd xr;
  if (!internal::RestoreFeasibility(model_, x_, kRestoreSteps, &xr)) return;
  const double infeas = infeas_;
  x_.swap(xr);
  UpdatePrimal();
  const bool keep =
      infeas_ < infeas && RelativeGap(BestBound()) <= options_.gap_tolerance;
  if (options_.verbosity >= 2)
    LOG(INFO) << "  restored at convergence: obj "
              << primal_ * model_.c_scale() * model_.sense() << " infeas "
              << infeas_ << (keep ? " kept" : " not kept");
  if (keep) return;
  x_.swap(xr);
  UpdatePrimal();
}

double SolveRun::ObjectiveError() const {
  return std::fabs(y_.dot(residual_)) /
         (1.0 / model_.c_scale() + std::fabs(primal_) + std::fabs(BestBound()));
}

bool SolveRun::PolishCertificate(double lmin_tol) {
  // The dual correction only where lambda_min fails: where it holds and the
  // gap fails, the near-zero cluster of S is all it could move, and on the
  // IK exports (body_all_noisy_2: lambda_min -4e-9, gap 2.8e-7) that made
  // lambda_min worse (-2.4e-6 .. -11) at 15-30 ms per attempt.
  if (cert_.MinEigenvalue() < lmin_tol && CorrectedCertificate(lmin_tol))
    return true;
  // The restoration only where the objective error |y^T h| explains a tenth
  // of the gap.
  if (!(ObjectiveError() > 0.1 * RelativeGap(BestBound()))) return false;
  Eigen::VectorXd xr;
  if (!internal::RestoreFeasibility(model_, x_, kRestoreSteps, &xr))
    return false;
  x_.swap(xr);
  UpdatePrimal();
  if (options_.verbosity >= 2)
    LOG(INFO) << "  feasibility restored: obj "
              << primal_ * model_.c_scale() * model_.sense() << " infeas "
              << infeas_;
  const Certificate cr = Certify(y_);
  if (cr.MinEigenvalue() >= lmin_tol &&
      RelativeGap(BestBound()) <= options_.gap_tolerance) {
    cert_ = cr;
    return true;
  }
  if (cr.MinEigenvalue() < lmin_tol && CorrectedCertificate(lmin_tol))
    return true;
  x_.swap(xr);  // keep the ALM iterate
  UpdatePrimal();
  return false;
}

// A Farkas certificate is a rigorous bound above 0 on min <0, X> over the
// constraints; the margin keeps round-off of the eigenvalues (and a point
// infeasible by less than the tolerance) from counting as a proof.
bool SolveRun::ProvedInfeasible() {
  if (!(infeas_ > options_.feasibility_tolerance) || model_.num_alm() == 0)
    return false;
  if (infeasibility_test_ == nullptr) {
    infeasibility_test_ = std::make_unique<internal::InfeasibilityTest>(
        problem_, options_.boundary_multiplier > 0.0);
  }
  const Clock::time_point tc = Clock::now();
  const internal::FarkasCertificate fc =
      infeasibility_test_->Test(model_, x_, {-residual_, y_}, eig_options_);
  certificate_time_ += Seconds(tc, Clock::now());
  farkas_bound_ = std::max(farkas_bound_, fc.bound);
  const double margin =
      std::max(options_.feasibility_tolerance, kFarkasMargin) *
      (1.0 + model_.b().norm());
  if (options_.verbosity >= 2)
    LOG(INFO) << "  Farkas test: bound " << fc.bound << " (needs > " << margin
              << "), lambda_min " << fc.min_eigenvalue;
  if (!(fc.bound > margin)) return false;
  termination_ = TerminationType::kPrimalInfeasible;
  std::ostringstream os;
  os << "primal infeasible: a Farkas certificate bounds min <0, X> over the "
        "constraints by "
     << fc.bound << " > 0";
  message_ = os.str();
  done_ = true;
  return true;
}

// A rank too small for the SDP optimum shows as a clearly negative
// lambda_min(S) (1e3 times the tolerance) long before the augmented
// Lagrangian converges at that rank (which can take seconds on a noisy IK
// fit: body_all_noisy_1 sat at rank 5 with lambda_min -1.7e-3 while the
// infeasibility fell from 1e-7 to 2e-8). kEarlyEscapeHits such outer
// iterations in a row end the level.
bool SolveRun::EarlySaddle(int outer, bool kkt_converged,
                           bool trivially_certified) {
  if (kkt_converged || trivially_certified || model_.num_alm() == 0 ||
      outer < kEarlyEscapeMinOuter || !(infeas_ <= kEarlyEscapeInfeasibility))
    return false;
  // Only blocks with a full-rank factor that can take a new column count:
  // a negative lambda_min(S_k) at a rank-deficient Y_k is no reason to
  // climb (RankDeficient), and in a PSD block at full rank it is no saddle
  // of an unconverged ALM iterate (hinf1, hinf2: every block at full rank,
  // multipliers still growing with the unattained dual, lambda_min -1e-3
  // at infeasibility 1e-7; each early exit reset the penalty and used up an
  // in-place escape). Where no block qualifies the certificate is not
  // computed at all (theta1 / theta2: a rank-deficient factor at every
  // outer iteration, a dense eigen-decomposition each time for nothing).
  std::vector<int> candidates;
  for (int k = 0; k < num_blocks_; ++k) {
    const Block& b = model_.block(k);
    if ((b.diagonal || b.rank < MaxRank(k)) && !RankDeficient(k))
      candidates.push_back(k);
  }
  if (candidates.empty()) {
    early_hits_ = 0;
    return false;
  }
  const Clock::time_point tc = Clock::now();
  Certificate ce = Certify(y_);
  certificate_time_ += Seconds(tc, Clock::now());
  double le = std::numeric_limits<double>::infinity();
  for (int k : candidates) le = std::min(le, ce.lambda_min[k]);
  early_hits_ = le < -kEarlyEscapeFactor * cert_tol_ / model_.c_scale()
                    ? early_hits_ + 1
                    : 0;
  if (options_.verbosity >= 2)
    LOG(INFO) << "  early certificate: lambda_min " << le * model_.c_scale();
  if (early_hits_ < kEarlyEscapeHits) return false;
  cert_ = ce;
  cert_current_ = true;
  return true;
}

Step SolveRun::CheckCertificate(double tol, bool inner_converged,
                                bool kkt_converged,
                                const Eigen::VectorXd& y_alt) {
  const double lmin_tol = -cert_tol_ / model_.c_scale();
  const Clock::time_point tc = Clock::now();
  cert_ = Certify(y_);
  double lmin = cert_.MinEigenvalue();
  // Boundary multipliers only need y_j >= y_j* (IsBoundaryConstraint): at
  // c_j = 0 raising them keeps the point stationary and adds a PSD term to
  // S, so try larger ones before declaring a saddle.
  for (int tries = 0; tries < kMaxBoundaryRaises && lmin < lmin_tol &&
                      model_.num_boundary() > 0;
       ++tries) {
    Eigen::VectorXd y2 = y_;
    for (int j = 0; j < model_.num_alm(); ++j)
      if (model_.is_boundary(j)) y2(j) = std::max(4.0 * y2(j), 1.0);
    Certificate c2 = Certify(y2);
    const double l2 = c2.MinEigenvalue();
    if (!(l2 > lmin)) break;
    lmin = l2;
    cert_ = c2;
    y_ = y2;
  }
  // Every y gives a valid bound (eq. 8a); when the multipliers of a
  // degenerate problem (non-unique dual, e.g. an exact IK fit with C >= 0
  // and optimum 0, where y = 0 is dual optimal) have not converged to a
  // certifying one, y = 0 may still certify. Adopted only when it
  // certifies, so the ALM state is kept otherwise.
  if (kkt_converged && (lmin < lmin_tol || RelativeGap(cert_.dual_bound) >
                                               options_.gap_tolerance)) {
    Certificate ca = Certify(y_alt);
    const double la = ca.MinEigenvalue();
    if (la >= lmin_tol &&
        RelativeGap(ca.dual_bound) <= options_.gap_tolerance) {
      lmin = la;
      cert_ = ca;
      y_ = y_alt;
    }
  }
  for (int zero_lambda = 0; zero_lambda < 2 && model_.num_alm() > 0 &&
                            (lmin < lmin_tol || RelativeGap(cert_.dual_bound) >
                                                    options_.gap_tolerance);
       ++zero_lambda) {
    const Eigen::VectorXd y0 = Eigen::VectorXd::Zero(model_.num_alm());
    Certificate c0 = Certify(y0, zero_lambda == 1);
    const double l0 = c0.MinEigenvalue();
    if (options_.verbosity >= 2)
      LOG(INFO) << "  certificate at y = 0"
                << (zero_lambda ? ", Lambda = 0" : "") << ": lambda_min "
                << l0 * model_.c_scale() << " dual "
                << c0.dual_bound * model_.c_scale() * model_.sense();
    if (l0 >= lmin_tol &&
        RelativeGap(c0.dual_bound) <= options_.gap_tolerance) {
      lmin = l0;
      cert_ = c0;
      y_ = y0;
      zero_group_multipliers_ = zero_lambda == 1;
    }
  }
  // Near a certificate, when neither the ALM nor the trivial multipliers
  // certify: the dual correction and, if the gap still fails, the same at
  // the feasibility-restored point (PolishCertificate).
  // At most kMaxFailedPolishes failed attempts per level: each costs a few
  // dense m x num_vars products (body_all_noisy: 15-30 ms, 6 files slower
  // by 30-130 ms with a polish at every check, none of which certified).
  if ((lmin < lmin_tol || RelativeGap(BestBound()) > options_.gap_tolerance) &&
      lmin >= kPolishFactor * lmin_tol &&
      failed_polishes_ < kMaxFailedPolishes) {
    if (PolishCertificate(lmin_tol)) {
      lmin = cert_.MinEigenvalue();
    } else {
      ++failed_polishes_;
    }
  }
  certificate_time_ += Seconds(tc, Clock::now());
  cert_current_ = true;
  const double d = cert_.dual_bound;
  const double gap = RelativeGap(BestBound());
  if (options_.verbosity >= 2) {
    LOG(INFO) << "  certificate: lambda_min " << lmin * model_.c_scale()
              << " dual " << d * model_.c_scale() * model_.sense() << " gap "
              << gap;
  }
  if (gap <= options_.gap_tolerance && lmin >= lmin_tol) {
    RestoreIfSteep();
    termination_ = TerminationType::kConvergence;
    message_ =
        "certificate holds: lambda_min(S) >= -tol and gap within tolerance";
    done_ = true;
    return Step::kStop;
  }
  // A point solved only to the loose tolerance (the certificate is tried
  // early when infeas <= 0.1 feasibility_tolerance, e.g. when the manifold
  // keeps every constraint exactly: gpp*) is not taken for a saddle: solve
  // it to the level's tolerance first (a converged Newton-KKT polish counts
  // as solved).
  const bool tight = tol <= grad_tol_level_ * 1.0001 || kkt_converged;
  if (lmin < lmin_tol && inner_converged && tight) {
    return Step::kSaddle;  // climb the staircase
  }
  if (kkt_converged && !std::isfinite(d)) {
    // The polished point certifies lambda_min >= -tol but no finite bound
    // (a block without trace bound, lambda_min at -1e-16: truss1): go back
    // to the augmented-Lagrangian iterate and leave the rest of the solve
    // to it.
    x_.swap(x_pre_kkt_);
    y_.swap(y_pre_kkt_);
    kkt_off_ = true;
    cert_current_ = false;
    UpdatePrimal();
  }
  // Certificate nearly holds: solve more accurately.
  if (tight) grad_tol_level_ = std::max(1e-14, grad_tol_level_ * 0.1);
  inner_tol_ = grad_tol_level_;
  return Step::kContinue;
}

void SolveRun::RecordLevel(Solver::LevelSummary* level,
                           Clock::time_point level_start) {
  level->ranks.clear();
  for (const Block& b : model_.blocks()) level->ranks.push_back(b.rank);
  level->primal_objective = primal_ * model_.c_scale() * model_.sense();
  level->dual_bound =
      cert_.lambda_min.empty()
          ? -std::numeric_limits<double>::infinity() * model_.sense()
          : cert_.dual_bound * model_.c_scale() * model_.sense();
  level->infeasibility = infeas_;
  level->min_eigenvalue = std::numeric_limits<double>::infinity();
  for (double l : cert_.lambda_min)
    level->min_eigenvalue =
        std::min(level->min_eigenvalue, l * model_.c_scale());
  level->time_seconds = Seconds(level_start, Clock::now());
  summary_->levels.push_back(*level);
  if (options_.verbosity >= 1) {
    LOG(INFO) << "level ranks " << FormatRanks(level->ranks) << ": primal "
              << level->primal_objective << " dual " << level->dual_bound
              << " infeas " << level->infeasibility << " lambda_min "
              << level->min_eigenvalue << " inner " << level->inner_iterations;
  }
}

bool SolveRun::EscapeSaddle() {
  const int K = num_blocks_;
  const double lmin_tol = -cert_tol_ / model_.c_scale();
  bool raised = false;
  Eigen::VectorXd x_old = x_;
  std::vector<int> old_rank(K);
  for (int k = 0; k < K; ++k) old_rank[k] = model_.block(k).rank;
  std::vector<char> escape(K, 0);
  // Lambda at the old ranks, formed before any rank is raised (Y(x, k) of a
  // raised block would read past its old extent).
  std::vector<std::vector<Eigen::MatrixXd>> lambdas;
  for (int k = 0; k < K; ++k) {
    const Block& b = model_.block(k);
    if (cert_.lambda_min[k] >= lmin_tol) continue;
    escape[k] = 1;
    const bool in_place =
        RankDeficient(k) && in_place_escapes_ < kMaxInPlaceEscapes;
    if (!b.diagonal && b.rank < MaxRank(k) && !in_place) {
      int inc = options_.rank_increment;
      if (b.n <= options_.dense_eigen_max_size) {
        // As many new columns as S_k has clearly negative eigenvalues
        // (below -max(tol, 0.1 |lambda_min|)): one level per missing
        // direction instead of one per column (hand_all_noisy_1: rank 5
        // -> 7 in one level).
        if (lambdas.empty()) lambdas = GroupMultipliers(model_, x_old, y_);
        const Eigen::MatrixXd Sd =
            Eigen::MatrixXd(SlackMatrix(model_, k, y_, lambdas[k]));
        const Eigen::VectorXd ev =
            Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(
                Sd, Eigen::EigenvaluesOnly)
                .eigenvalues();
        int neg = 0;
        for (int i = 0; i < ev.size(); ++i)
          neg += ev(i) < -std::max(cert_tol_ / model_.c_scale(),
                                   0.1 * std::fabs(ev(0)));
        if (options_.verbosity >= 2)
          LOG(INFO) << "  block " << k << ": " << neg
                    << " negative eigenvalues, lowest "
                    << ev.head(std::min<int>(10, ev.size())).transpose();
        inc = std::max(inc, std::min(neg, kMaxRankStep));
      }
      model_.set_rank(k, std::min(MaxRank(k), b.rank + inc));
      raised = true;
    } else if (b.diagonal) {
      raised = true;
    } else if (in_place_escapes_ < kMaxInPlaceEscapes) {
      // At full rank (e.g. a 4 x 4 conv(SO(3)) cut block) or with a
      // rank-deficient Y_k a negative eigenvalue means a rank-deficient
      // Y_k at a saddle: escape inside the block, along v z^T with z Y_k's
      // weakest column direction.
      raised = true;
      ++in_place_escapes_;
    }
  }
  if (!raised) return false;
  model_.Layout();
  x_.setZero(model_.num_vars());
  {
    int off = 0;
    for (int k = 0; k < K; ++k) {
      const Block& b = model_.block(k);
      Eigen::Map<const RowMatrix> Yold(x_old.data() + off, b.n, old_rank[k]);
      model_.Y(x_, k).leftCols(old_rank[k]) = Yold;
      off += b.n * old_rank[k];
    }
  }
  Eigen::VectorXd dir = Eigen::VectorXd::Zero(model_.num_vars());
  for (int k = 0; k < K; ++k) {
    if (!escape[k]) continue;
    const Block& b = model_.block(k);
    Eigen::Map<RowMatrix> D(dir.data() + b.offset, b.n, b.rank);
    if (b.diagonal) {
      D.col(0) = cert_.vectors[k];
    } else if (b.rank == old_rank[k]) {
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(model_.Y(x_, k)),
                                            Eigen::ComputeFullV);
      D = cert_.vectors[k] * svd.matrixV().col(b.rank - 1).transpose();
    } else {
      D.col(b.rank - 1) = cert_.vectors[k];
    }
  }
  Eigen::VectorXd res2;
  // A large penalty makes the escape step tiny (the penalty grows like
  // sigma alpha^4 against the alpha^2 lambda_min decrease): restart the
  // level with the initial penalty; the multipliers carry over.
  sigma_ = std::min(sigma_, initial_sigma_);
  const double f0 = model_.Evaluate(x_, y_, sigma_, nullptr, &res2);
  double alpha = 1.0;
  Eigen::VectorXd xt;
  for (int ls = 0; ls < 40; ++ls, alpha *= 0.5) {
    xt = x_ + alpha * dir;
    model_.Retract(&xt);
    if (model_.Evaluate(xt, y_, sigma_, nullptr, &res2) < f0) break;
  }
  if (options_.verbosity >= 2)
    LOG(INFO) << "  escape: alpha " << alpha << " L " << f0 << " -> "
              << model_.Evaluate(xt, y_, sigma_, nullptr, &res2);
  x_ = xt;
  cert_current_ = false;
  grad_tol_level_ = options_.gradient_tolerance;
  trust_region_.ResetRadius();
  constrained_.ResetRadius();
  kkt_next_try_ = options_.kkt_newton_infeasibility;
  early_hits_ = 0;
  failed_polishes_ = 0;
  return true;
}

// After a callback stop the certificate and bound are formed at the
// returned point unless cert_ already is; otherwise (a limit, a failure)
// only when none was formed.
void SolveRun::KeepIfBest() {
  if (!std::isfinite(infeas_) || !x_.allFinite()) return;
  const double tol = options_.feasibility_tolerance;
  const bool better = infeas_ <= tol || (best_.infeasibility > tol &&
                                         infeas_ < best_.infeasibility);
  if (!better) return;
  best_.valid = true;
  best_.x = x_;
  best_.y = y_;
  best_.sigma = sigma_;
  best_.infeasibility = infeas_;
  best_.outer_iterations = summary_->outer_iterations;
  best_.ranks.resize(num_blocks_);
  for (int k = 0; k < num_blocks_; ++k) best_.ranks[k] = model_.block(k).rank;
}

void SolveRun::RestoreBest() {
  UpdatePrimal();
  if (!best_.valid || infeas_ <= options_.feasibility_tolerance ||
      !(best_.infeasibility < infeas_)) {
    return;
  }
  for (int k = 0; k < num_blocks_; ++k) model_.set_rank(k, best_.ranks[k]);
  model_.Layout();
  x_ = best_.x;
  y_ = best_.y;
  sigma_ = best_.sigma;
  UpdatePrimal();
  // The certificate is formed anew at this point (FinalCertificate); the
  // best bound so far stays (every bound is rigorous).
  cert_ = Certificate();
  cert_.dual_bound = -std::numeric_limits<double>::infinity();
  cert_current_ = false;
  message_ += "; reporting the best iterate (after outer iteration " +
              std::to_string(best_.outer_iterations) + ")";
}

void SolveRun::FinalCertificate() {
  const bool user_stop = termination_ == TerminationType::kUserSuccess ||
                         termination_ == TerminationType::kUserFailure;
  if (user_stop ? cert_current_ : !cert_.lambda_min.empty()) return;
  if (user_stop && !options_.certify_after_callback_stop) {
    cert_.lambda_min.clear();  // Not the returned point's: not reported.
    return;
  }
  const Clock::time_point tc = Clock::now();
  cert_ = Certify(y_);
  certificate_time_ += Seconds(tc, Clock::now());
  UpdatePrimal();
}

void SolveRun::FillSummary() {
  const double cs = model_.c_scale(), sn = model_.sense();
  summary_->termination_type = termination_;
  summary_->message = message_;
  summary_->primal_objective = primal_ * cs * sn;
  summary_->dual_bound = BestBound() * cs * sn;
  summary_->relative_gap =
      std::isfinite(BestBound())
          ? std::fabs(summary_->primal_objective - summary_->dual_bound) /
                (1.0 + std::fabs(summary_->primal_objective) +
                 std::fabs(summary_->dual_bound))
          : std::numeric_limits<double>::infinity();
  summary_->primal_infeasibility = infeas_;
  summary_->min_eigenvalues.clear();
  for (double l : cert_.lambda_min) summary_->min_eigenvalues.push_back(l * cs);
  summary_->trace_bound = cert_.trace_bound;
  summary_->farkas_bound = farkas_bound_;
  summary_->final_ranks.clear();
  for (const Block& b : model_.blocks())
    summary_->final_ranks.push_back(b.rank);
  summary_->certificate_time_seconds = certificate_time_;
  summary_->cg_iterations =
      trust_region_.cg_iterations() + constrained_.cg_iterations();
}

void SolveRun::UserSolution(const Eigen::VectorXd& x, Solution* out) const {
  const int K = num_blocks_;
  const double cs = model_.c_scale(), sn = model_.sense();
  out->factors.resize(K);
  for (int k = 0; k < K; ++k) {
    out->factors[k] = model_.Y(x, k);
    const std::vector<double>& vs = model_.block(k).var_scale;
    for (size_t j = 0; j < vs.size(); ++j)
      out->factors[k].row(j) *= std::sqrt(vs[j]);
  }
  out->y = Eigen::VectorXd::Zero(num_constraints_);
  for (int j = 0; j < model_.num_alm(); ++j) {
    out->y(model_.alm_user(j)) = sn * y_(j) * cs / model_.alm_scale(j);
  }
  auto lambdas = GroupMultipliers(model_, x, y_);
  if (zero_group_multipliers_) {
    for (auto& per_block : lambdas)
      for (Eigen::MatrixXd& L : per_block) L.setZero();
  }
  out->subblock_multipliers.assign(problem_.identity_subblocks().size(),
                                   Eigen::MatrixXd());
  for (int k = 0; k < K; ++k) {
    const Block& b = model_.block(k);
    for (size_t gi = 0; gi < b.groups.size(); ++gi) {
      const Group& g = b.groups[gi];
      const Eigen::MatrixXd L = sn * cs * lambdas[k][gi];
      if (g.subblock >= 0) {
        out->subblock_multipliers[g.subblock] = L;
      } else if (!g.entries.empty()) {
        for (const Group::Entry& en : g.entries)
          out->y(en.constraint) = L(en.u, en.v) / en.coefficient;
      } else {
        out->y(g.user_constraint) = L(0, 0) / g.coefficient;
      }
    }
  }
  out->penalty = sigma_;
}

void SolveRun::FillSolution() { UserSolution(x_, solution_); }

bool SolveRun::InvokeCallbacks(bool outer_step, const Eigen::VectorXd& x) {
  IterationSummary it;
  it.level = static_cast<int>(summary_->levels.size());
  it.outer_iteration = summary_->outer_iterations;
  it.inner_iterations = summary_->inner_iterations;
  it.outer_step = outer_step;
  double primal = primal_, infeas = infeas_;
  if (!outer_step) {
    Eigen::VectorXd residual;
    model_.Forward(x, &primal, &residual);
    residual -= model_.b();
    infeas = UserInfeasibility(residual);
  }
  it.primal_objective = primal * model_.c_scale() * model_.sense();
  it.infeasibility = infeas;
  it.time_seconds = Seconds(t0_, Clock::now());
  Solution current;
  UserSolution(x, &current);
  const int n = static_cast<int>(options_.callbacks.size());
  for (int i = 0; i < n; ++i) {
    const CallbackReturnType r = (*options_.callbacks[i])(it, current);
    if (r == CallbackReturnType::kContinue) continue;
    const bool success = r == CallbackReturnType::kTerminateSuccessfully;
    termination_ =
        success ? TerminationType::kUserSuccess : TerminationType::kUserFailure;
    message_ =
        std::string("IterationCallback ") + std::to_string(i) + " returned " +
        (success ? "kTerminateSuccessfully" : "kAbort") + " after " +
        std::to_string(it.inner_iterations) + " inner iterations" +
        (outer_step ? " (outer step " + std::to_string(it.outer_iteration) + ")"
                    : "");
    return true;
  }
  return false;
}

bool SolveRun::InnerCallbacks::Continue(int iterations,
                                        const Eigen::VectorXd& x) {
  const int total = run_->inner_before_ + iterations;
  if (total % run_->options_.callback_inner_interval != 0) return true;
  // The counts the callbacks see include the running inner solve.
  const int saved = run_->summary_->inner_iterations;
  run_->summary_->inner_iterations = total;
  const bool stop = run_->InvokeCallbacks(false, x);
  run_->summary_->inner_iterations = saved;
  return !stop;
}

}  // namespace

Solver::Cache::Cache() : impl_(new Impl) {}
Solver::Cache::~Cache() = default;
Solver::Cache::Cache(const Cache&) : impl_(new Impl) {}
Solver::Cache& Solver::Cache::operator=(const Cache& other) {
  if (this != &other) Clear();
  return *this;
}
Solver::Cache::Cache(Cache&&) noexcept = default;
Solver::Cache& Solver::Cache::operator=(Cache&&) noexcept = default;
void Solver::Cache::Clear() {
  if (impl_ != nullptr) impl_->valid = false;
}

void Solver::Solve(const Options& options, const Problem& problem,
                   Solution* solution, Summary* summary) {
  Solve(options, problem, solution, summary, nullptr);
}

void Solver::Solve(const Options& options, const Problem& problem,
                   Solution* solution, Summary* summary, Cache* cache) {
  CHECK(solution != nullptr);
  CHECK(summary != nullptr);
  if (cache != nullptr && cache->impl_ == nullptr) {
    cache->impl_.reset(new Cache::Impl);  // moved from
  }
  SolveRun run(options, problem, solution, summary,
               cache != nullptr ? cache->impl_.get() : nullptr);
  run.Run();
}

}  // namespace sdp
}  // namespace ceres_ik
