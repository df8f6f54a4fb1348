// sdp_tool FILE.dat-s: solves an SDPA sparse file with sdp/ and prints the
// summary. The objective is reported in CSDP's convention (max tr(F0 X)), so
// `objective:` equals what csdp prints for the same file.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <string>

#include "sdp/problem.h"
#include "sdp/sdpa_io.h"
#include "sdp/solver.h"
#include "tools/sdp_solver_flags.h"

DEFINE_string(write_solution, "", "Write y and X to this file.");
DEFINE_bool(full_report, false, "Print Summary::FullReport().");

namespace {

namespace sdp = ceres_ik::sdp;

bool WriteSolution(const std::string& path, const sdp::Problem& problem,
                   const sdp::Solution& solution) {
  std::ofstream out(path);
  if (!out) return false;
  out << std::setprecision(17);
  // y, then X in SDPA entry format "2 block i j value" (as csdp -o writes:
  // matrix 1 is Z, 2 is X); only the upper triangle, nonzeros.
  for (int i = 0; i < solution.y.size(); ++i)
    out << solution.y(i) << (i + 1 < solution.y.size() ? " " : "");
  out << "\n";
  for (int k = 0; k < problem.num_blocks(); ++k) {
    const Eigen::MatrixXd X = solution.DenseBlock(problem, k);
    for (int i = 0; i < X.rows(); ++i)
      for (int j = i; j < X.cols(); ++j)
        if (X(i, j) != 0.0)
          out << "2 " << k + 1 << " " << i + 1 << " " << j + 1 << " " << X(i, j)
              << "\n";
  }
  return static_cast<bool>(out);
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage("sdp_tool FILE.dat-s [--write_solution=FILE]");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  if (argc != 2) {
    std::cerr << "usage: sdp_tool FILE.dat-s [--write_solution=FILE]\n";
    return 2;
  }
  sdp::Problem problem;
  std::string error;
  if (!sdp::ReadSdpa(argv[1], &problem, &error)) {
    std::cerr << "error: " << error << "\n";
    return 1;
  }
  sdp::Solver::Options options;
  if (!ceres_ik::ApplySdpSolverFlags(&options, &error)) {
    std::cerr << "error: " << error << "\n";
    return 1;
  }
  sdp::Solution solution;
  sdp::Solver::Summary summary;
  sdp::Solver::Solve(options, problem, &solution, &summary);
  if (summary.termination_type == sdp::TerminationType::kInvalidProblem) {
    std::cerr << "error: " << summary.message << "\n";
    return 1;
  }
  std::cout << std::setprecision(10);
  std::cout << "sense: " << sdp::SenseToString(summary.sense) << "\n";
  std::cout << "objective: " << summary.primal_objective << "\n";
  // The rigorous bound is a lower bound for a minimisation and an upper
  // bound for a maximisation (every SDPA file, CSDP's reading).
  std::cout << (summary.sense == sdp::Sense::kMinimize ? "lower_bound: "
                                                       : "upper_bound: ")
            << summary.dual_bound << "\n";
  std::cout << "gap: " << std::setprecision(4) << summary.relative_gap << "\n";
  std::cout << "infeasibility: " << summary.primal_infeasibility << "\n";
  std::cout << "min_eigenvalue:";
  for (double l : summary.min_eigenvalues) std::cout << " " << l;
  std::cout << "\nranks:";
  for (int r : summary.final_ranks) std::cout << " " << r;
  std::cout << "\ntermination: "
            << sdp::TerminationTypeToString(summary.termination_type) << "\n";
  if (summary.termination_type == sdp::TerminationType::kPrimalInfeasible)
    std::cout << "farkas_bound: " << summary.farkas_bound << "\n";
  std::cout << "time_ms: " << std::setprecision(6)
            << summary.total_time_seconds * 1e3 << "\n";
  if (FLAGS_full_report) std::cout << summary.FullReport();
  if (!FLAGS_write_solution.empty() &&
      !WriteSolution(FLAGS_write_solution, problem, solution)) {
    std::cerr << "error: cannot write " << FLAGS_write_solution << "\n";
    return 1;
  }
  // 0 solved, 3 not solved, 4 proven infeasible (1: bad input, 2: usage).
  switch (summary.termination_type) {
    case sdp::TerminationType::kConvergence:
      return 0;
    case sdp::TerminationType::kPrimalInfeasible:
      return 4;
    default:
      return 3;
  }
}
