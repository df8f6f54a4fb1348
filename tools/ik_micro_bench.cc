// Micro-benchmarks of the foundation (issue 2): one FK pass, one evaluation of
// all residuals with Jacobians, and one local solve from a random start, on
// the project's hand and body skeletons. Run with repetitions and read the
// medians, e.g.
//   ik_micro_bench --benchmark_repetitions=15 \
//                  --benchmark_report_aggregates_only=true
#include <string>
#include <vector>

#include "benchmark/benchmark.h"
#include "ceres/ceres.h"
#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/ik_problem.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/local_ik.h"
#include "ceres_ik/synthetic.h"
#include "glog/logging.h"

namespace ceres_ik {
namespace {

const Skeleton& LoadSkeleton(const std::string& name) {
  static Skeleton hand, body;
  Skeleton* s = name == "hand" ? &hand : &body;
  if (s->num_joints() == 0) {
    std::string error;
    CHECK(LoadSkeletonJson(
        std::string(CERES_IK_SOURCE_DIR) + "/data/" + name + ".json", s,
        &error))
        << error;
  }
  return *s;
}

const char* SkeletonName(int64_t which) { return which == 0 ? "hand" : "body"; }

// Every joint observed at its position in a random pose, no noise.
Observations ExactObservationsOfRandomPose(const Skeleton& skeleton,
                                           Random* random) {
  const Pose truth = RandomPose(skeleton, RandomPoseOptions(), random);
  return SyntheticObservations(
      skeleton, truth, SelectObservedJoints(skeleton, ObservedSet::kAll), 0.0,
      random);
}

// The second Arg of the two-Arg benchmarks below.
FkJacobian JacobianArg(const benchmark::State& state) {
  return state.range(1) == 0 ? FkJacobian::kAutoDiff : FkJacobian::kAnalytic;
}

std::string SkeletonAndJacobianLabel(const benchmark::State& state) {
  return std::string(SkeletonName(state.range(0))) +
         (state.range(1) == 0 ? " autodiff" : " analytic");
}

void BM_ForwardKinematics(benchmark::State& state) {
  const Skeleton& skeleton = LoadSkeleton(SkeletonName(state.range(0)));
  Random random(1);
  const Pose pose = RandomPose(skeleton, RandomPoseOptions(), &random);
  ForwardKinematicsData<double> data;
  for (auto _ : state) {
    ComputeForwardKinematics(skeleton, pose, &data);
    benchmark::DoNotOptimize(data.world_p_frame.data());
  }
  state.SetLabel(SkeletonName(state.range(0)));
}

void BM_ResidualsAndJacobian(benchmark::State& state) {
  const Skeleton& skeleton = LoadSkeleton(SkeletonName(state.range(0)));
  Random random(2);
  const Observations observations =
      ExactObservationsOfRandomPose(skeleton, &random);
  Pose pose = RandomPose(skeleton, RandomPoseOptions(), &random);
  ceres::Problem problem;
  IkProblemOptions problem_options;
  problem_options.jacobian = JacobianArg(state);
  AddIkProblem(skeleton, observations, problem_options, &pose, &problem);
  double cost = 0.0;
  std::vector<double> residuals;
  ceres::CRSMatrix jacobian;
  for (auto _ : state) {
    problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, &residuals,
                     nullptr, &jacobian);
    benchmark::DoNotOptimize(jacobian.values.data());
  }
  state.SetLabel(SkeletonAndJacobianLabel(state));
}

void BM_LocalSolveFromRandomStart(benchmark::State& state) {
  const Skeleton& skeleton = LoadSkeleton(SkeletonName(state.range(0)));
  Random random(3);
  const Observations observations =
      ExactObservationsOfRandomPose(skeleton, &random);
  LocalIkSolver::Options options;
  options.jacobian = JacobianArg(state);
  uint64_t seed = 0;
  for (auto _ : state) {
    // A new random start each iteration, as in the paper's experiments.
    options.seed = ++seed;
    Pose pose;
    LocalIkSolver::Summary summary;
    LocalIkSolver::SolveFromRandomStarts(options, skeleton, observations, &pose,
                                         &summary);
    benchmark::DoNotOptimize(summary.cost_mm);
  }
  state.SetLabel(SkeletonAndJacobianLabel(state));
}

BENCHMARK(BM_ForwardKinematics)->Arg(0)->Arg(1);
// Args: skeleton (0 hand, 1 body), Jacobian (0 auto-diff, 1 analytic).
BENCHMARK(BM_ResidualsAndJacobian)->ArgsProduct({{0, 1}, {0, 1}});
BENCHMARK(BM_LocalSolveFromRandomStart)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ceres_ik

BENCHMARK_MAIN();
