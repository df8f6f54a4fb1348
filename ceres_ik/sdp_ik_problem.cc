#include "ceres_ik/sdp_ik_problem.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <sstream>

#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/internal/stopwatch.h"
#include "ceres_ik/local_ik.h"
#include "ceres_ik/rounding.h"
#include "ceres_ik/synthetic.h"

namespace ceres_ik {
namespace {

using internal::MillisecondsSince;

using Clock = std::chrono::steady_clock;

// `best` with the angles of one joint redrawn uniformly within their limits:
// the `level`-th (mod 3) nearest joint with DOFs above the worst-fitted
// observed joint. A start one joint away from the best pose reaches basins a
// small perturbation cannot: on CMU frames a left wrist twisted by -140 deg
// and compensated by the hand (0.32 mm) was one such redraw from the exact
// fit (docs/sdp_ik.md Sec. 5). False if no observed joint has one.
bool RedrawJointNearWorstFit(const Skeleton& skeleton,
                             const Observations& observations, const Pose& best,
                             int level, Random* random, Pose* start) {
  const std::vector<Eigen::Vector3d> x = JointPositions(skeleton, best);
  int worst = -1;
  double worst_error = -1.0;
  for (const JointObservation& o : observations.joints) {
    const double e = o.weight * (x[o.joint] - o.position).squaredNorm();
    if (e > worst_error && !skeleton.moving_ancestors(o.joint).empty()) {
      worst_error = e;
      worst = o.joint;
    }
  }
  if (worst < 0) return false;
  const std::vector<int>& ancestors = skeleton.moving_ancestors(worst);
  const int up = level % std::min<int>(3, ancestors.size());
  const int joint = ancestors[ancestors.size() - 1 - up];
  *start = best;
  for (int d = 0; d < skeleton.num_dofs(); ++d) {
    const DofInfo& info = skeleton.dof(d);
    if (info.joint == joint) {
      start->angles[d] = random->Uniform(info.lower, info.upper);
    }
  }
  return true;
}

}  // namespace

SdpIkProblem::Options::Options() {
  // IK instances are small and well scaled (relaxation.h); these reach the
  // accuracy the certificate needs (docs/sdp_ik.md).
  sdp.feasibility_tolerance = 1e-8;
  sdp.gap_tolerance = 1e-8;
  sdp.max_time_seconds = 1.0;
  // Measured on 24 exported hand/body instances (docs/sdp_solver.md
  // Sec. 7.2): 19 converge with 0.3, 17 with the automatic default.
  sdp.initial_penalty = 0.3;
  // SDP-IK stops most SDPs after 4-16 inner iterations (early_stop_
  // iterations), where CG needs a few steps: the preconditioner's set-ups
  // then cost more than they save (noise-free poses: hand SDP stage 1.6 ->
  // 0.5 ms, body 2.5 -> 1.1 ms; docs/sdp_ik.md Sec. 3.1).
  sdp.preconditioner_min_cg_iterations = 25;
  // SDP-IK's early stops are exact fits, certified by f >= 0; the SDP's own
  // certificate there (a dense eigensolver) was 15% of a noise-free hand
  // solve and its bound, after 4-16 inner iterations, far below 0.
  sdp.certify_after_callback_stop = false;
  // The moment relaxation: the same accuracy; no wall-clock limit, so the
  // answer does not depend on the machine's load. Its SDP (hand: 170 x 170,
  // ~370 rows) converged in 677 inner iterations on a 2 mm hand
  // (docs/experiments/2026-12-21-moment-relaxation.md).
  moment_sdp.feasibility_tolerance = 1e-8;
  moment_sdp.gap_tolerance = 1e-8;
  moment_sdp.max_time_seconds = std::numeric_limits<double>::infinity();
  moment_sdp.max_iterations = 5000;
  moment_sdp.certify_after_callback_stop = false;
}

bool SdpIkProblem::Options::IsValid(std::string* error) const {
  if (!relaxation.IsValid(error)) return false;
  if (!moment_relaxation.IsValid(error)) {
    *error = "moment_relaxation: " + *error;
    return false;
  }
  if (!sdp.IsValid(error)) return false;
  if (!moment_sdp.IsValid(error)) {
    *error = "moment_sdp: " + *error;
    return false;
  }
  if (!(limit_weight >= 0.0) || !std::isfinite(limit_weight)) {
    *error = "limit_weight must be finite and >= 0";
    return false;
  }
  if (early_stop_candidates < 1) {
    *error = "early_stop_candidates must be >= 1";
    return false;
  }
  if (fallback_patience < 1) {
    *error = "fallback_patience must be >= 1";
    return false;
  }
  if (!(early_stop_redraw_relative >= 0.0) ||
      !std::isfinite(early_stop_redraw_relative)) {
    *error = "early_stop_redraw_relative must be finite and >= 0";
    return false;
  }
  if (early_stop_redraws < 0) {
    *error = "early_stop_redraws must be >= 0";
    return false;
  }
  for (size_t i = 0; i < early_stop_iterations.size(); ++i) {
    if (early_stop_iterations[i] < 1 ||
        (i > 0 && early_stop_iterations[i] <= early_stop_iterations[i - 1])) {
      *error = "early_stop_iterations must be ascending and >= 1";
      return false;
    }
  }
  if (!(refinement_penalty_relative > 0.0) ||
      !std::isfinite(refinement_penalty_relative)) {
    *error = "refinement_penalty_relative must be finite and > 0";
    return false;
  }
  if (max_refinement_iterations <= 0) {
    *error = "max_refinement_iterations must be > 0";
    return false;
  }
  // An infinite tolerance would certify every pose.
  if (!(gap_tolerance_relative >= 0.0) ||
      !std::isfinite(gap_tolerance_relative)) {
    *error = "gap_tolerance_relative must be finite and >= 0";
    return false;
  }
  if (fallback_random_starts < 0) {
    *error = "fallback_random_starts must be >= 0";
    return false;
  }
  if (!(fallback_perturbation_rad >= 0.0) ||
      !std::isfinite(fallback_perturbation_rad)) {
    *error = "fallback_perturbation_rad must be finite and >= 0";
    return false;
  }
  return true;
}

const char* SdpIkProblem::StatusToString(Status status) {
  switch (status) {
    case Status::kCertifiedGlobalOptimum:
      return "certified_global_optimum";
    case Status::kNotCertified:
      return "not_certified";
    case Status::kFailure:
      return "failure";
  }
  return "unknown";
}

SdpIkProblem::SdpIkProblem(const Skeleton* skeleton, const Options& options)
    : skeleton_(skeleton), options_(options) {}

const IkRelaxation& SdpIkProblem::relaxation() const {
  if (options_.relaxation_type == RelaxationType::kMoment) {
    return moment_relaxation_;
  }
  return gram_relaxation_;
}

IkRelaxation* SdpIkProblem::PrepareRelaxation(const Observations& observations,
                                              std::string* error) {
  if (options_.relaxation_type == RelaxationType::kMoment) {
    if (!moment_relaxation_.UpdateObservations(observations) &&
        !MomentRelaxation::Build(*skeleton_, observations,
                                 options_.moment_relaxation,
                                 &moment_relaxation_, error)) {
      return nullptr;
    }
    return &moment_relaxation_;
  }
  if (!gram_relaxation_.UpdateObservations(observations) &&
      !Relaxation::Build(*skeleton_, observations, options_.relaxation,
                         &gram_relaxation_, error)) {
    return nullptr;
  }
  return &gram_relaxation_;
}

double* SdpIkProblem::JointAngles(int joint, Pose* pose) const {
  if (skeleton_->num_dofs_of(joint) == 0) return nullptr;
  return pose->angles.data() + skeleton_->first_dof(joint);
}

bool SdpIkProblem::Solve(const Observations& observations, Pose* pose,
                         Summary* summary) {
  return Run(observations, /*refine=*/true, pose, summary);
}

bool SdpIkProblem::AddToProblem(const Observations& observations, Pose* pose,
                                ceres::Problem* problem, Summary* summary,
                                bool refine, IkProblemBlocks* blocks) {
  if (!Run(observations, refine, pose, summary)) return false;
  IkProblemOptions problem_options;
  problem_options.limit_weight = options_.limit_weight;
  problem_options.hard_limits = options_.add_to_problem_hard_limits;
  // Ceres rejects a start outside the bounds (Run's pose is inside already).
  if (problem_options.hard_limits) ProjectAnglesIntoLimits(*skeleton_, pose);
  AddIkProblem(*skeleton_, observations, problem_options, pose, problem,
               blocks);
  return true;
}

namespace {

// Refines starting poses with the certificate's stopping rule and keeps the
// best (step 4 of the file comment of sdp_ik_problem.h).
class Refiner {
 public:
  Refiner(const Skeleton& skeleton, const Observations& observations,
          const SdpIkProblem::Options& options, double length_scale_mm,
          SdpIkProblem::Summary* summary)
      : skeleton_(skeleton),
        observations_(observations),
        options_(options),
        scale2_(length_scale_mm * length_scale_mm),
        summary_(summary),
        bounded_first_(static_cast<int>(observations.joints.size()) ==
                       skeleton.num_joints()) {
    hard_.limit_weight = options.limit_weight;
    hard_.hard_limits = true;
    hard_.max_iterations = options.max_refinement_iterations;
    soft_ = hard_;
    soft_.hard_limits = false;
    soft_.limit_weight = options.refinement_penalty_relative * scale2_;
  }

