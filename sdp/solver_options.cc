// Solver::Options::IsValid.
#include <cmath>
#include <string>

#include "sdp/internal/logging.h"
#include "sdp/solver.h"

namespace ceres_ik {
namespace sdp {

bool Solver::Options::IsValid(std::string* error) const {
  CHECK(error != nullptr);
  auto fail = [error](const std::string& what) {
    *error = "Solver::Options: " + what;
    return false;
  };
  // Tolerances must be finite: an infinite one would report any point as
  // converged (and its bound as certified).
  const struct {
    const char* name;
    double value;
  } tolerances[] = {{"feasibility_tolerance", feasibility_tolerance},
                    {"gap_tolerance", gap_tolerance},
                    {"certificate_tolerance", certificate_tolerance},
                    {"gradient_tolerance", gradient_tolerance}};
  for (const auto& t : tolerances) {
    if (!(t.value > 0.0) || !std::isfinite(t.value))
      return fail(std::string(t.name) + " must be finite and > 0");
  }
  if (max_inner_iterations < 1)
    return fail("max_inner_iterations must be >= 1");
  if (lbfgs_memory < 1 || lbfgs_memory > 100)
    return fail("lbfgs_memory must be in [1, 100]");
  if (constraint_method != ConstraintMethod::kAutomatic &&
      constraint_method != ConstraintMethod::kAugmentedLagrangian &&
      constraint_method != ConstraintMethod::kManifold)
    return fail("constraint_method is not a ConstraintMethod");
  if (manifold_max_constraints < 0)
    return fail("manifold_max_constraints must be >= 0");
  if (max_outer_iterations < 1)
    return fail("max_outer_iterations must be >= 1");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(max_time_seconds > 0.0)) return fail("max_time_seconds must be > 0");
  if (initial_rank < 0)
    return fail("initial_rank must be >= 0 (0 = automatic)");
  if (rank_increment < 1) return fail("rank_increment must be >= 1");
  if (max_rank < 0) return fail("max_rank must be >= 0 (0 = block size)");
  if (max_rank > 0 && initial_rank > max_rank)
    return fail("initial_rank must be <= max_rank");
  if (!(initial_penalty >= 0.0) || !std::isfinite(initial_penalty))
    return fail("initial_penalty must be finite and >= 0 (0 = automatic)");
  if (!(penalty_growth > 1.0)) return fail("penalty_growth must be > 1");
  if (!(max_penalty > 0.0) || !std::isfinite(max_penalty))
    return fail("max_penalty must be finite and > 0");
  if (!(boundary_multiplier >= 0.0) || !std::isfinite(boundary_multiplier))
    return fail("boundary_multiplier must be finite and >= 0");
  if (!(kkt_newton_infeasibility >= 0.0))
    return fail("kkt_newton_infeasibility must be >= 0");
  if (max_kkt_iterations < 1) return fail("max_kkt_iterations must be >= 1");
  if (dense_eigen_max_size < 0)
    return fail("dense_eigen_max_size must be >= 0");
  if (!(preconditioner_curvature > 0.0) ||
      !std::isfinite(preconditioner_curvature))
    return fail("preconditioner_curvature must be finite and > 0");
  if (preconditioner_refresh < 1)
    return fail("preconditioner_refresh must be >= 1");
  if (preconditioner_min_cg_iterations < 0)
    return fail("preconditioner_min_cg_iterations must be >= 0");
  if (!(cg_relative_tolerance >= 0.0 && cg_relative_tolerance < 1.0))
    return fail("cg_relative_tolerance must be in [0, 1)");
  if (stall_window < 0) return fail("stall_window must be >= 0");
  if (!(stall_fraction >= 0.0 && stall_fraction < 1.0))
    return fail("stall_fraction must be in [0, 1)");
  if (verbosity < 0) return fail("verbosity must be >= 0");
  for (size_t i = 0; i < callbacks.size(); ++i) {
    if (callbacks[i] == nullptr)
      return fail("callbacks[" + std::to_string(i) + "] is null");
  }
  if (callback_inner_interval < 0)
    return fail("callback_inner_interval must be >= 0");
  return true;
}

}  // namespace sdp
}  // namespace ceres_ik
