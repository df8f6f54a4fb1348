#include "sdp/solver.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "sdp/sdpa_io.h"
#include "tests/sdp/ik_hand_problem.h"

namespace ceres_ik {
namespace sdp {
namespace {

// Solver defaults stop at a relative gap of 1e-8; objectives of size O(10)
// are then accurate to ~1e-7 absolute.
constexpr double kObjectiveTolerance = 1e-6;
// Slack for the rigorous bound: it may exceed the optimum only by round-off.
constexpr double kBoundRoundOff = 1e-9;

Solver::Summary SolveOrDie(const Problem& p, Solution* solution,
                           Solver::Options options = Solver::Options()) {
  Solver::Summary summary;
  Solver::Solve(options, p, solution, &summary);
  EXPECT_EQ(summary.termination_type, TerminationType::kConvergence)
      << summary.FullReport();
  return summary;
}

// Max-cut SDP: max sum_{ij in E} w_ij (1 - X_ij) / 2 s.t. diag(X) = 1,
// written as max <L/4, X> with L the weighted Laplacian.
Problem MaxCutProblem(int n, const std::vector<std::pair<int, int>>& edges,
                      const std::vector<double>& w) {
  Problem p;
  p.set_sense(Sense::kMaximize);
  p.AddPsdBlock(n);
  for (size_t e = 0; e < edges.size(); ++e) {
    const int i = edges[e].first, j = edges[e].second;
    p.AddObjectiveEntry(0, i, i, w[e] / 4.0);
    p.AddObjectiveEntry(0, j, j, w[e] / 4.0);
    p.AddObjectiveEntry(0, i, j, -w[e] / 4.0);
  }
  for (int i = 0; i < n; ++i) {
    const int c = p.AddConstraint(1.0);
    p.AddConstraintEntry(c, 0, i, i, 1.0);
  }
  return p;
}

double BruteForceMaxCut(int n, const std::vector<std::pair<int, int>>& edges,
                        const std::vector<double>& w) {
  double best = 0.0;
  for (int mask = 0; mask < (1 << n); ++mask) {
    double cut = 0.0;
    for (size_t e = 0; e < edges.size(); ++e) {
      if (((mask >> edges[e].first) & 1) != ((mask >> edges[e].second) & 1)) {
        cut += w[e];
      }
    }
    best = std::max(best, cut);
  }
  return best;
}

std::vector<std::pair<int, int>> Cycle(int n) {
  std::vector<std::pair<int, int>> e;
  for (int i = 0; i < n; ++i) e.emplace_back(i, (i + 1) % n);
  return e;
}

TEST(Solver, MaxCutOfOddCycleHasClosedForm) {
  // Goemans-Williamson: the SDP value of C_n (n odd) is
  // n (1 - cos(pi (n - 1) / n)) / 2.
  for (int n : {5, 7}) {
    const auto edges = Cycle(n);
    const std::vector<double> w(edges.size(), 1.0);
    Solution s;
    const Solver::Summary sum = SolveOrDie(MaxCutProblem(n, edges, w), &s);
    const double expected = n * (1.0 - std::cos(M_PI * (n - 1) / n)) / 2.0;
    EXPECT_NEAR(sum.primal_objective, expected, kObjectiveTolerance);
    EXPECT_GE(sum.dual_bound, expected - kBoundRoundOff);  // upper bound
    EXPECT_GE(sum.primal_objective, BruteForceMaxCut(n, edges, w));
  }
}

TEST(Solver, MaxCutOfBipartiteGraphIsTight) {
  // Even cycle and a complete bipartite graph: SDP = max-cut = |E|.
  const auto edges = Cycle(8);
  const std::vector<double> w(edges.size(), 1.0);
  Solution s;
  const Solver::Summary sum = SolveOrDie(MaxCutProblem(8, edges, w), &s);
  EXPECT_NEAR(sum.primal_objective, BruteForceMaxCut(8, edges, w),
              kObjectiveTolerance);
}

TEST(Solver, MaxCutRandomGraphsBoundBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 5; ++trial) {
    const int n = 10;
    std::vector<std::pair<int, int>> edges;
    std::vector<double> w;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        if (u(rng) < 0.5) {
          edges.emplace_back(i, j);
          w.push_back(u(rng));
        }
    Solution s;
    const Solver::Summary sum = SolveOrDie(MaxCutProblem(n, edges, w), &s);
    const double cut = BruteForceMaxCut(n, edges, w);
    // The relaxation bounds the cut; Goemans-Williamson: cut >= 0.878 SDP.
    EXPECT_GE(sum.primal_objective, cut - kObjectiveTolerance);
    EXPECT_GE(cut, 0.878 * sum.primal_objective);
    EXPECT_GE(sum.dual_bound, sum.primal_objective - kObjectiveTolerance);
  }
}

// Lovasz theta: max <J, X> s.t. trace X = 1, X_ij = 0 for ij in E.
Problem ThetaProblem(int n, const std::vector<std::pair<int, int>>& edges) {
  Problem p;
  p.set_sense(Sense::kMaximize);
  p.AddPsdBlock(n);
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) p.AddObjectiveEntry(0, i, j, 1.0);
  const int t = p.AddConstraint(1.0);
  for (int i = 0; i < n; ++i) p.AddConstraintEntry(t, 0, i, i, 1.0);
  for (const auto& e : edges) {
    const int c = p.AddConstraint(0.0);
    p.AddConstraintEntry(c, 0, e.first, e.second, 1.0);
  }
  return p;
}

TEST(Solver, LovaszThetaOfKnownGraphs) {
  // C5: sqrt(5). C7: 7 cos(pi/7) / (1 + cos(pi/7)). Petersen: 4. K4: 1.
  struct Case {
    int n;
    std::vector<std::pair<int, int>> edges;
    double theta;
  };
  std::vector<std::pair<int, int>> petersen;
  for (int i = 0; i < 5; ++i) {
    petersen.emplace_back(i, (i + 1) % 5);
    petersen.emplace_back(5 + i, 5 + (i + 2) % 5);
    petersen.emplace_back(i, 5 + i);
  }
  std::vector<std::pair<int, int>> k4;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) k4.emplace_back(i, j);
  const double c7 = std::cos(M_PI / 7.0);
  const std::vector<Case> cases = {{5, Cycle(5), std::sqrt(5.0)},
                                   {7, Cycle(7), 7.0 * c7 / (1.0 + c7)},
                                   {10, petersen, 4.0},
                                   {4, k4, 1.0}};
  for (const Case& c : cases) {
    Solution s;
    const Solver::Summary sum = SolveOrDie(ThetaProblem(c.n, c.edges), &s);
    EXPECT_NEAR(sum.primal_objective, c.theta, kObjectiveTolerance) << c.n;
    EXPECT_GE(sum.dual_bound, c.theta - kBoundRoundOff);
    EXPECT_NEAR(sum.dual_bound, c.theta, kObjectiveTolerance);
  }
}