  // The best pose so far has f - d within `fraction` of the certificate's
  // tolerance, d the current summary->lower_bound_mm2.
  bool BestWithinGap(double fraction) const {
    return has_best() && WithinGap(best_f_, fraction);
  }

  // Refines `start` and records its refined cost in
  // summary->candidates[index]. Two paths: the penalty path
  // (Levenberg-Marquardt on eq. (16) with the limit penalty raised in three
  // steps, then the pose wrapped into the limits and polished with the
  // angles bounded) and the bounded path (LM with the angles bounded from
  // `start`). The second runs only when the first misses the certificate by
  // more than a thousandth of its tolerance; the better is kept. Penalty
  // first, unless every joint is observed: bounded LM alone (Ceres'
  // projected steps) stalls where a limit is active (from rounded hand-end
  // iterates it stopped at 1-37 mm on "parameter tolerance" where the
  // penalty path reached 1e-10 mm), and the continuation keeps the penalty
  // path from ending outside the limits, 0.3 mm away, which the clamp would
  // undo; with every joint observed the bounded path is as good and cheaper
  // (noise-free hand -23% instructions, body equal; docs/sdp_ik.md Sec. 5).
  // Returns the refined pose's f (mm^2).
  double Refine(const Pose& start, size_t index) {
    Pose candidate = start;
    double f =
        bounded_first_ ? BoundedPath(&candidate) : PenaltyPath(&candidate);
    if (!WithinGap(f, 1e-3)) {
      Pose second = start;
      const double f_second =
          bounded_first_ ? PenaltyPath(&second) : BoundedPath(&second);
      if (f_second < f) {
        candidate = second;
        f = f_second;
      }
    }
    summary_->candidates[index].refined_cost_mm =
        Cost15(skeleton_, observations_, candidate);
    if (f < best_f_) {
      best_f_ = f;
      best_ = candidate;
      summary_->best_candidate = static_cast<int>(index);
    }
    return f;
  }

