#include "ceres_ik/local_ik.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "ceres/ceres.h"
#include "ceres_ik/ik_problem.h"
#include "ceres_ik/internal/ceres_settings_check.h"
#include "ceres_ik/internal/enum_names.h"
#include "ceres_ik/internal/stopwatch.h"
#include "ceres_ik/synthetic.h"

namespace ceres_ik {
namespace {

using internal::MillisecondsSince;

constexpr internal::EnumName<LocalMethod> kMethodNames[] = {
    {LocalMethod::kLevenbergMarquardt, "lm"},
    {LocalMethod::kDogleg, "dogleg"},
    {LocalMethod::kSteepestDescent, "steepest_descent"},
    {LocalMethod::kNonlinearConjugateGradient, "ncg"},
    {LocalMethod::kLbfgs, "lbfgs"},
    {LocalMethod::kBfgs, "bfgs"},
};

// Parameters (root 6 + DOFs) from which sparse normal equations pay: the
// limbs of a tree decouple in J^T J. Measured, ik_bench noise-free, 50
// poses: body (39) SDP-IK median 13.0 -> 10.2 ms (all observed), 4.2 -> 3.6
// ms (end effectors), one local start 1.46 -> 1.27 ms; hand (26) 0.59 ->
// 0.63 ms, so it stays dense.
constexpr int kSparseNormalEquationsFrom = 32;

ceres::Solver::Options CeresOptions(const LocalIkSolver::Options& options,
                                    const Skeleton& skeleton) {
  ceres::Solver::Options ceres_options;
  internal::SetCeresSettings(options, &ceres_options);
  ceres_options.logging_type = ceres::SILENT;
  ceres_options.minimizer_progress_to_stdout = false;
  ceres_options.num_threads = 1;
  ceres_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  if (skeleton.num_dofs() + 6 >= kSparseNormalEquationsFrom &&
      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    ceres_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    ceres_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  }
  switch (options.method) {
    case LocalMethod::kLevenbergMarquardt:
      ceres_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
      break;
    case LocalMethod::kDogleg:
      ceres_options.trust_region_strategy_type = ceres::DOGLEG;
      break;
    case LocalMethod::kSteepestDescent:
      ceres_options.minimizer_type = ceres::LINE_SEARCH;
      ceres_options.line_search_direction_type = ceres::STEEPEST_DESCENT;
      break;
    case LocalMethod::kNonlinearConjugateGradient:
      ceres_options.minimizer_type = ceres::LINE_SEARCH;
      ceres_options.line_search_direction_type =
          ceres::NONLINEAR_CONJUGATE_GRADIENT;
      break;
    case LocalMethod::kLbfgs:
      ceres_options.minimizer_type = ceres::LINE_SEARCH;
      ceres_options.line_search_direction_type = ceres::LBFGS;
      break;
    case LocalMethod::kBfgs:
      ceres_options.minimizer_type = ceres::LINE_SEARCH;
      ceres_options.line_search_direction_type = ceres::BFGS;
      break;
  }
  if (ceres_options.minimizer_type == ceres::LINE_SEARCH) {
    // Line-search minimisers count every iteration as one gradient step; the
    // paper's time budget, not an iteration cap, is what limits them.
    ceres_options.max_num_iterations =
        std::max(options.max_iterations, 100 * options.max_iterations);
  }
  return ceres_options;
}

// Runs Ceres on a problem built over `pose` and fills `report`; restores the
// start if Ceres leaves a non-finite pose.
void RunOneStart(const ceres::Solver::Options& ceres_options,
                 const Skeleton& skeleton, const Observations& observations,
                 ceres::Problem* problem, Pose* pose,
                 LocalIkSolver::StartReport* report, std::string* message) {
  const auto start = std::chrono::steady_clock::now();
  const Pose initial = *pose;
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(ceres_options, problem, &ceres_summary);
  pose->world_R_root.normalize();
  // Full-circle DOFs are unbounded, and the penalty's answers may sit a turn
  // away from their interval: the same rotation, reported inside it.
  WrapAnglesTowardLimits(skeleton, pose);
  if (!pose->IsValidFor(skeleton)) {
    *pose = initial;
    report->termination_type = ceres::FAILURE;
    *message = "Ceres produced a non-finite pose; start restored";
  } else {
    report->termination_type = ceres_summary.termination_type;
    *message = ceres_summary.message;
  }
  report->iterations = static_cast<int>(ceres_summary.iterations.size());
  report->cost_mm = Cost15(skeleton, observations, *pose);
  report->max_error_mm = MaxJointError(skeleton, observations, *pose);
  report->time_ms = MillisecondsSince(start);
}

bool CheckInputs(const LocalIkSolver::Options& options,
                 const Skeleton& skeleton, const Observations& observations,
                 LocalIkSolver::Summary* summary) {
  std::string error;
  if (!options.IsValid(&error)) {
    summary->message = "invalid options: " + error;
    return false;
  }
  if (!ValidateObservations(skeleton, observations, &error)) {
    summary->message = "invalid observations: " + error;
    return false;
  }
  return true;
}

void FinishSummary(const LocalIkSolver::Options& options,
                   const Skeleton& skeleton, const Observations& observations,
                   const Pose& pose, LocalIkSolver::Summary* summary) {
  summary->cost_mm = Cost15(skeleton, observations, pose);
  summary->objective_f_mm2 = ObjectiveF(skeleton, observations, pose);
  summary->max_error_mm = MaxJointError(skeleton, observations, pose);
  summary->max_limit_violation_rad = MaxLimitViolation(skeleton, pose);
  summary->hard_limits = options.hard_limits;
  summary->exact_fit_tolerance_mm = options.exact_fit_tolerance_mm;
  summary->num_exact_starts = 0;
  for (const LocalIkSolver::StartReport& s : summary->starts) {
    if (s.max_error_mm >= 0.0 &&
        s.max_error_mm <= options.exact_fit_tolerance_mm) {
      ++summary->num_exact_starts;
    }
  }
}

}  // namespace

const char* LocalMethodToString(LocalMethod method) {
  return internal::EnumToString(kMethodNames, method);
}

bool LocalMethodFromString(const std::string& text, LocalMethod* method) {
  return internal::EnumFromString(kMethodNames, text, method);
}

bool LocalIkSolver::Options::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  std::string settings;
  if (!internal::CheckCeresSettings(*this, &settings)) return fail(settings);
  if (num_starts < 1) return fail("num_starts must be >= 1");
  if (hard_limits && method != LocalMethod::kLevenbergMarquardt &&
      method != LocalMethod::kDogleg) {
    // Ceres' line-search minimisers take no bounds.
    return fail(
        "hard_limits (the default) needs a trust-region method (lm or "
        "dogleg); line-search methods run with the eq. (16) penalty only "
        "(hard_limits = false)");
  }
  if (!(exact_fit_tolerance_mm >= 0.0)) {
    return fail("exact_fit_tolerance_mm must be >= 0");
  }
  return true;
}