TEST(Solver, InfiniteTimeLimitMeansNone) {
  // Converting an infinite (or > 292-year) limit to the clock's nanoseconds
  // overflowed into a deadline in the past: NO_CONVERGENCE before the first
  // iteration.
  for (double limit : {std::numeric_limits<double>::infinity(),
                       std::numeric_limits<double>::max(), 1e12}) {
    Solver::Options options;
    options.max_time_seconds = limit;
    Solution s;
    Solver::Summary sum;
    Solver::Solve(options, ThetaProblem(5, Cycle(5)), &s, &sum);
    EXPECT_EQ(sum.termination_type, TerminationType::kConvergence)
        << limit << ": " << sum.message;
    EXPECT_NEAR(sum.primal_objective, std::sqrt(5.0), kObjectiveTolerance);
  }
}

TEST(Solver, TraceConstraintGivesMinimumEigenvalue) {
  // min <C, X> s.t. trace X = 1, X >= 0 equals lambda_min(C).
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 8;
  Eigen::MatrixXd C(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) C(i, j) = C(j, i) = g(rng);
  Problem p;
  p.AddPsdBlock(n);
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) p.AddObjectiveEntry(0, i, j, C(i, j));
  const int t = p.AddConstraint(1.0);
  for (int i = 0; i < n; ++i) p.AddConstraintEntry(t, 0, i, i, 1.0);
  Solution s;
  const Solver::Summary sum = SolveOrDie(p, &s);
  const double lmin =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(C).eigenvalues()(0);
  EXPECT_NEAR(sum.primal_objective, lmin, kObjectiveTolerance);
  EXPECT_LE(sum.dual_bound, lmin + kBoundRoundOff);
  // Certificate: S = C - y I >= 0 with y = lambda_min(C), <S, X> = 0.
  const Eigen::MatrixXd S(DualSlackBlock(p, s, 0));
  EXPECT_NEAR(s.y(0), lmin, kObjectiveTolerance);
  EXPECT_NEAR((S * s.DenseBlock(p, 0)).trace(), 0.0, kObjectiveTolerance);
}

TEST(Solver, LinearProgramInDiagonalBlock) {
  // min c^T x s.t. sum x = 1, x >= 0: min_i c_i. Plus x_0 - x_1 = 0 forces
  // the optimum to the best of c_2 and (c_0 + c_1) / 2.
  const double c[4] = {0.5, -1.0, 0.2, 0.7};
  Problem p;
  p.AddDiagonalBlock(4);
  for (int i = 0; i < 4; ++i) p.AddObjectiveEntry(0, i, i, c[i]);
  const int t = p.AddConstraint(1.0);
  for (int i = 0; i < 4; ++i) p.AddConstraintEntry(t, 0, i, i, 1.0);
  const int e = p.AddConstraint(0.0);
  p.AddConstraintEntry(e, 0, 0, 0, 1.0);
  p.AddConstraintEntry(e, 0, 1, 1, -1.0);
  Solution s;
  const Solver::Summary sum = SolveOrDie(p, &s);
  EXPECT_NEAR(sum.primal_objective, std::min(c[2], 0.5 * (c[0] + c[1])),
              kObjectiveTolerance);
  EXPECT_LE(sum.dual_bound, sum.primal_objective + kBoundRoundOff);
}

TEST(Solver, OffDiagonalConstraintTwoByTwo) {
  // min X_00 + X_11 s.t. X_01 = 1: optimum 2 at X = [1 1; 1 1].
  Problem p;
  p.AddPsdBlock(2);
  p.AddObjectiveEntry(0, 0, 0, 1.0);
  p.AddObjectiveEntry(0, 1, 1, 1.0);
  const int i = p.AddConstraint(2.0);  // 2 * 1.0 * X_01 = 2
  p.AddConstraintEntry(i, 0, 0, 1, 1.0);
  Solution s;
  const Solver::Summary sum = SolveOrDie(p, &s);
  EXPECT_NEAR(sum.primal_objective, 2.0, kObjectiveTolerance);
}

TEST(Solver, StiefelSubblocksGiveNuclearNorm) {
  // max tr(M^T R) over [[I, R], [R^T, I]] >= 0 (i.e. ||R||_2 <= 1) equals
  // the nuclear norm of M; both diagonal 3x3 blocks are identity
  // sub-blocks kept on the Stiefel manifold.
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix3d M;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, j) = g(rng);
  Problem p;
  p.set_sense(Sense::kMaximize);
  p.AddPsdBlock(6);
  p.AddIdentitySubblock(0, 0, 3);
  p.AddIdentitySubblock(0, 3, 3);
  // <C, X> = 2 sum_ij C_{i,3+j} R_ij = tr(M^T R) for C_{i,3+j} = M_ij / 2.
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p.AddObjectiveEntry(0, i, 3 + j, M(i, j) / 2);
  Solution s;
  const Solver::Summary sum = SolveOrDie(p, &s);
  const double nuclear =
      Eigen::JacobiSVD<Eigen::Matrix3d>(M).singularValues().sum();
  EXPECT_NEAR(sum.primal_objective, nuclear, kObjectiveTolerance);
  EXPECT_GE(sum.dual_bound, nuclear - kBoundRoundOff);
  EXPECT_LT(sum.primal_infeasibility, 1e-12);  // exact on the manifold
}