  // f values a and b (mm^2) agree to the certificate's tolerance.
  bool SameObjective(double a, double b) const {
    return std::fabs(a - b) <=
           options_.gap_tolerance_relative * (scale2_ + std::min(a, b));
  }

  bool has_best() const { return std::isfinite(best_f_); }
  const Pose& best() const { return best_; }
  // f (eq. 4, mm^2) of best().
  double best_objective() const { return best_f_; }

 private:
  bool WithinGap(double f, double fraction) const {
    return f - summary_->lower_bound_mm2 <=
           fraction * options_.gap_tolerance_relative * (scale2_ + f);
  }

  // Inside up to round-off: exact fits of the body ended up to 3e-10 rad
  // outside a limit, which cost them the three further solves.
  bool ConvergedInsideLimits(const Pose& pose,
                             const LocalIkSolver::Summary& local) const {
    constexpr double kRoundOffRad = 1e-9;
    return local.starts.size() == 1 &&
           local.starts[0].termination_type == ceres::CONVERGENCE &&
           MaxLimitViolation(skeleton_, pose) <= kRoundOffRad;
  }

  // Refine's two paths; each refines *pose in place and returns its f.
  double BoundedPath(Pose* pose) const {
    LocalIkSolver::Summary local_summary;
    LocalIkSolver::Solve(hard_, skeleton_, observations_, pose, &local_summary);
    return ObjectiveF(skeleton_, observations_, *pose);
  }

