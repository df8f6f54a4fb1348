// Solver::Summary reports and the enum <-> string conversions of solver.h.
#include <cmath>
#include <iomanip>
#include <sstream>
#include <string>

#include "sdp/internal/format.h"
#include "sdp/solver.h"

namespace ceres_ik {
namespace sdp {

using internal::FormatRanks;

const char* TerminationTypeToString(TerminationType type) {
  switch (type) {
    case TerminationType::kConvergence:
      return "CONVERGENCE";
    case TerminationType::kNoConvergence:
      return "NO_CONVERGENCE";
    case TerminationType::kNumericalFailure:
      return "NUMERICAL_FAILURE";
    case TerminationType::kInvalidProblem:
      return "INVALID_PROBLEM";
    case TerminationType::kUserSuccess:
      return "USER_SUCCESS";
    case TerminationType::kUserFailure:
      return "USER_FAILURE";
    case TerminationType::kPrimalInfeasible:
      return "PRIMAL_INFEASIBLE";
  }
  return "UNKNOWN";
}

const char* InnerSolverTypeToString(InnerSolverType type) {
  switch (type) {
    case InnerSolverType::kAutomatic:
      return "AUTOMATIC";
    case InnerSolverType::kTrustRegion:
      return "TRUST_REGION";
    case InnerSolverType::kLbfgs:
      return "LBFGS";
  }
  return "UNKNOWN";
}

const char* ConstraintMethodToString(ConstraintMethod method) {
  switch (method) {
    case ConstraintMethod::kAutomatic:
      return "AUTOMATIC";
    case ConstraintMethod::kAugmentedLagrangian:
      return "AUGMENTED_LAGRANGIAN";
    case ConstraintMethod::kManifold:
      return "MANIFOLD";
  }
  return "UNKNOWN";
}

bool StringToTerminationType(const std::string& s, TerminationType* type) {
  for (TerminationType t :
       {TerminationType::kConvergence, TerminationType::kNoConvergence,
        TerminationType::kNumericalFailure, TerminationType::kInvalidProblem,
        TerminationType::kUserSuccess, TerminationType::kUserFailure,
        TerminationType::kPrimalInfeasible}) {
    if (s == TerminationTypeToString(t)) {
      *type = t;
      return true;
    }
  }
  return false;
}

std::string Solver::Summary::BriefReport() const {
  std::ostringstream os;
  os << std::setprecision(10)
     << "sdp::Solver: " << TerminationTypeToString(termination_type)
     << ", objective " << primal_objective << ", bound " << dual_bound
     << ", gap " << std::setprecision(3) << relative_gap << ", infeasibility "
     << primal_infeasibility << ", ranks " << FormatRanks(final_ranks) << ", "
     << inner_iterations << " iterations, " << std::setprecision(4)
     << total_time_seconds * 1e3 << " ms";
  return os.str();
}

std::string Solver::Summary::FullReport() const {
  std::ostringstream os;
  os << std::setprecision(12);
  os << "sdp::Solver report\n";
  os << "  sense                 " << SenseToString(sense) << "\n";
  os << "  blocks                " << num_blocks << "\n";
  os << "  constraints           " << num_constraints << " ("
     << num_manifold_constraints << " on the manifold)\n";
  os << "  constraint method     "
     << (constraints_on_manifold
             ? (manifold_fallback ? "manifold, then augmented Lagrangian"
                                  : "on the manifold")
             : "augmented Lagrangian")
     << "\n";
  os << "  warm started          " << (warm_started ? "yes" : "no") << "\n";
  os << "  compiled from cache   " << (compiled_from_cache ? "yes" : "no")
     << "\n";
  os << "  primal objective      " << primal_objective << "\n";
  os << "  dual bound            " << dual_bound << "\n";
  os << "  relative gap          " << relative_gap << "\n";
  os << "  primal infeasibility  " << primal_infeasibility << "\n";
  if (std::isfinite(farkas_bound))
    os << "  Farkas bound          " << farkas_bound
       << (farkas_bound > 0.0 ? " (> 0: no feasible X)" : "") << "\n";
  os << "  trace bound           " << trace_bound << "\n";
  os << "  lambda_min(S_k)      ";
  for (double l : min_eigenvalues) os << " " << l;
  os << "\n  final ranks           " << FormatRanks(final_ranks) << "\n";
  os << "  outer iterations      " << outer_iterations << "\n";
  os << "  inner iterations      " << inner_iterations << "\n";
  os << "  CG steps              " << cg_iterations << "\n";
  os << "  Newton-KKT steps      " << kkt_iterations << "\n";
  os << "  time (ms)             " << total_time_seconds * 1e3
     << " (certificate " << certificate_time_seconds * 1e3 << ")\n";
  os << "  staircase levels      " << levels.size() << "\n";
  for (size_t i = 0; i < levels.size(); ++i) {
    const LevelSummary& l = levels[i];
    os << "    level " << i << ": ranks " << FormatRanks(l.ranks) << ", primal "
       << l.primal_objective << ", dual " << l.dual_bound << ", infeas "
       << l.infeasibility << ", lambda_min " << l.min_eigenvalue << ", outer "
       << l.outer_iterations << ", inner " << l.inner_iterations << ", "
       << l.time_seconds * 1e3 << " ms\n";
  }
  os << "  termination           " << TerminationTypeToString(termination_type)
     << " (" << message << ")\n";
  return os.str();
}

bool Solver::Summary::IsSolutionUsable() const {
  return termination_type == TerminationType::kConvergence ||
         termination_type == TerminationType::kNoConvergence ||
         termination_type == TerminationType::kUserSuccess;
}

}  // namespace sdp
}  // namespace ceres_ik