Pose RandomStart(const Skeleton& skeleton, const Observations& observations,
                 Random* random) {
  RandomPoseOptions pose_options;
  pose_options.root_translation_range_mm = 0.0;
  Pose pose = RandomPose(skeleton, pose_options, random);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double weight = 0.0;
  for (const JointObservation& o : observations.joints) {
    if (o.joint == Skeleton::kRoot) {
      pose.world_t_root = o.position;
      return pose;
    }
    centroid += o.weight * o.position;
    weight += o.weight;
  }
  if (weight > 0.0) pose.world_t_root = centroid / weight;
  return pose;
}

void LocalIkSolver::Solve(const Options& options, const Skeleton& skeleton,
                          const Observations& observations, Pose* pose,
                          Summary* summary) {
  const auto start = std::chrono::steady_clock::now();
  *summary = Summary();
  if (!CheckInputs(options, skeleton, observations, summary)) return;
  if (pose == nullptr || !pose->IsValidFor(skeleton)) {
    summary->message = "invalid initial pose (needs one finite angle per DOF)";
    return;
  }
  // Ceres rejects a start outside the bounds.
  if (options.hard_limits) ProjectAnglesIntoLimits(skeleton, pose);
  IkProblemOptions problem_options;
  problem_options.limit_weight = options.limit_weight;
  problem_options.jacobian = options.jacobian;
  problem_options.hard_limits = options.hard_limits;
  ceres::Problem problem;
  AddIkProblem(skeleton, observations, problem_options, pose, &problem);
  StartReport report;
  RunOneStart(CeresOptions(options, skeleton), skeleton, observations, &problem,
              pose, &report, &summary->message);
  summary->starts.push_back(report);
  summary->num_starts = 1;
  summary->best_start = 0;
  summary->iterations = report.iterations;
  summary->termination_type = report.termination_type;
  FinishSummary(options, skeleton, observations, *pose, summary);
  summary->time_ms = MillisecondsSince(start);
}