  double PenaltyPath(Pose* pose_inout) const {
    Pose& pose = *pose_inout;
    LocalIkSolver::Summary local_summary;
    LocalIkSolver::Options soft = soft_;
    for (int step = 0; step < 3; ++step) {
      LocalIkSolver::Solve(soft, skeleton_, observations_, &pose,
                           &local_summary);
      // Converged inside the limits: the penalty is zero near the pose, so
      // neither a stiffer penalty nor the bounded polish changes the
      // objective there; each would end after one Ceres iteration (the
      // three extra solves were half of SDP-IK's time on noise-free hands).
      if (ConvergedInsideLimits(pose, local_summary)) {
        WrapPoseIntoLimits(skeleton_, &pose);  // Round-off outside.
        return ObjectiveF(skeleton_, observations_, pose);
      }
      soft.limit_weight *= 100.0;
    }
    WrapPoseIntoLimits(skeleton_, &pose);
    return BoundedPath(&pose);
  }

  const Skeleton& skeleton_;
  const Observations& observations_;
  const SdpIkProblem::Options& options_;
  const double scale2_;
  SdpIkProblem::Summary* summary_;
  // Every joint observed: the bounded path first (Refine).
  const bool bounded_first_;
  LocalIkSolver::Options hard_;
  LocalIkSolver::Options soft_;
  double best_f_ = std::numeric_limits<double>::infinity();
  Pose best_;
};

// Appends the rounding candidates to summary->candidates (rounded cost, the
// SDP's inner iterations; the i-th at summary index first + i, first the
// size before) and returns their i, lowest rounded cost first.
std::vector<size_t> AddRoundedCandidates(
    const Skeleton& skeleton, const Observations& observations,
    const std::vector<RoundedPose>& rounded, int sdp_iterations,
    SdpIkProblem::Summary* summary) {
  std::vector<size_t> order;
  std::vector<double> cost;
  for (const RoundedPose& r : rounded) {
    SdpIkProblem::Candidate candidate;
    candidate.method = r.method;
    candidate.sdp_iterations = sdp_iterations;
    candidate.rounded_cost_mm = Cost15(skeleton, observations, r.pose);
    order.push_back(order.size());
    cost.push_back(candidate.rounded_cost_mm);
    summary->candidates.push_back(candidate);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return cost[a] < cost[b]; });
  return order;
}

}  // namespace

namespace {

// Calls the checkpoint once at each of the early-stop inner-iteration
// counts, inside the solve (the SDP then continues exactly as without it).
class EarlyStopCallback : public sdp::IterationCallback {
 public:
  EarlyStopCallback(
      const std::vector<int>& iterations,
      const std::function<bool(const sdp::Solution&, int)>& checkpoint)
      : iterations_(iterations), checkpoint_(checkpoint) {}

  sdp::CallbackReturnType operator()(const sdp::IterationSummary& summary,
                                     const sdp::Solution& current) override {
    if (next_ >= iterations_.size() ||
        summary.inner_iterations < iterations_[next_]) {
      return sdp::CallbackReturnType::kContinue;
    }
    while (next_ < iterations_.size() &&
           summary.inner_iterations >= iterations_[next_]) {
      ++next_;
    }
    const Clock::time_point start = Clock::now();
    const bool stop = checkpoint_(current, summary.inner_iterations);
    time_ms_ += MillisecondsSince(start);
    if (!stop) return sdp::CallbackReturnType::kContinue;
    stopped_at_ = summary.inner_iterations;
    return sdp::CallbackReturnType::kTerminateSuccessfully;
  }

  double time_ms() const { return time_ms_; }
  int stopped_at() const { return stopped_at_; }

 private:
  const std::vector<int>& iterations_;
  const std::function<bool(const sdp::Solution&, int)>& checkpoint_;
  size_t next_ = 0;
  double time_ms_ = 0.0;
  int stopped_at_ = -1;
};

}  // namespace

