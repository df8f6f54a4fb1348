// The exported relaxation against an external interior-point solver (issue
// 4, item 2): sdp/ on the in-memory problem and Debian's csdp on the SDPA
// file WriteSdpa (ik_tool --export_sdpa) writes from it must reach the same
// optimum, |f_sdp - f_csdp| <= 1e-6 max(1, |f_csdp|), on noisy hand and body
// instances with every joint observed, where the optimum is not 0 (with only
// the end joints observed, noisy targets are still fit exactly by the
// relaxation, so those instances are checked too but their optimum is 0).
// Skips with the reason when csdp is not installed.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <ostream>
#include <string>

#include "ceres_ik/relaxation.h"
#include "ceres_ik/sdp_ik_problem.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "sdp/csdp.h"
#include "sdp/sdpa_io.h"
#include "sdp/solver.h"
#include "tests/test_data.h"

namespace ceres_ik {
namespace {

struct Case {
  std::string skeleton;  // data/<skeleton>.json
  ObservedSet set;
  double noise_mm;  // r_max of Sec. 5.3
  uint64_t seed;
};

std::string Name(const testing::TestParamInfo<Case>& info) {
  const Case& c = info.param;
  return c.skeleton + "_" + ObservedSetToString(c.set) + "_noise" +
         std::to_string(static_cast<int>(c.noise_mm)) + "_seed" +
         std::to_string(c.seed);
}

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.skeleton << " " << ObservedSetToString(c.set) << " noise "
      << c.noise_mm << " mm seed " << c.seed;
}

class AgreesWithCsdp : public testing::TestWithParam<Case> {};

TEST_P(AgreesWithCsdp, OnTheExportedInstance) {
  if (!sdp::CsdpAvailable()) {
    GTEST_SKIP() << "csdp (Debian package coinor-csdp) not in PATH";
  }
  const Case c = GetParam();
  const Skeleton skeleton = LoadProjectSkeleton(c.skeleton + ".json");
  Random random(c.seed);
  const Pose truth = RandomPose(skeleton, RandomPoseOptions(), &random);
  const Observations observations = SyntheticObservations(
      skeleton, truth, SelectObservedJoints(skeleton, c.set), c.noise_mm,
      &random);
  const SdpIkProblem::Options defaults;
  Relaxation relaxation;
  std::string error;
  ASSERT_TRUE(Relaxation::Build(skeleton, observations, defaults.relaxation,
                                &relaxation, &error))
      << error;

  // SdpIkProblem's SDP settings without a wall-clock limit: this checks
  // the optimum, and its outcome must not depend on the machine's load.
  sdp::Solver::Options options = defaults.sdp;
  options.max_time_seconds = std::numeric_limits<double>::infinity();
  sdp::Solution solution;
  sdp::Solver::Summary summary;
  sdp::Solver::Solve(options, relaxation.problem(), &solution, &summary);
  EXPECT_EQ(summary.termination_type, sdp::TerminationType::kConvergence)
      << summary.FullReport();

  char path[] = "/tmp/ceres_ik_csdp_agreementXXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  close(fd);
  ASSERT_TRUE(sdp::WriteSdpa(relaxation.problem(), path, &error)) << error;
  const sdp::CsdpRun csdp = sdp::RunCsdp(path);
  std::remove(path);
  ASSERT_TRUE(csdp.ok) << csdp.message;
  // WriteSdpa writes the minimisation as csdp's maximisation of -<C, X>.
  const double f_csdp = -csdp.primal_objective;
  const double f_sdp = summary.primal_objective;
  EXPECT_LE(std::fabs(f_sdp - f_csdp), 1e-6 * std::max(1.0, std::fabs(f_csdp)))
      << "sdp/ " << f_sdp << " csdp " << f_csdp << " (csdp dual "
      << -csdp.dual_objective << ")";
  // The rigorous bound may not exceed what csdp's primal point attains.
  EXPECT_LE(summary.dual_bound,
            f_csdp + 1e-6 * std::max(1.0, std::fabs(f_csdp)));
  if (c.set == ObservedSet::kAll && c.noise_mm > 0.0) {
    EXPECT_GT(f_csdp, 1e-6) << "expected a non-zero optimum";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Noisy, AgreesWithCsdp,
    testing::Values(Case{"hand", ObservedSet::kAll, 10.0, 1},
                    Case{"hand", ObservedSet::kAll, 10.0, 2},
                    Case{"hand", ObservedSet::kEnd, 10.0, 1},
                    Case{"body", ObservedSet::kAll, 100.0, 1},
                    Case{"body", ObservedSet::kAll, 100.0, 2},
                    Case{"body", ObservedSet::kEnd, 100.0, 1}),
    Name);

}  // namespace
}  // namespace ceres_ik