TEST(Solver, DeterministicForASeed) {
  const auto edges = Cycle(9);
  const std::vector<double> w(edges.size(), 1.0);
  const Problem p = MaxCutProblem(9, edges, w);
  Solution a, b;
  const Solver::Summary sa = SolveOrDie(p, &a);
  const Solver::Summary sb = SolveOrDie(p, &b);
  EXPECT_EQ(sa.primal_objective, sb.primal_objective);
  EXPECT_EQ(sa.inner_iterations, sb.inner_iterations);
  EXPECT_EQ(a.factors[0], b.factors[0]);
}

TEST(Solver, WarmStartReusesSolution) {
  std::vector<std::pair<int, int>> petersen;
  for (int i = 0; i < 5; ++i) {
    petersen.emplace_back(i, (i + 1) % 5);
    petersen.emplace_back(5 + i, 5 + (i + 2) % 5);
    petersen.emplace_back(i, 5 + i);
  }
  const Problem p = ThetaProblem(10, petersen);
  Solution s;
  const Solver::Summary cold = SolveOrDie(p, &s);
  const Solver::Summary warm = SolveOrDie(p, &s);
  EXPECT_TRUE(warm.warm_started);
  EXPECT_LT(warm.inner_iterations, cold.inner_iterations);
  EXPECT_NEAR(warm.primal_objective, cold.primal_objective,
              kObjectiveTolerance);
}

TEST(Solver, BoundStaysValidWhenStoppedEarly) {
  std::vector<std::pair<int, int>> petersen;
  for (int i = 0; i < 5; ++i) {
    petersen.emplace_back(i, (i + 1) % 5);
    petersen.emplace_back(5 + i, 5 + (i + 2) % 5);
    petersen.emplace_back(i, 5 + i);
  }
  Solver::Options options;
  options.max_iterations = 3;
  Solution s;
  Solver::Summary sum;
  Solver::Solve(options, ThetaProblem(10, petersen), &s, &sum);
  EXPECT_EQ(sum.termination_type, TerminationType::kNoConvergence);
  EXPECT_TRUE(sum.IsSolutionUsable());
  // Upper bound on theta = 4 for a maximisation, whatever the iterate.
  EXPECT_GE(sum.dual_bound, 4.0 - kBoundRoundOff);
}

// Issue 19: when arch0 hit its time limit the solver reported its last
// iterate (infeasibility 1.62, the perturbed start of a new staircase level)
// although an earlier level had reached 6.3e-7. Deterministically: stop one
// inner iteration into the second level of a theta solve started at rank 1.
TEST(Solver, LimitStopReportsTheBestIterate) {
  std::vector<std::pair<int, int>> petersen;
  for (int i = 0; i < 5; ++i) {
    petersen.emplace_back(i, (i + 1) % 5);
    petersen.emplace_back(5 + i, 5 + (i + 2) % 5);
    petersen.emplace_back(i, 5 + i);
  }
  const Problem problem = ThetaProblem(10, petersen);
  Solver::Options options;
  options.initial_rank = 1;
  Solution full_solution;
  Solver::Summary full;
  Solver::Solve(options, problem, &full_solution, &full);
  ASSERT_GE(full.levels.size(), 2u) << full.FullReport();
  const Solver::LevelSummary& first = full.levels[0];
  options.max_iterations = first.inner_iterations + 1;
  Solution solution;
  Solver::Summary summary;
  Solver::Solve(options, problem, &solution, &summary);
  EXPECT_EQ(summary.termination_type, TerminationType::kNoConvergence);
  EXPECT_NE(summary.message.find("iteration limit reached; reporting the best "
                                 "iterate"),
            std::string::npos)
      << summary.FullReport();
  // The end of the first level, not the perturbed start of the second.
  EXPECT_LE(summary.primal_infeasibility,
            std::max(first.infeasibility, options.feasibility_tolerance))
      << summary.FullReport();
  EXPECT_EQ(summary.final_ranks, first.ranks);
  EXPECT_NEAR(summary.primal_objective, first.primal_objective, 1e-9);
  // The bound is still rigorous: theta(Petersen) = 4.
  EXPECT_GE(summary.dual_bound, 4.0 - kBoundRoundOff);
}

// Issue 19: the default has no wall-clock limit, so that a result does not
// depend on the machine's load; any positive limit, also infinity, is valid.
TEST(Solver, DefaultHasNoTimeLimit) {
  const Solver::Options defaults;
  EXPECT_EQ(defaults.max_time_seconds, std::numeric_limits<double>::infinity());
  std::string error;
  EXPECT_TRUE(defaults.IsValid(&error)) << error;
  Solver::Options options;
  options.max_time_seconds = 1e300;  // Beyond a steady_clock duration.
  Solution solution;
  const Solver::Summary summary =
      SolveOrDie(MaxCutProblem(5, Cycle(5), std::vector<double>(5, 1.0)),
                 &solution, options);
  // Goemans-Williamson value of C_5 (MaxCutOfOddCycleHasClosedForm).
  EXPECT_NEAR(summary.primal_objective,
              5.0 * (1.0 - std::cos(M_PI * 4.0 / 5.0)) / 2.0,
              kObjectiveTolerance);
}

TEST(Solver, InvalidOptionsAndProblems) {
  Solver::Options options;
  options.rank_increment = 0;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("rank_increment"), std::string::npos);
  Problem p;
  p.AddPsdBlock(2);
  p.AddObjectiveEntry(0, 0, 0, std::nan(""));
  Solution s;
  Solver::Summary sum;
  Solver::Solve(Solver::Options(), p, &s, &sum);
  EXPECT_EQ(sum.termination_type, TerminationType::kInvalidProblem);
  EXPECT_NE(sum.message.find("non-finite"), std::string::npos);
  EXPECT_FALSE(sum.IsSolutionUsable());
}