void SdpIkProblem::SolveSdp(const IkRelaxation& relaxation,
                            const std::vector<int>& early_stop_iterations,
                            const Checkpoint& checkpoint,
                            sdp::Solution* solution, Summary* summary) {
  sdp::Solver::Options sdp_options =
      relaxation.type() == RelaxationType::kMoment ? options_.moment_sdp
                                                   : options_.sdp;
  sdp_options.warm_start = options_.warm_start;
  EarlyStopCallback callback(early_stop_iterations, checkpoint);
  if (!early_stop_iterations.empty()) {
    sdp_options.callbacks.push_back(&callback);
    // Called only where a check can fall (each call copies the factors):
    // every gcd of the check iterations.
    int interval = 0;
    for (int it : early_stop_iterations) interval = std::gcd(interval, it);
    sdp_options.callback_inner_interval = std::max(1, interval);
  }
  const Clock::time_point start = Clock::now();
  sdp::Solver::Solve(sdp_options, relaxation.problem(), solution,
                     &summary->sdp_summary, &sdp_cache_[relaxation_index()]);
  summary->sdp_ms = MillisecondsSince(start) - callback.time_ms();
  summary->sdp_early_stop_iterations = callback.stopped_at();
}

bool SdpIkProblem::Run(const Observations& observations, bool refine,
                       Pose* pose, Summary* summary) {
  const Clock::time_point start = Clock::now();
  *summary = Summary();
  std::string error;
  if (!options_.IsValid(&error)) {
    summary->message = "invalid options: " + error;
    return false;
  }
  if (!ValidateObservations(*skeleton_, observations, &error)) {
    summary->message = "invalid observations: " + error;
    return false;
  }

  // 1. Relaxation. Observing the same joints as the last solve (ik_bench,
  // tracking) changes only its objective; the SDP's cache then reuses the
  // compiled constraints.
  Clock::time_point stage = Clock::now();
  IkRelaxation* const relaxation = PrepareRelaxation(observations, &error);
  if (relaxation == nullptr) {
    summary->message = "relaxation: " + error;
    return false;
  }
  summary->relaxation_type = relaxation->type();
  summary->relaxation_ms = MillisecondsSince(stage);
  summary->length_scale_mm = relaxation->length_scale_mm();
  summary->num_fixed_dofs = relaxation->num_fixed_dofs();

  // 2. Burer-Monteiro staircase, with early stops: f is a sum of squares, so
  // 0 bounds it below and an exact fit certifies itself. At each of
  // options.early_stop_iterations the SDP's iterate is rounded and its best
  // candidate refined; once that is within a thousandth of the tolerance of
  // 0, the SDP stops there (docs/sdp_ik.md Sec. 3.1).
  summary->lower_bound_mm2 = 0.0;
  Refiner refiner(*skeleton_, observations, options_,
                  relaxation->length_scale_mm(), summary);
  const double scale2 =
      relaxation->length_scale_mm() * relaxation->length_scale_mm();
  Random early_random(options_.seed + 1);
  auto checkpoint = [&](const sdp::Solution& iterate, int iterations) {
    Clock::time_point t = Clock::now();
    const std::vector<RoundedPose> rounded = relaxation->Round(iterate);
    const size_t first = summary->candidates.size();
    const std::vector<size_t> order = AddRoundedCandidates(
        *skeleton_, observations, rounded, iterations, summary);
    summary->rounding_ms += MillisecondsSince(t);
    if (order.empty()) return false;
    t = Clock::now();
    const double best_before = refiner.best_objective();
    const double f_first =
        refiner.Refine(rounded[order.front()].pose, first + order.front());
    // More candidates of this iterate, unless the first repeated the best f
    // of the earlier stops (a noisy fit or a stable local minimum).
    if (!refiner.SameObjective(f_first, best_before)) {
      for (size_t c = 1;
           c < order.size() &&
           c < static_cast<size_t>(options_.early_stop_candidates) &&
           !refiner.BestWithinGap(1e-3);
           ++c) {
        refiner.Refine(rounded[order[c]].pose, first + order[c]);
      }
    }
    // A miss by f <= early_stop_redraw_relative L^2 (e.g. the CMU wrist
    // flipped by 140 deg at 0.32 mm, a body limb in the wrong basin) gets
    // early_stop_redraws starts with one joint near the worst fit redrawn,
    // as the fallback does, so that the SDP can stop here.
    for (int k = 0;
         k < options_.early_stop_redraws && !refiner.BestWithinGap(1e-3) &&
         refiner.best_objective() <=
             options_.early_stop_redraw_relative * scale2;
         ++k) {
      Pose redrawn;
      if (!RedrawJointNearWorstFit(*skeleton_, observations, refiner.best(), k,
                                   &early_random, &redrawn)) {
        break;
      }
      redrawn.world_t_root = relaxation->OptimalRootTranslation(redrawn);
      Candidate candidate;
      candidate.method = RoundingMethod::kRandomStart;
      candidate.sdp_iterations = iterations;
      candidate.rounded_cost_mm = Cost15(*skeleton_, observations, redrawn);
      summary->candidates.push_back(candidate);
      refiner.Refine(redrawn, summary->candidates.size() - 1);
    }
    summary->refinement_ms += MillisecondsSince(t);
    return refiner.BestWithinGap(1e-3);
  };
  sdp::Solution solution;
  sdp::Solution& warm_start = warm_start_[relaxation_index()];
  if (options_.warm_start) solution = warm_start;
  SolveSdp(*relaxation,
           refine ? options_.early_stop_iterations : std::vector<int>(),
           checkpoint, &solution, summary);
  summary->sdp_warm_started = summary->sdp_summary.warm_started;
  const bool stopped_early = summary->sdp_early_stop_iterations >= 0;
  // A failed SDP still gives a pose: the fallback starts below, reported as
  // not certified.
  const bool sdp_usable =
      summary->sdp_summary.IsSolutionUsable() && !solution.empty();
  std::string sdp_failure;
  if (sdp_usable) {
    warm_start = solution;
    summary->sdp_objective = summary->sdp_summary.primal_objective;
  } else {
    warm_start = sdp::Solution();
    sdp_failure = "SDP solver failed (" + summary->sdp_summary.message + ")";
  }
  const double dual_bound = summary->sdp_summary.dual_bound;
  // f >= 0 is a lower bound too: an exact fit is certified even where the
  // SDP gave no (or a weak) bound.
  summary->sdp_lower_bound_mm2 = sdp_usable && std::isfinite(dual_bound)
                                     ? relaxation->ToMm2(dual_bound)
                                     : -std::numeric_limits<double>::infinity();
  summary->lower_bound_mm2 = std::max(0.0, summary->sdp_lower_bound_mm2);

  // 3. Rounding of the SDP's final solution (not needed after an early stop:
  // its pose is already an exact fit).
  stage = Clock::now();
  std::vector<RoundedPose> rounded;
  std::vector<size_t> order;
  const size_t first_final = summary->candidates.size();
  if (sdp_usable && !stopped_early) {
    rounded = relaxation->Round(solution);
    order =
        AddRoundedCandidates(*skeleton_, observations, rounded,
                             summary->sdp_summary.inner_iterations, summary);
  }
  summary->rounding_ms += MillisecondsSince(stage);

  // 4. Refinement: lowest rounded cost first; the others only while f - d
  // exceeds a thousandth of the certificate's tolerance (on CMU frames a
  // first candidate within the tolerance was 0.09 mm RMS from an exact fit
  // another candidate reached).
  stage = Clock::now();
  if (refine) {
    for (size_t c : order) {
      if (refiner.has_best() &&
          (!options_.refine_all_candidates || refiner.BestWithinGap(1e-3))) {
        break;
      }
      refiner.Refine(rounded[c].pose, first_final + c);
    }
  }
  Random random(options_.seed);
  Pose best;
  if (refiner.has_best()) {
    best = refiner.best();
  } else if (!order.empty()) {
    best = rounded[order.front()].pose;
    summary->best_candidate = static_cast<int>(first_final + order.front());
  } else {
    best = RandomStart(*skeleton_, observations, &random);
  }
  summary->refinement_ms += MillisecondsSince(stage);

  // 5. Certificate; when it fails, the fallback starts, then certify again.
  auto certify = [&]() {
    summary->cost_mm = Cost15(*skeleton_, observations, best);
    summary->objective_f_mm2 = ObjectiveF(*skeleton_, observations, best);
    summary->max_limit_violation_rad = MaxLimitViolation(*skeleton_, best);
    summary->gap_tolerance_mm2 =
        options_.gap_tolerance_relative * (scale2 + summary->objective_f_mm2);
    summary->gap_mm2 = summary->objective_f_mm2 - summary->lower_bound_mm2;
    // A certificate needs finite numbers: inf <= inf is no proof.
    summary->certified = summary->max_limit_violation_rad == 0.0 &&
                         std::isfinite(summary->objective_f_mm2) &&
                         std::isfinite(summary->lower_bound_mm2) &&
                         summary->gap_mm2 <= summary->gap_tolerance_mm2;
  };
  certify();
  const bool have_rounding = summary->candidates.size() > 0;
  const int fallback_starts =
      have_rounding ? options_.fallback_random_starts
                    : std::max(1, options_.fallback_random_starts);
  if (refine && !summary->certified && fallback_starts > 0) {
    stage = Clock::now();
    // Three kinds of start in turn, stopping as soon as the certificate
    // holds: the best pose so far with one joint near its worst-fitted
    // observation redrawn (RedrawJointNearWorstFit), the best pose so far
    // with every angle perturbed (the rounding is often near a good basin),
    // and a uniform random pose.
    // Where the bound explains most of f (d >= f / 2: noisy fits, whose
    // relaxation is nearly tight), also stop after options.fallback_patience
    // starts in a row that did not lower f by more than the tolerance. Not
    // where d << f: there a local minimum is likely (noise-free body, all
    // observed: f = 1035 mm^2 and d = 0 on a pose whose exact fit the 19th
    // start found).
    int since_improvement = 0;
    for (int k = 0; k < fallback_starts && !summary->certified &&
                    since_improvement < options_.fallback_patience;
         ++k) {
      const int kind = have_rounding ? k % 3 : 2;
      Pose start;
      if (kind == 0 && RedrawJointNearWorstFit(*skeleton_, observations, best,
                                               k / 3, &random, &start)) {
        start.world_t_root = relaxation->OptimalRootTranslation(start);
      } else if (kind == 1) {
        start = best;
        for (int d = 0; d < skeleton_->num_dofs(); ++d) {
          const DofInfo& info = skeleton_->dof(d);
          start.angles[d] = std::min(
              info.upper,
              std::max(info.lower,
                       start.angles[d] + options_.fallback_perturbation_rad *
                                             random.Normal()));
        }
        start.world_t_root = relaxation->OptimalRootTranslation(start);
      } else {
        start = RandomStart(*skeleton_, observations, &random);
      }
      Candidate candidate;
      candidate.method = RoundingMethod::kRandomStart;
      candidate.rounded_cost_mm = Cost15(*skeleton_, observations, start);
      summary->candidates.push_back(candidate);
      const double f_before = refiner.best_objective();
      refiner.Refine(start, summary->candidates.size() - 1);
      const bool improved =
          refiner.best_objective() < f_before &&
          !refiner.SameObjective(refiner.best_objective(), f_before);
      const bool explained =
          summary->lower_bound_mm2 >= 0.5 * refiner.best_objective();
      since_improvement = improved || !explained ? 0 : since_improvement + 1;
      best = refiner.best();
      ++summary->fallback_starts_used;
      certify();
    }
    summary->refinement_ms += MillisecondsSince(stage);
    certify();
  }
  // The next solve's warm start: the SDP's own solution, unless none of its
  // roundings led to the pose and a fallback start did. That solution
  // (converged on a high-rank face, or stopped by the limit) then rounds
  // badly for the next frame too: per-frame SDP-IK on CMU 02_01 stayed so
  // for 25 frames in a row (each SDP to convergence or its limit, ~0.8 s,
  // then a fallback). The next solve starts cold instead.
  if (summary->best_candidate >= 0 &&
      summary->candidates[summary->best_candidate].is_fallback_start()) {
    ResetWarmStart();
  }
  *pose = best;
  if (summary->certified) {
    summary->status = Status::kCertifiedGlobalOptimum;
    summary->message =
        stopped_early
            ? "exact fit (f within tolerance of 0): globally optimal; SDP "
              "stopped early"
            : "f - d within tolerance: globally optimal";
  } else {
    summary->status = Status::kNotCertified;
    std::ostringstream why;
    if (!sdp_failure.empty()) {
      why << sdp_failure;
    } else if (!std::isfinite(summary->lower_bound_mm2)) {
      why << "the SDP gave no finite lower bound ("
          << sdp::TerminationTypeToString(summary->sdp_summary.termination_type)
          << ")";
    } else if (summary->max_limit_violation_rad > 0.0) {
      why << "the pose violates a limit by " << summary->max_limit_violation_rad
          << " rad";
    } else {
      why << "gap f - d = " << summary->gap_mm2 << " mm^2 > tolerance "
          << summary->gap_tolerance_mm2
          << " mm^2 (relaxation not tight here, or the refinement missed the "
             "optimum)";
    }
    summary->message = why.str();
  }
  summary->total_ms = MillisecondsSince(start);
  return true;
}

