// Runs the external solver csdp (Debian's coinor-csdp) on an SDPA file, for
// checking sdp/ against an independent interior-point code on the same
// instance (issue 3, 4). Not used by the solver itself.
#ifndef CERES_IK_SDP_CSDP_H_
#define CERES_IK_SDP_CSDP_H_

#include <string>

namespace ceres_ik {
namespace sdp {

struct CsdpRun {
  // csdp started, exited and printed both objective values.
  bool ok = false;
  // As csdp prints them: the file's maximisation max tr(F0 X) (SDPA
  // convention, docs/sdp_solver.md Sec. 4). For a file written by WriteSdpa
  // from a minimisation, the minimum is -primal_objective.
  double primal_objective = 0.0;
  double dual_objective = 0.0;
  int exit_code = -1;    // csdp's: 0 solved, 1-2 infeasible, 3+ partial.
  double wall_ms = 0.0;  // Whole process: spawn, read, solve, print.
  // The child's maximum resident set (wait4). On Linux it includes what the
  // child inherited at fork, i.e. at least the caller's RSS at the spawn.
  long peak_rss_kb = 0;
  std::string message;  // Why ok is false.
};

// Runs `executable file` (searched in PATH) with its output captured.
CsdpRun RunCsdp(const std::string& file,
                const std::string& executable = "csdp");

// True if `executable` can be found in PATH.
bool CsdpAvailable(const std::string& executable = "csdp");

}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_CSDP_H_