TEST(Solver, EnumsRoundTrip) {
  for (TerminationType t :
       {TerminationType::kConvergence, TerminationType::kNoConvergence,
        TerminationType::kNumericalFailure, TerminationType::kInvalidProblem,
        TerminationType::kUserSuccess, TerminationType::kUserFailure,
        TerminationType::kPrimalInfeasible}) {
    TerminationType u;
    ASSERT_TRUE(StringToTerminationType(TerminationTypeToString(t), &u));
    EXPECT_EQ(t, u);
  }
}

// min tr(X) s.t. X_00 = 1 over a 2 x 2 PSD block: optimum 1 at diag(1, 0).
// No constraint bounds trace(X) (X_11 is free), so an early stop with a
// negative lambda_min(S) has a finite bound only through the caller's trace
// bound of an optimal X (eq. 8a).
Problem FreeTraceProblem() {
  Problem p;
  p.AddPsdBlock(2);
  p.AddObjectiveEntry(0, 0, 0, 1.0);
  p.AddObjectiveEntry(0, 1, 1, 1.0);
  p.AddObjectiveEntry(0, 0, 1, 0.3);
  const int i = p.AddConstraint(1.0);
  p.AddConstraintEntry(i, 0, 0, 0, 1.0);
  return p;
}

TEST(Solver, CallerTraceBoundMakesEarlyBoundFinite) {
  Solver::Options options;
  options.max_iterations = 1;
  options.seed = 3;
  Solution s;
  Solver::Summary without, with;
  Problem p = FreeTraceProblem();
  Solver::Solve(options, p, &s, &without);
  ASSERT_FALSE(without.min_eigenvalues.empty());
  p.SetTraceBound(0, 5.0);
  s = Solution();
  Solver::Solve(options, p, &s, &with);
  EXPECT_TRUE(std::isfinite(with.dual_bound)) << with.FullReport();
  // Closed form optimum of min x00 + x11 + 0.6 x01, x00 = 1: X = [[1, -0.3],
  // [-0.3, 0.09]] (rank one), value 1 + 0.09 - 0.18 = 0.91.
  const double optimum = 0.91;
  EXPECT_LE(with.dual_bound, optimum + kBoundRoundOff);
  if (without.min_eigenvalues[0] < 0.0) {
    EXPECT_EQ(without.dual_bound, -std::numeric_limits<double>::infinity());
    EXPECT_NEAR(with.dual_bound, s.y(0) + 5.0 * with.min_eigenvalues[0], 1e-9);
  }
  // Solved to convergence the bound meets the closed form.
  options = Solver::Options();
  s = Solution();
  const Solver::Summary full = SolveOrDie(p, &s, options);
  EXPECT_NEAR(full.primal_objective, optimum, kObjectiveTolerance);
  EXPECT_NEAR(full.dual_bound, optimum, kObjectiveTolerance);
  EXPECT_LE(full.dual_bound, optimum + kBoundRoundOff);
}

TEST(Solver, ImpliedTraceBoundOfLinkedBlock) {
  // A 4 x 4 block Z linked entry-wise to a block G whose trace is fixed by
  // its manifold (Z_ab = G_ab, G = [[I_2, *], [*, I_2]]): sum_a Z_aa = 4 is
  // implied, so an early stop still has a finite bound, below the optimum.
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  Problem p;
  p.AddPsdBlock(4);
  p.AddPsdBlock(4);
  p.AddIdentitySubblock(0, 0, 2);
  p.AddIdentitySubblock(0, 2, 2);
  for (int a = 0; a < 4; ++a) {
    for (int b = a; b < 4; ++b) {
      const int i = p.AddConstraint(0.0);
      p.AddConstraintEntry(i, 1, a, b, 1.0);
      p.AddConstraintEntry(i, 0, a, b, -1.0);
      p.AddObjectiveEntry(1, a, b, g(rng));
    }
  }
  Solver::Options options;
  options.max_iterations = 2;
  Solution s;
  Solver::Summary early;
  Solver::Solve(options, p, &s, &early);
  EXPECT_TRUE(std::isfinite(early.dual_bound)) << early.FullReport();
  s = Solution();
  const Solver::Summary full = SolveOrDie(p, &s);
  EXPECT_LE(early.dual_bound, full.primal_objective + kObjectiveTolerance);
}

TEST(Solver, IdentitySubblocksSurviveSdpaRoundTrip) {
  // An SDPA file expands identity sub-blocks into X_ii = 1, X_ij = 0; the
  // solver detects them again, so the file solves like the problem.
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  Problem p;
  p.AddPsdBlock(9);
  for (int v = 0; v < 3; ++v) p.AddIdentitySubblock(0, 3 * v, 3);
  for (int r = 0; r < 9; ++r)
    for (int c = r; c < 9; ++c) p.AddObjectiveEntry(0, r, c, g(rng));
  std::string text, error;
  ASSERT_TRUE(WriteSdpaToString(p, &text, &error)) << error;
  Problem q;
  ASSERT_TRUE(ReadSdpaFromString(text, "roundtrip", &q, &error)) << error;
  Solution sp, sq;
  const Solver::Summary a = SolveOrDie(p, &sp);
  const Solver::Summary b = SolveOrDie(q, &sq);
  EXPECT_EQ(b.num_manifold_constraints, a.num_manifold_constraints);
  EXPECT_EQ(b.num_manifold_constraints, 18);
  // q is the kMaximize reading of F0 = -C.
  EXPECT_NEAR(b.primal_objective, -a.primal_objective, kObjectiveTolerance);
  // The recovered multipliers of the expanded constraints give a PSD S.
  const Eigen::MatrixXd S = Eigen::MatrixXd(DualSlackBlock(q, sq, 0));
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S).eigenvalues()(0),
            -1e-6);
}

