// The moment relaxation against the outside: Debian's csdp solves the
// exported SDP (WriteSdpa), and
//  * its optimum never exceeds f of any pose within the limits (here the
//    best of 50 bounded local starts): the relaxation contains every pose;
//  * on a small noisy arm the relaxation is tight: csdp's optimum equals the
//    best f found to the certificate's tolerance, and the pose rounded from
//    csdp's first moments refines to it;
//  * sdp/ on the in-memory problem agrees with csdp.
// Skips with the reason when csdp is not installed.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "ceres_ik/local_ik.h"
#include "ceres_ik/moment_relaxation.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "sdp/csdp.h"
#include "sdp/sdpa_io.h"
#include "sdp/solver.h"
#include "tests/test_data.h"
#include "tests/test_skeletons.h"

namespace ceres_ik {
namespace {

// A planar-ish arm: a 2-DOF shoulder, an elbow and a wrist, with limits.
Skeleton Arm() {
  const double deg = M_PI / 180.0;
  return CreateTestSkeleton(
      {Joint("root", ""),
       Joint("shoulder", "root", Eigen::Vector3d(0, 0, 0),
             {Dof(Eigen::Vector3d::UnitZ(), -60 * deg, 60 * deg),
              Dof(Eigen::Vector3d::UnitY(), -30 * deg, 90 * deg)}),
       Joint("elbow", "shoulder", Eigen::Vector3d(300, 0, 0),
             {Dof(Eigen::Vector3d::UnitY(), 0, 140 * deg)}),
       Joint("wrist", "elbow", Eigen::Vector3d(250, 0, 0),
             {Dof(Eigen::Vector3d::UnitX(), -80 * deg, 80 * deg)}),
       Joint("tip", "wrist", Eigen::Vector3d(80, 20, 0))},
      "arm");
}

// First moments X_0j of csdp's solution file (matrix 2, block 1, row 1).
bool ReadFirstMoments(const std::string& path, int n, Eigen::VectorXd* first) {
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return false;  // y
  *first = Eigen::VectorXd::Zero(n);
  int mat, block, i, j;
  double v;
  while (in >> mat >> block >> i >> j >> v) {
    if (mat == 2 && block == 1 && i == 1 && j <= n) (*first)[j - 1] = v;
  }
  return (*first)[0] != 0.0;
}

TEST(MomentRelaxationCsdp, TightOnANoisyArmAndABoundEverywhere) {
  if (!sdp::CsdpAvailable()) {
    GTEST_SKIP() << "csdp (Debian package coinor-csdp) not in PATH";
  }
  const Skeleton skeleton = Arm();
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    Random random(seed);
    const Pose truth = RandomPose(skeleton, RandomPoseOptions(), &random);
    const Observations observations = SyntheticObservations(
        skeleton, truth, SelectObservedJoints(skeleton, ObservedSet::kAll),
        10.0, &random);
    MomentRelaxation relaxation;
    std::string error;
    ASSERT_TRUE(MomentRelaxation::Build(
        skeleton, observations, MomentRelaxationOptions(), &relaxation, &error))
        << error;
    LocalIkSolver::Options local;
    local.hard_limits = true;
    local.num_starts = 50;
    local.seed = seed;
    Pose best;
    LocalIkSolver::Summary local_summary;
    LocalIkSolver::SolveFromRandomStarts(local, skeleton, observations, &best,
                                         &local_summary);
    const double f_best = local_summary.objective_f_mm2;
    const double scale2 =
        relaxation.length_scale_mm() * relaxation.length_scale_mm();
    const double tolerance = 2e-8 * (scale2 + f_best);

    char path[] = "/tmp/ceres_ik_moment_csdpXXXXXX";
    const int fd = mkstemp(path);
    ASSERT_GE(fd, 0);
    close(fd);
    ASSERT_TRUE(sdp::WriteSdpa(relaxation.problem(), path, &error)) << error;
    const std::string solution_path = std::string(path) + ".sol";
    const std::string command =
        "csdp " + std::string(path) + " " + solution_path + " > /dev/null 2>&1";
    const int status = std::system(command.c_str());
    const sdp::CsdpRun csdp = sdp::RunCsdp(path);
    std::remove(path);
    ASSERT_TRUE(csdp.ok) << csdp.message;
    ASSERT_EQ(status, 0);
    // WriteSdpa writes the minimisation as csdp's maximisation of -<C, X>.
    const double p_csdp = relaxation.ToMm2(-csdp.primal_objective);
    const double d_csdp = relaxation.ToMm2(-csdp.dual_objective);
    // A bound: no pose within the limits is below the relaxation's optimum.
    EXPECT_LE(p_csdp, f_best + tolerance) << "seed " << seed;
    // Tight: the best f is the relaxation's optimum (csdp's two values
    // bracket it to csdp's accuracy, ~1e-7 relative here).
    EXPECT_NEAR(f_best, p_csdp, tolerance + 1e-6 * f_best) << "seed " << seed;
    EXPECT_NEAR(d_csdp, p_csdp, 1e-6 * (scale2 + f_best)) << "seed " << seed;

    // Rounded from csdp's first moments and refined: the best f again.
    Eigen::VectorXd first;
    ASSERT_TRUE(ReadFirstMoments(solution_path, relaxation.size(), &first));
    std::remove(solution_path.c_str());
    sdp::Solution moments;
    moments.factors = {first};
    Pose rounded = relaxation.FirstMomentPose(moments);
    LocalIkSolver::Options one = local;
    one.num_starts = 1;
    LocalIkSolver::Solve(one, skeleton, observations, &rounded, &local_summary);
    EXPECT_LE(local_summary.objective_f_mm2, f_best + tolerance + 1e-6 * f_best)
        << "seed " << seed;

    // sdp/ on the same problem.
    sdp::Solver::Options options;
    options.max_time_seconds = 1e9;  // Iteration limits decide, not time.
    sdp::Solution solution;
    sdp::Solver::Summary summary;
    sdp::Solver::Solve(options, relaxation.problem(), &solution, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
    EXPECT_NEAR(relaxation.ToMm2(summary.primal_objective), p_csdp,
                1e-6 * (scale2 + f_best))
        << "seed " << seed << ": " << summary.message;
    EXPECT_LE(relaxation.ToMm2(summary.dual_bound), f_best + tolerance);
  }
}

}  // namespace
}  // namespace ceres_ik
