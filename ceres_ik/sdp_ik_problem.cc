#include "ceres_ik/sdp_ik_problem.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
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
}

bool SdpIkProblem::Options::IsValid(std::string* error) const {
  if (!relaxation.IsValid(error)) return false;
  if (!sdp.IsValid(error)) return false;
  if (!(limit_weight >= 0.0) || !std::isfinite(limit_weight)) {
    *error = "limit_weight must be finite and >= 0";
    return false;
  }
  if (max_refinement_iterations <= 0) {
    *error = "max_refinement_iterations must be > 0";
    return false;
  }
  if (!(gap_tolerance_relative >= 0.0)) {
    *error = "gap_tolerance_relative must be >= 0";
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
  AddIkProblem(*skeleton_, observations, problem_options, pose, problem,
               blocks);
  return true;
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

  // 1. Relaxation.
  Clock::time_point stage = Clock::now();
  if (!Relaxation::Build(*skeleton_, observations, options_.relaxation,
                         &relaxation_, &error)) {
    summary->message = "relaxation: " + error;
    return false;
  }
  summary->relaxation_ms = MillisecondsSince(stage);
  summary->length_scale_mm = relaxation_.length_scale_mm();
  summary->num_fixed_dofs = relaxation_.num_fixed_dofs();

  // 2. Burer-Monteiro staircase.
  stage = Clock::now();
  sdp::Solution solution;
  if (options_.warm_start) solution = warm_start_;
  sdp::Solver::Options sdp_options = options_.sdp;
  sdp_options.warm_start = options_.warm_start;
  sdp::Solver::Solve(sdp_options, relaxation_.problem(), &solution,
                     &summary->sdp_summary);
  summary->sdp_ms = MillisecondsSince(stage);
  summary->sdp_warm_started = summary->sdp_summary.warm_started;
  // A failed SDP still gives a pose: the fallback starts below, reported as
  // not certified.
  const bool sdp_usable =
      summary->sdp_summary.IsSolutionUsable() && !solution.empty();
  std::string sdp_failure;
  if (sdp_usable) {
    warm_start_ = solution;
    summary->sdp_objective = summary->sdp_summary.primal_objective;
  } else {
    warm_start_ = sdp::Solution();
    sdp_failure = "SDP solver failed (" + summary->sdp_summary.message + ")";
  }
  const double dual_bound = summary->sdp_summary.dual_bound;
  // f is a sum of squares, so 0 is a lower bound too: an exact fit is
  // certified even where the SDP gave no (or a weak) bound.
  summary->sdp_lower_bound_mm2 = sdp_usable && std::isfinite(dual_bound)
                                     ? relaxation_.ToMm2(dual_bound)
                                     : -std::numeric_limits<double>::infinity();
  summary->lower_bound_mm2 = std::max(0.0, summary->sdp_lower_bound_mm2);

  // 3. Rounding.
  stage = Clock::now();
  std::vector<RoundedPose> rounded;
  if (sdp_usable) rounded = RoundSolution(*skeleton_, relaxation_, solution);
  int best_rounded = -1;
  for (size_t c = 0; c < rounded.size(); ++c) {
    Candidate candidate;
    candidate.method = rounded[c].method;
    candidate.rounded_cost_mm =
        Cost15(*skeleton_, observations, rounded[c].pose);
    summary->candidates.push_back(candidate);
    if (best_rounded < 0 ||
        candidate.rounded_cost_mm <
            summary->candidates[best_rounded].rounded_cost_mm) {
      best_rounded = static_cast<int>(c);
    }
  }
  summary->rounding_ms = MillisecondsSince(stage);

  // 4. Refinement.
  stage = Clock::now();
  Random random(options_.seed);
  Pose best = best_rounded >= 0
                  ? rounded[best_rounded].pose
                  : RandomStart(*skeleton_, observations, &random);
  summary->best_candidate = best_rounded;
  LocalIkSolver::Options hard;
  hard.limit_weight = options_.limit_weight;
  hard.hard_limits = true;
  hard.max_iterations = options_.max_refinement_iterations;
  // Ceres' projected steps stall where the optimum lies on a limit (measured
  // on hand-end poses: 0.01-0.05 mm from an exact fit, "parameter tolerance
  // reached"); then a second try runs with the limits as the eq. (16)
  // penalty and, from that pose wrapped into the limits, bounded again.
  LocalIkSolver::Options soft = hard;
  soft.hard_limits = false;
  const double scale2 =
      relaxation_.length_scale_mm() * relaxation_.length_scale_mm();
  // f - d within `fraction` of the certificate's tolerance.
  auto within_gap = [&](const Pose& p, double fraction) {
    const double f = ObjectiveF(*skeleton_, observations, p);
    return f - summary->lower_bound_mm2 <=
           fraction * options_.gap_tolerance_relative * (scale2 + f);
  };
  double best_cost = std::numeric_limits<double>::infinity();
  auto refine_candidate = [&](Pose candidate, size_t index) {
    const Pose start = candidate;
    LocalIkSolver::Summary local_summary;
    LocalIkSolver::Solve(hard, *skeleton_, observations, &candidate,
                         &local_summary);
    // A stall inside the tolerance is retried too: on CMU frames (L about
    // 1 m) the tolerance allows 0.02 mm RMS where an exact fit exists.
    if (!within_gap(candidate, 1e-3)) {
      Pose second = start;
      LocalIkSolver::Solve(soft, *skeleton_, observations, &second,
                           &local_summary);
      WrapPoseIntoLimits(*skeleton_, &second);
      LocalIkSolver::Solve(hard, *skeleton_, observations, &second,
                           &local_summary);
      if (ObjectiveF(*skeleton_, observations, second) <
          ObjectiveF(*skeleton_, observations, candidate)) {
        candidate = second;
      }
    }
    const double cost = Cost15(*skeleton_, observations, candidate);
    summary->candidates[index].refined_cost_mm = cost;
    if (cost < best_cost) {
      best_cost = cost;
      best = candidate;
      summary->best_candidate = static_cast<int>(index);
    }
  };
  if (refine && best_rounded >= 0) {
    // Lowest rounded cost first; the others only while f - d exceeds a
    // thousandth of the certificate's tolerance (on CMU frames a first
    // candidate within the tolerance was 0.09 mm RMS from an exact fit
    // another candidate reached).
    std::vector<size_t> order(rounded.size());
    for (size_t c = 0; c < order.size(); ++c) order[c] = c;
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      return summary->candidates[a].rounded_cost_mm <
             summary->candidates[b].rounded_cost_mm;
    });
    for (size_t c : order) {
      if (c != order.front() &&
          (!options_.refine_all_candidates || within_gap(best, 1e-3))) {
        break;
      }
      refine_candidate(rounded[c].pose, c);
    }
  }
  summary->refinement_ms = MillisecondsSince(stage);
  // 5. Certificate; when it fails, the fallback starts, then certify again.
  auto certify = [&]() {
    summary->cost_mm = Cost15(*skeleton_, observations, best);
    summary->objective_f_mm2 = ObjectiveF(*skeleton_, observations, best);
    summary->max_limit_violation_rad = MaxLimitViolation(*skeleton_, best);
    summary->gap_tolerance_mm2 =
        options_.gap_tolerance_relative * (scale2 + summary->objective_f_mm2);
    summary->gap_mm2 = summary->objective_f_mm2 - summary->lower_bound_mm2;
    summary->certified = summary->max_limit_violation_rad == 0.0 &&
                         summary->gap_mm2 <= summary->gap_tolerance_mm2;
  };
  certify();
  const int fallback_starts = rounded.empty()
                                  ? std::max(1, options_.fallback_random_starts)
                                  : options_.fallback_random_starts;
  if (refine && !summary->certified && fallback_starts > 0) {
    stage = Clock::now();
    // Three kinds of start in turn, stopping as soon as the certificate
    // holds: the best pose so far with one joint near its worst-fitted
    // observation redrawn (RedrawJointNearWorstFit), the best pose so far
    // with every angle perturbed (the rounding is often near a good basin),
    // and a uniform random pose.
    for (int k = 0; k < fallback_starts && !summary->certified; ++k) {
      Candidate candidate;
      candidate.method = RoundingMethod::kRandomStart;
      const int kind = rounded.empty() ? 2 : k % 3;
      Pose start;
      if (kind == 0 && RedrawJointNearWorstFit(*skeleton_, observations, best,
                                               k / 3, &random, &start)) {
        start.world_t_root = relaxation_.OptimalRootTranslation(start);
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
        start.world_t_root = relaxation_.OptimalRootTranslation(start);
      } else {
        start = RandomStart(*skeleton_, observations, &random);
      }
      summary->candidates.push_back(candidate);
      summary->candidates.back().rounded_cost_mm =
          Cost15(*skeleton_, observations, start);
      refine_candidate(start, summary->candidates.size() - 1);
      ++summary->fallback_starts_used;
      certify();
    }
    summary->refinement_ms += MillisecondsSince(stage);
    certify();
  }
  *pose = best;
  if (summary->certified) {
    summary->status = Status::kCertifiedGlobalOptimum;
    summary->message = "f - d within tolerance: globally optimal";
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
  char buffer[512];
  std::snprintf(
      buffer, sizeof(buffer),
      "SDP-IK: %s, cost %.6g mm, f %.6g mm^2, lower bound %.6g "
      "mm^2, gap %.3g mm^2 (tol %.3g); SDP %s rank %d; %.3f ms "
      "(sdp %.3f, rounding %.3f, refinement %.3f)",
      StatusToString(status), cost_mm, objective_f_mm2, lower_bound_mm2,
      gap_mm2, gap_tolerance_mm2,
      sdp::TerminationTypeToString(sdp_summary.termination_type),
      sdp_summary.final_ranks.empty() ? 0 : sdp_summary.final_ranks[0],
      total_ms, sdp_ms, rounding_ms, refinement_ms);
  return buffer;
}

std::string SdpIkProblem::Summary::FullReport() const {
  std::ostringstream out;
  out << "SDP-IK report\n";
  out << "  status                 " << StatusToString(status) << "\n";
  out << "  message                " << message << "\n";
  out << "  cost (15)              " << cost_mm << " mm\n";
  out << "  objective f (4)        " << objective_f_mm2 << " mm^2\n";
  out << "  lower bound d          " << lower_bound_mm2 << " mm^2\n";
  out << "  gap f - d              " << gap_mm2 << " mm^2 (tolerance "
      << gap_tolerance_mm2 << ")\n";
  out << "  SDP objective          " << sdp_objective << " (length unit "
      << length_scale_mm << " mm)\n";
  out << "  tie-break fixed DOFs   " << num_fixed_dofs << "\n";
  out << "  max limit violation    " << max_limit_violation_rad << " rad\n";
  for (size_t c = 0; c < candidates.size(); ++c) {
    out << "  candidate " << RoundingMethodToString(candidates[c].method)
        << ": rounded " << candidates[c].rounded_cost_mm << " mm, ";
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