// max tr(B^T R) over [[I, R], [R^T, I]] >= 0 with e3^T R e3 = 1: R shares
// the axis e3 (a boundary constraint: R e3 = e3, docs/sdp_solver.md Sec.
// 3.1), so R = diag(R2, 1) with ||R2|| <= 1 and the optimum is
// ||B_2x2||_* + B_33.
Problem SharedAxisProblem(const Eigen::Matrix3d& B) {
  Problem p;
  p.set_sense(Sense::kMaximize);
  p.AddPsdBlock(6);
  p.AddIdentitySubblock(0, 0, 3);
  p.AddIdentitySubblock(0, 3, 3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p.AddObjectiveEntry(0, i, 3 + j, B(i, j) / 2);
  const int c = p.AddConstraint(1.0);
  p.AddConstraintEntry(c, 0, 2, 5, 0.5);  // <A, X> = R_33
  return p;
}

double SharedAxisOptimum(const Eigen::Matrix3d& B) {
  return Eigen::JacobiSVD<Eigen::Matrix2d>(B.topLeftCorner<2, 2>())
             .singularValues()
             .sum() +
         B(2, 2);
}

TEST(Solver, SharedAxisBoundaryConstraintWithAttainedDual) {
  // No coupling between the axis and the plane: the dual is attained.
  Eigen::Matrix3d B;
  B << 2.0, 0.3, 0.0, -0.4, 1.0, 0.0, 0.0, 0.0, 0.5;
  const Problem p = SharedAxisProblem(B);
  Solution s;
  const Solver::Summary sum = SolveOrDie(p, &s);
  EXPECT_NEAR(sum.primal_objective, SharedAxisOptimum(B), kObjectiveTolerance);
  EXPECT_GE(sum.dual_bound, SharedAxisOptimum(B) - kBoundRoundOff);
  EXPECT_NEAR(s.DenseBlock(p, 0)(2, 5), 1.0, 1e-6);
}

TEST(Solver, SharedAxisBoundaryConstraintBoundStaysValid) {
  // With B_13, B_23, B_31, B_32 != 0 the dual infimum
  // min_y ||B - y e3 e3^T||_* + y is approached only as y -> infinity (no
  // Slater point: R_33 = 1 is the largest value R_33 can take), so no
  // finite certificate closes the gap; the bound must stay valid and the
  // primal close.
  Eigen::Matrix3d B;
  B << 2.0, 0.3, 0.1, -0.4, 1.0, 0.2, 0.5, 0.1, 0.5;
  const Problem p = SharedAxisProblem(B);
  Solution s;
  Solver::Summary sum;
  Solver::Solve(Solver::Options(), p, &s, &sum);
  EXPECT_TRUE(sum.IsSolutionUsable());
  EXPECT_TRUE(std::isfinite(sum.dual_bound));
  EXPECT_GE(sum.dual_bound, SharedAxisOptimum(B) - kBoundRoundOff);
  // |primal - optimum| ~ sqrt(infeasibility) here (the value function has
  // a square-root singularity at the boundary).
  EXPECT_NEAR(sum.primal_objective, SharedAxisOptimum(B), 1e-3);
}

// An IK relaxation exported by `ik_tool --skeleton=data/hand.json
// --synthetic_seed=1 --observe=end --noise_mm=10 --export_sdpa=...`
// (46 x 46 Gram block, 110 ALM constraints): only the end effectors are
// observed, so an exact fit exists and the optimum is 0 (max <-C, X> with
// C = Q >= 0, eq. R5). The multipliers of such a degenerate problem need not
// converge to a certifying dual; the trivial one (y, Lambda) = (0, 0) does
// (S = C >= 0, bound 0).
TEST(Solver, ExactIkFitCertifiesWithTrivialDual) {
  Problem p;
  ASSERT_TRUE(ReadIkHandProblem(&p));
  // csdp 6.2 on the same file: primal -5.6966579e-11, dual -8.6835920e-10.
  constexpr double kCsdpObjective = -5.6966579e-11;
  Solver::Options options;  // No wall-clock limit: load-independent.
  // The certificate must hold at the automatic rank (5): the ALM
  // multipliers alone give lambda_min(S) ~ -3e-6 there, which is not a
  // saddle but would make the staircase climb.
  options.max_rank = 5;
  Solution s;
  const Solver::Summary sum = SolveOrDie(p, &s, options);
  EXPECT_NEAR(sum.primal_objective, kCsdpObjective, kObjectiveTolerance);
  // The optimum is exactly 0: the upper bound may undercut it by round-off
  // only, and must be tight.
  EXPECT_GE(sum.dual_bound, -kBoundRoundOff);
  EXPECT_LE(sum.dual_bound, kObjectiveTolerance);
  EXPECT_GE(sum.dual_bound, sum.primal_objective - kBoundRoundOff);
}

// The preconditioned truncated CG (docs/sdp_solver.md Sec. 3.3) changes the
// path, not the answer: on the exported IK instance both runs certify the
// optimum 0 (csdp: -5.7e-11).
TEST(Solver, PreconditionerOnAndOffReachTheSameCertifiedOptimum) {
  Problem p;
  ASSERT_TRUE(ReadIkHandProblem(&p));
  // Plain CG, preconditioned from the first step, and preconditioned once a
  // plain CG needed 25 iterations (SDP-IK's setting).
  for (int variant : {0, 1, 2}) {
    SCOPED_TRACE(variant == 0   ? "plain CG"
                 : variant == 1 ? "preconditioned"
                                : "preconditioned after 25 CG iterations");
    Solver::Options options;  // No wall-clock limit: load-independent.
    options.preconditioner = variant > 0;
    options.preconditioner_min_cg_iterations = variant == 2 ? 25 : 0;
    Solution s;
    const Solver::Summary sum = SolveOrDie(p, &s, options);
    EXPECT_NEAR(sum.primal_objective, 0.0, kObjectiveTolerance);
    EXPECT_GE(sum.dual_bound, -kBoundRoundOff);
    EXPECT_GE(sum.dual_bound, sum.primal_objective - kBoundRoundOff);
    EXPECT_GT(sum.cg_iterations, 0);
  }
}

// diag(X) = 1 on the manifold and X_01, X_02, X_12 fixed by ALM constraints
// to the Gram matrix of three unit vectors in the plane, so X is the only
// feasible point and the optimum (a minimisation) is <C, X> in closed form.
struct ClosedFormProblem {
  Problem problem;
  double optimum = 0.0;
};
ClosedFormProblem PlanarGramProblem() {
  const double angle[3] = {0.0, 1.0, 2.5};
  const double c[3][3] = {{1.0, 0.3, -0.7}, {0.3, 2.0, 0.4}, {-0.7, 0.4, 0.5}};
  ClosedFormProblem out;
  Problem& p = out.problem;
  const int g = p.AddPsdBlock(3);
  for (int i = 0; i < 3; ++i) {
    p.SetFixedDiagonal(g, i, 1.0);
    for (int j = i; j < 3; ++j) {
      p.AddObjectiveEntry(g, i, j, c[i][j]);
      const double xij = std::cos(angle[i] - angle[j]);
      out.optimum += (i == j ? 1.0 : 2.0) * c[i][j] * xij;
      if (i == j) continue;
      const int k = p.AddConstraint(2.0 * xij);  // <A, X> = 2 X_ij
      p.AddConstraintEntry(k, g, i, j, 1.0);
    }
  }
  return out;
}

// Newton-KKT polish (docs/sdp_solver.md Sec. 3.2): with the polish the solve
// must use Newton steps and reach the same value and certificate as
// without.
TEST(Solver, KktNewtonPolishReachesTheClosedFormOptimum) {
  const ClosedFormProblem cf = PlanarGramProblem();
  const Problem& p = cf.problem;
  const double expected = cf.optimum;
  for (bool kkt : {false, true}) {
    SCOPED_TRACE(kkt ? "with the polish" : "without the polish");
    Solver::Options options;
    options.kkt_newton = kkt;
    Solution s;
    const Solver::Summary sum = SolveOrDie(p, &s, options);
    EXPECT_NEAR(sum.primal_objective, expected, kObjectiveTolerance);
    EXPECT_NEAR(sum.dual_bound, expected, kObjectiveTolerance);
    if (kkt) {
      EXPECT_GT(sum.kkt_iterations, 0);
    } else {
      EXPECT_EQ(sum.kkt_iterations, 0);
    }
  }
}

// Records every call; returns `stop` at the `stop_at`-th call of the kind it
// counts (outer steps, or inner calls) and kContinue otherwise.
class RecordingCallback : public IterationCallback {
 public:
  RecordingCallback(bool count_outer, int stop_at, CallbackReturnType stop)
      : count_outer_(count_outer), stop_at_(stop_at), stop_(stop) {}

  CallbackReturnType operator()(const IterationSummary& summary,
                                const Solution& current) override {
    calls.push_back(summary);
    if (summary.outer_step != count_outer_)
      return CallbackReturnType::kContinue;
    ++counted;
    last = current;
    return counted == stop_at_ ? stop_ : CallbackReturnType::kContinue;
  }

  std::vector<IterationSummary> calls;
  int counted = 0;
  Solution last;  // `current` of the last counted call

 private:
  bool count_outer_;
  int stop_at_;
  CallbackReturnType stop_;
};

// Outer iterations the planar Gram problem needs without the Newton-KKT
// polish, so that a stop at the third one is a real early stop.
Solver::Options SlowOptions() {
  Solver::Options options;
  options.kkt_newton = false;
  return options;
}

TEST(Solver, CallbackStopsAtTheThirdOuterStepWithAValidBound) {
  const ClosedFormProblem cf = PlanarGramProblem();
  {
    Solution full;
    const Solver::Summary sum = SolveOrDie(cf.problem, &full, SlowOptions());
    ASSERT_GT(sum.outer_iterations, 3) << "not an early stop";
  }
  RecordingCallback callback(/*count_outer=*/true, 3,
                             CallbackReturnType::kTerminateSuccessfully);
  Solver::Options options = SlowOptions();
  options.callbacks.push_back(&callback);
  Solution s;
  Solver::Summary sum;
  Solver::Solve(options, cf.problem, &s, &sum);
  EXPECT_EQ(sum.termination_type, TerminationType::kUserSuccess)
      << sum.FullReport();
  EXPECT_TRUE(sum.IsSolutionUsable());
  EXPECT_NE(sum.message.find("IterationCallback 0"), std::string::npos);
  // Called once per outer iteration, none after the stop.
  ASSERT_EQ(callback.calls.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(callback.calls[i].outer_step);
    EXPECT_EQ(callback.calls[i].outer_iteration, i + 1);
    EXPECT_EQ(callback.calls[i].level, 0);
  }
  EXPECT_EQ(sum.outer_iterations, 3);
  EXPECT_EQ(callback.calls.back().inner_iterations, sum.inner_iterations);
  EXPECT_EQ(callback.calls.back().primal_objective, sum.primal_objective);
  EXPECT_EQ(callback.calls.back().infeasibility, sum.primal_infeasibility);
  // Solve returns exactly the iterate the callback saw.
  ASSERT_EQ(s.factors.size(), callback.last.factors.size());
  EXPECT_EQ(s.factors[0], callback.last.factors[0]);
  EXPECT_EQ(s.y, callback.last.y);
  EXPECT_EQ(s.penalty, callback.last.penalty);
  // A rigorous lower bound at the stopped point.
  EXPECT_TRUE(std::isfinite(sum.dual_bound));
  EXPECT_LE(sum.dual_bound, cf.optimum + kBoundRoundOff);
}

TEST(Solver, NoCertificateAfterACallbackStopWhenNotWanted) {
  const ClosedFormProblem cf = PlanarGramProblem();
  for (bool certify : {true, false}) {
    SCOPED_TRACE(certify ? "certify" : "skip");
    RecordingCallback callback(/*count_outer=*/false, 2,
                               CallbackReturnType::kTerminateSuccessfully);
    Solver::Options options = SlowOptions();
    options.callbacks.push_back(&callback);
    options.callback_inner_interval = 1;
    options.certify_after_callback_stop = certify;
    Solution s;
    Solver::Summary sum;
    Solver::Solve(options, cf.problem, &s, &sum);
    EXPECT_EQ(sum.termination_type, TerminationType::kUserSuccess);
    EXPECT_EQ(sum.inner_iterations, 2);
    EXPECT_EQ(s.factors[0], callback.last.factors[0]);
    // Either way the bound stays rigorous; only the certificate at the
    // stopped point (lambda_min per block) is skipped.
    EXPECT_LE(sum.dual_bound, cf.optimum + kBoundRoundOff);
    EXPECT_EQ(sum.min_eigenvalues.size(), certify ? 1u : 0u)
        << sum.FullReport();
  }
}

TEST(Solver, CallbackAbortGivesUserFailure) {
  const ClosedFormProblem cf = PlanarGramProblem();
  RecordingCallback callback(/*count_outer=*/true, 1,
                             CallbackReturnType::kAbort);
  Solver::Options options = SlowOptions();
  options.callbacks.push_back(&callback);
  Solution s;
  Solver::Summary sum;
  Solver::Solve(options, cf.problem, &s, &sum);
  EXPECT_EQ(sum.termination_type, TerminationType::kUserFailure);
  EXPECT_FALSE(sum.IsSolutionUsable());
  EXPECT_NE(sum.message.find("kAbort"), std::string::npos);
  EXPECT_EQ(callback.calls.size(), 1u);
  EXPECT_EQ(s.factors[0], callback.last.factors[0]);
  EXPECT_LE(sum.dual_bound, cf.optimum + kBoundRoundOff);
}

TEST(Solver, InnerCallbackEveryNthInnerIteration) {
  const ClosedFormProblem cf = PlanarGramProblem();
  constexpr int kInterval = 2;
  RecordingCallback callback(/*count_outer=*/false, 3,
                             CallbackReturnType::kTerminateSuccessfully);
  Solver::Options options = SlowOptions();
  options.callbacks.push_back(&callback);
  options.callback_inner_interval = kInterval;
  Solution s;
  Solver::Summary sum;
  Solver::Solve(options, cf.problem, &s, &sum);
  EXPECT_EQ(sum.termination_type, TerminationType::kUserSuccess)
      << sum.FullReport();
  int inner_calls = 0;
  for (const IterationSummary& it : callback.calls) {
    if (it.outer_step) continue;
    ++inner_calls;
    EXPECT_EQ(it.inner_iterations, kInterval * inner_calls);
  }
  EXPECT_EQ(inner_calls, 3);
  EXPECT_EQ(sum.inner_iterations, 3 * kInterval);
  EXPECT_EQ(s.factors[0], callback.last.factors[0]);
  EXPECT_EQ(callback.calls.back().primal_objective, sum.primal_objective);
  EXPECT_LE(sum.dual_bound, cf.optimum + kBoundRoundOff);
}

TEST(Solver, ContinuingCallbacksDoNotChangeTheSolve) {
  const ClosedFormProblem cf = PlanarGramProblem();
  for (bool kkt : {false, true}) {
    SCOPED_TRACE(kkt ? "with the polish" : "without the polish");
    Solver::Options options;
    options.kkt_newton = kkt;
    Solution plain;
    const Solver::Summary a = SolveOrDie(cf.problem, &plain, options);
    RecordingCallback callback(/*count_outer=*/true, -1,
                               CallbackReturnType::kContinue);
    options.callbacks.push_back(&callback);
    options.callback_inner_interval = 1;
    Solution observed;
    const Solver::Summary b = SolveOrDie(cf.problem, &observed, options);
    EXPECT_GT(callback.calls.size(), 0u);
    EXPECT_EQ(a.primal_objective, b.primal_objective);
    EXPECT_EQ(a.dual_bound, b.dual_bound);
    EXPECT_EQ(a.inner_iterations, b.inner_iterations);
    EXPECT_EQ(a.outer_iterations, b.outer_iterations);
    EXPECT_EQ(plain.factors[0], observed.factors[0]);
    EXPECT_EQ(plain.y, observed.y);
  }
}

using OptionEdits =
    std::vector<std::pair<std::string, std::function<void(Solver::Options*)>>>;

// Each edit makes the default options invalid, with the option's name in
// the error.
void ExpectEachInvalid(const OptionEdits& invalid) {
  std::string error;
  for (const auto& [name, make_invalid] : invalid) {
    Solver::Options options;
    make_invalid(&options);
    EXPECT_FALSE(options.IsValid(&error)) << name;
    EXPECT_NE(error.find(name), std::string::npos) << error;
  }
}

TEST(Solver, InvalidTrustRegionOptions) {
  // Each invalid option is named in the error.
  ExpectEachInvalid({
      {"preconditioner_curvature",
       [](Solver::Options* o) { o->preconditioner_curvature = 0.0; }},
      {"preconditioner_refresh",
       [](Solver::Options* o) { o->preconditioner_refresh = 0; }},
      {"preconditioner_min_cg_iterations",
       [](Solver::Options* o) { o->preconditioner_min_cg_iterations = -1; }},
      {"stall_fraction", [](Solver::Options* o) { o->stall_fraction = 1.0; }},
      {"cg_relative_tolerance",
       [](Solver::Options* o) { o->cg_relative_tolerance = -0.1; }},
      {"stall_window", [](Solver::Options* o) { o->stall_window = -1; }},
  });
  std::string error;
  EXPECT_TRUE(Solver::Options().IsValid(&error));
}

TEST(Solver, NonFiniteOptionsAreInvalid) {
  // NaN passes a plain `x < 0` check, and an infinite tolerance would report
  // any point as converged: each is rejected, naming the option.
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  ExpectEachInvalid({
      {"feasibility_tolerance",
       [=](Solver::Options* o) { o->feasibility_tolerance = inf; }},
      {"gap_tolerance", [=](Solver::Options* o) { o->gap_tolerance = nan; }},
      {"certificate_tolerance",
       [=](Solver::Options* o) { o->certificate_tolerance = inf; }},
      {"gradient_tolerance",
       [=](Solver::Options* o) { o->gradient_tolerance = nan; }},
      {"initial_penalty",
       [=](Solver::Options* o) { o->initial_penalty = nan; }},
      {"initial_penalty",
       [=](Solver::Options* o) { o->initial_penalty = inf; }},
      {"max_penalty", [=](Solver::Options* o) { o->max_penalty = inf; }},
  });
}

TEST(Solver, InvalidCallbackOptions) {
  Solver::Options options;
  std::string error;
  options.callbacks.push_back(nullptr);
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("callbacks[0]"), std::string::npos);
  options.callbacks.clear();
  options.callback_inner_interval = -1;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("callback_inner_interval"), std::string::npos);
}

