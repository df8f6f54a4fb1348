#include "tools/sdp_solver_flags.h"

#include <limits>

#include "gflags/gflags.h"

DEFINE_double(feasibility_tolerance, 1e-8, "Relative primal infeasibility.");
DEFINE_double(gap_tolerance, 1e-8,
              "Relative duality gap (sdplib_test uses 1e-5 on hinf*).");
DEFINE_double(max_time_seconds, 0.0,
              "Wall-clock limit per solve in seconds; 0: none (the default: "
              "results then do not depend on the machine's load; the "
              "iteration limits end a solve).");
DEFINE_int32(max_iterations, 200000,
             "Solver::Options::max_iterations: total inner iterations, the "
             "deterministic limit of a solve.");
DEFINE_int32(initial_rank, 0, "Initial rank (0 = automatic).");
DEFINE_int32(max_rank, 0, "Maximum rank (0 = block size).");
DEFINE_int32(seed, 1, "Seed of the random initial factors (>= 0).");
DEFINE_int32(verbosity, 0,
             "0 silent, 1 per staircase level, 2 per outer iteration.");
DEFINE_string(inner_solver, "automatic", "automatic, trust_region or lbfgs.");
DEFINE_string(constraint_method, "automatic",
              "automatic, augmented_lagrangian or manifold.");
DEFINE_double(initial_penalty, 0.0,
              "Solver::Options::initial_penalty (0: automatic).");
DEFINE_double(penalty_growth, 4.0, "Solver::Options::penalty_growth.");
DEFINE_double(boundary_multiplier, -1.0,
              "Solver::Options::boundary_multiplier (< 0: the default).");

namespace ceres_ik {

bool ApplySdpSolverFlags(sdp::Solver::Options* options, std::string* error) {
  options->feasibility_tolerance = FLAGS_feasibility_tolerance;
  options->gap_tolerance = FLAGS_gap_tolerance;
  if (!(FLAGS_max_time_seconds >= 0.0)) {
    *error = "--max_time_seconds must be >= 0 (0: no limit)";
    return false;
  }
  options->max_time_seconds = FLAGS_max_time_seconds == 0.0
                                  ? std::numeric_limits<double>::infinity()
                                  : FLAGS_max_time_seconds;
  options->max_iterations = FLAGS_max_iterations;
  options->initial_rank = FLAGS_initial_rank;
  options->max_rank = FLAGS_max_rank;
  if (FLAGS_seed < 0) {
    *error = "--seed must be >= 0";
    return false;
  }
  options->seed = static_cast<unsigned int>(FLAGS_seed);
  options->verbosity = FLAGS_verbosity;
  options->initial_penalty = FLAGS_initial_penalty;
  options->penalty_growth = FLAGS_penalty_growth;
  // -1 (any value < 0) keeps the solver's default; NaN is not a choice.
  if (!(FLAGS_boundary_multiplier < 0.0))
    options->boundary_multiplier = FLAGS_boundary_multiplier;
  if (FLAGS_inner_solver == "lbfgs") {
    options->inner_solver = sdp::InnerSolverType::kLbfgs;
  } else if (FLAGS_inner_solver == "trust_region") {
    options->inner_solver = sdp::InnerSolverType::kTrustRegion;
  } else if (FLAGS_inner_solver != "automatic") {
    *error = "--inner_solver must be automatic, trust_region or lbfgs (got '" +
             FLAGS_inner_solver + "')";
    return false;
  }
  if (FLAGS_constraint_method == "augmented_lagrangian") {
    options->constraint_method = sdp::ConstraintMethod::kAugmentedLagrangian;
  } else if (FLAGS_constraint_method == "manifold") {
    options->constraint_method = sdp::ConstraintMethod::kManifold;
  } else if (FLAGS_constraint_method != "automatic") {
    *error =
        "--constraint_method must be automatic, augmented_lagrangian or "
        "manifold (got '" +
        FLAGS_constraint_method + "')";
    return false;
  }
  return options->IsValid(error);
}

}  // namespace ceres_ik