std::string SdpIkProblem::Summary::BriefReport() const {
  char sdp[96];
  if (sdp_early_stop_iterations >= 0) {
    std::snprintf(sdp, sizeof(sdp), "SDP stopped early at %d iterations",
                  sdp_early_stop_iterations);
  } else {
    std::snprintf(sdp, sizeof(sdp), "SDP %s",
                  sdp::TerminationTypeToString(sdp_summary.termination_type));
  }
  char buffer[512];
  std::snprintf(
      buffer, sizeof(buffer),
      "SDP-IK: %s, cost %.6g mm, f %.6g mm^2, lower bound %.6g "
      "mm^2, gap %.3g mm^2 (tol %.3g); %s, rank %d; %.3f ms "
      "(sdp %.3f, rounding %.3f, refinement %.3f)",
      StatusToString(status), cost_mm, objective_f_mm2, lower_bound_mm2,
      gap_mm2, gap_tolerance_mm2, sdp,
      sdp_summary.final_ranks.empty() ? 0 : sdp_summary.final_ranks[0],
      total_ms, sdp_ms, rounding_ms, refinement_ms);
  return buffer;
}

std::string SdpIkProblem::Summary::FullReport() const {
  std::ostringstream out;
  out << "SDP-IK report\n";
  out << "  status                 " << StatusToString(status) << "\n";
  out << "  message                " << message << "\n";
  out << "  relaxation             " << RelaxationTypeToString(relaxation_type)
      << "\n";
  out << "  cost (15)              " << cost_mm << " mm\n";
  out << "  objective f (4)        " << objective_f_mm2 << " mm^2\n";
  out << "  lower bound d          " << lower_bound_mm2 << " mm^2\n";
  out << "  gap f - d              " << gap_mm2 << " mm^2 (tolerance "
      << gap_tolerance_mm2 << ")\n";
  out << "  SDP objective          " << sdp_objective << " (length unit "
      << length_scale_mm << " mm)\n";
  out << "  tie-break fixed DOFs   " << num_fixed_dofs << "\n";
  out << "  max limit violation    " << max_limit_violation_rad << " rad\n";
  if (sdp_early_stop_iterations >= 0) {
    out << "  SDP early stop         after " << sdp_early_stop_iterations
        << " inner iterations (exact fit)\n";
  }
  for (size_t c = 0; c < candidates.size(); ++c) {
    out << "  candidate " << RoundingMethodToString(candidates[c].method);
    if (candidates[c].sdp_iterations >= 0) {
      out << " (SDP iterate " << candidates[c].sdp_iterations << ")";
    }
    out << ": rounded " << candidates[c].rounded_cost_mm << " mm, ";
    if (candidates[c].refined_cost_mm >= 0.0) {
      out << "refined " << candidates[c].refined_cost_mm << " mm";
    } else {
      out << "not refined";
    }
    out << (static_cast<int>(c) == best_candidate ? "  (best)" : "") << "\n";
  }
  out << "  time                   " << total_ms << " ms (relaxation "
      << relaxation_ms << ", sdp " << sdp_ms << ", rounding " << rounding_ms
      << ", refinement " << refinement_ms << ")\n";
  out << sdp_summary.FullReport();
  return out.str();
}

}  // namespace ceres_ik