// Every part of a compiled problem the cache keeps: a PSD block with a
// Stiefel pair and sphere rows, an ALM equality, an inequality with its LP
// slack, and a dense objective drawn from `seed`.
Problem CacheTestProblem(unsigned seed, double rhs_shift = 0.0) {
  Problem p;
  const int g = p.AddPsdBlock(6);
  p.AddIdentitySubblock(g, 0, 2);
  for (int i = 2; i < 6; ++i) {
    const int c = p.AddConstraint(1.0);
    p.AddConstraintEntry(c, g, i, i, 1.0);
  }
  const int c = p.AddConstraint(0.3 + rhs_shift);
  p.AddConstraintEntry(c, g, 0, 2, 1.0);
  p.AddConstraintEntry(c, g, 1, 3, 1.0);
  p.AddInequality({{g, 2, 3, 1.0}, {g, 4, 5, 1.0}}, 0.5, /*greater=*/false);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) p.AddObjectiveEntry(g, i, j, u(rng));
  p.AddObjectiveEntry(p.num_blocks() - 1, 0, 0, 0.5 + 0.5 * u(rng));
  return p;
}

void ExpectSameSolve(const Solver::Summary& a, const Solution& sa,
                     const Solver::Summary& b, const Solution& sb) {
  EXPECT_EQ(a.termination_type, b.termination_type);
  EXPECT_EQ(a.primal_objective, b.primal_objective);
  EXPECT_EQ(a.dual_bound, b.dual_bound);
  EXPECT_EQ(a.inner_iterations, b.inner_iterations);
  ASSERT_EQ(sa.factors.size(), sb.factors.size());
  for (size_t k = 0; k < sa.factors.size(); ++k)
    EXPECT_EQ(sa.factors[k], sb.factors[k]);
  EXPECT_EQ(sa.y, sb.y);
}