void LocalIkSolver::SolveFromRandomStarts(const Options& options,
                                          const Skeleton& skeleton,
                                          const Observations& observations,
                                          Pose* pose, Summary* summary) {
  const auto start = std::chrono::steady_clock::now();
  *summary = Summary();
  if (!CheckInputs(options, skeleton, observations, summary)) return;
  CHECK(pose != nullptr);
  // One problem over one scratch pose; each start only rewrites its values.
  Pose scratch = Pose::Zero(skeleton);
  IkProblemOptions problem_options;
  problem_options.limit_weight = options.limit_weight;
  problem_options.jacobian = options.jacobian;
  problem_options.hard_limits = options.hard_limits;
  ceres::Problem problem;
  AddIkProblem(skeleton, observations, problem_options, &scratch, &problem);
  const ceres::Solver::Options ceres_options = CeresOptions(options, skeleton);
  Random random(options.seed);
  double best_cost = std::numeric_limits<double>::infinity();
  std::string message;
  for (int s = 0; s < options.num_starts; ++s) {
    const Pose initial = RandomStart(skeleton, observations, &random);
    scratch.world_t_root = initial.world_t_root;
    scratch.world_R_root = initial.world_R_root;
    scratch.angles = initial.angles;  // Same size: the block pointers stay.
    StartReport report;
    RunOneStart(ceres_options, skeleton, observations, &problem, &scratch,
                &report, &message);
    summary->starts.push_back(report);
    if (report.termination_type != ceres::FAILURE &&
        report.cost_mm < best_cost) {
      best_cost = report.cost_mm;
      *pose = scratch;
      summary->best_start = s;
      summary->iterations = report.iterations;
      summary->termination_type = report.termination_type;
      summary->message = message;
    }
  }
  summary->num_starts = options.num_starts;
  if (summary->best_start < 0) {
    summary->message = "every start failed; last: " + message;
    summary->time_ms = MillisecondsSince(start);
    return;
  }
  FinishSummary(options, skeleton, observations, *pose, summary);
  summary->time_ms = MillisecondsSince(start);
}

bool LocalIkSolver::Summary::IsSolutionUsable() const {
  return best_start >= 0 && termination_type != ceres::FAILURE &&
         std::isfinite(cost_mm) && cost_mm >= 0.0;
}

std::string LocalIkSolver::Summary::BriefReport() const {
  char buffer[384];
  std::snprintf(
      buffer, sizeof(buffer),
      "Local IK: cost %.6g mm, %d start(s), %d exact (max error "
      "<= %g mm), max error %.4g mm, best start %d: %d iterations, "
      "%s; %.3f ms; limits %s",
      cost_mm, num_starts, num_exact_starts, exact_fit_tolerance_mm,
      max_error_mm, best_start, iterations,
      ceres::TerminationTypeToString(termination_type), time_ms,
      hard_limits ? "as bounds" : "as the eq. (16) penalty (may be violated)");
  return buffer;
}

std::string LocalIkSolver::Summary::FullReport() const {
  std::ostringstream out;
  out << "Local IK report\n";
  out << "  cost (15)              " << cost_mm << " mm\n";
  out << "  objective f (4)        " << objective_f_mm2 << " mm^2\n";
  out << "  limits                 "
      << (hard_limits ? "bounds (constraints)" : "eq. (16) penalty only")
      << "\n";
  out << "  max per-joint error    " << max_error_mm << " mm\n";
  out << "  max limit violation    " << max_limit_violation_rad << " rad\n";
  out << "  starts                 " << num_starts << " (" << num_exact_starts
      << " exact, <= " << exact_fit_tolerance_mm << " mm)\n";
  out << "  best start             " << best_start << "\n";
  out << "  iterations (best)      " << iterations << "\n";
  out << "  termination            "
      << ceres::TerminationTypeToString(termination_type) << "\n";
  out << "  message                " << message << "\n";
  out << "  time                   " << time_ms << " ms\n";
  for (size_t s = 0; s < starts.size(); ++s) {
    char line[160];
    std::snprintf(line, sizeof(line),
                  "    start %3zu: cost %12.6g mm  %4d it  %8.3f ms  %s\n", s,
                  starts[s].cost_mm, starts[s].iterations, starts[s].time_ms,
                  ceres::TerminationTypeToString(starts[s].termination_type));
    out << line;
  }
  return out.str();
}

}  // namespace ceres_ik