// Solves `p` with `cache` and without; the two must agree bit for bit.
// Returns the cached solve's summary.
Solver::Summary SolveWithAndWithoutCache(const Problem& p,
                                         Solver::Cache* cache) {
  Solution cached, fresh;
  Solver::Summary sc, sf;
  Solver::Solve(Solver::Options(), p, &cached, &sc, cache);
  Solver::Solve(Solver::Options(), p, &fresh, &sf);
  EXPECT_FALSE(sf.compiled_from_cache);
  ExpectSameSolve(sc, cached, sf, fresh);
  return sc;
}

TEST(Solver, CacheCompilesOnlyTheObjectiveWithTheSameResult) {
  Solver::Cache cache;
  const Solver::Summary first =
      SolveWithAndWithoutCache(CacheTestProblem(1), &cache);
  EXPECT_FALSE(first.compiled_from_cache);
  EXPECT_EQ(first.termination_type, TerminationType::kConvergence)
      << first.FullReport();

  // Same constraints, a new objective of the same pattern: only the
  // objective is compiled, and the solve is the uncached one bit for bit.
  const Solver::Summary second =
      SolveWithAndWithoutCache(CacheTestProblem(2), &cache);
  EXPECT_TRUE(second.compiled_from_cache);
  EXPECT_EQ(second.termination_type, TerminationType::kConvergence)
      << second.FullReport();
  EXPECT_NE(second.primal_objective, first.primal_objective);

  // A changed right-hand side: compiled in full, as without the cache.
  EXPECT_FALSE(SolveWithAndWithoutCache(CacheTestProblem(2, 0.05), &cache)
                   .compiled_from_cache);

  // Another objective pattern (diagonal only): compiled in full.
  Problem diagonal = CacheTestProblem(3, 0.05);
  diagonal.ClearObjective();
  for (int i = 0; i < 6; ++i) diagonal.AddObjectiveEntry(0, i, i, 1.0 + i);
  EXPECT_FALSE(SolveWithAndWithoutCache(diagonal, &cache).compiled_from_cache);
  EXPECT_TRUE(SolveWithAndWithoutCache(diagonal, &cache).compiled_from_cache);

  // A copy starts empty; the original keeps its compiled problem.
  Solver::Cache copy = cache;
  EXPECT_FALSE(SolveWithAndWithoutCache(diagonal, &copy).compiled_from_cache);
  EXPECT_TRUE(SolveWithAndWithoutCache(diagonal, &cache).compiled_from_cache);

  // After Clear(), even the same problem compiles in full.
  cache.Clear();
  EXPECT_FALSE(SolveWithAndWithoutCache(diagonal, &cache).compiled_from_cache);
}

TEST(Solver, CacheRejectsANonFiniteObjective) {
  Solver::Cache cache;
  Solution s;
  Solver::Summary summary;
  Solver::Solve(Solver::Options(), CacheTestProblem(1), &s, &summary, &cache);
  Problem bad = CacheTestProblem(1);
  bad.ClearObjective();
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j)
      bad.AddObjectiveEntry(0, i, j, i == 1 && j == 4 ? NAN : 1.0);
  bad.AddObjectiveEntry(bad.num_blocks() - 1, 0, 0, 1.0);
  Solution s2;
  Solver::Solve(Solver::Options(), bad, &s2, &summary, &cache);
  EXPECT_FALSE(summary.compiled_from_cache);
  EXPECT_EQ(summary.termination_type, TerminationType::kInvalidProblem);
  EXPECT_NE(summary.message.find("objective"), std::string::npos)
      << summary.message;
}

}  // namespace
}  // namespace sdp
}  // namespace ceres_ik
