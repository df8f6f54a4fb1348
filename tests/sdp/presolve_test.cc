// Presolve: which constraints are linear combinations of the others, whether
// their right-hand sides agree, and that removing them changes nothing the
// solver sees but the multipliers' redundancy.
#include "sdp/presolve.h"

#include <cmath>
#include <random>

#include "gtest/gtest.h"
#include "sdp/solver.h"

namespace ceres_ik {
namespace sdp {
namespace {

// Adds scale * (entries of constraint `from`) to constraint `to`.
void AddCombination(Problem* problem, int to, int from, double scale) {
  for (const Triplet& t : problem->constraint_entries(from)) {
    problem->AddConstraintEntry(to, t.block, t.row, t.col, scale * t.value);
  }
}

// A 6 x 6 PSD block with X_00 = 1 fixed, a 2-entry diagonal block, five
// random independent constraints with right-hand sides from a feasible X0.
Problem RandomProblem(std::mt19937* rng, Eigen::MatrixXd* x0,
                      Eigen::Vector2d* s0) {
  std::normal_distribution<double> normal;
  Problem problem;
  problem.AddPsdBlock(6);
  problem.AddDiagonalBlock(2);
  problem.SetFixedDiagonal(0, 0, 1.0);
  Eigen::MatrixXd g(6, 6);
  for (int i = 0; i < 36; ++i) g(i) = normal(*rng);
  *x0 = g * g.transpose() / 6.0;
  (*x0) /= (*x0)(0, 0);
  *s0 = Eigen::Vector2d(0.5, 1.5);
  for (int i = 0; i < 5; ++i) {
    const int c = problem.AddConstraint(0.0);
    double rhs = 0.0;
    for (int e = 0; e < 4; ++e) {
      const int r = 1 + static_cast<int>(std::fabs(normal(*rng)) * 2) % 5;
      const int k = static_cast<int>(std::fabs(normal(*rng)) * 3) % 6;
      const double v = normal(*rng);
      problem.AddConstraintEntry(c, 0, std::min(r, k), std::max(r, k), v);
      rhs += (r == k ? 1.0 : 2.0) * v * (*x0)(r, k);
    }
    if (i < 2) {
      problem.AddConstraintEntry(c, 1, i, i, -1.0);
      rhs -= (*s0)[i];
    }
    problem.set_rhs(c, rhs);
  }
  // Objective: a PSD matrix, so the minimum is finite.
  for (int r = 0; r < 6; ++r) {
    for (int k = r; k < 6; ++k) {
      problem.AddObjectiveEntry(0, r, k, (r == k ? 2.0 : 0.3) + 0.1 * (r + k));
    }
  }
  return problem;
}

TEST(Presolve, FindsCombinationsAndTheirConsistency) {
  std::mt19937 rng(7);
  Eigen::MatrixXd x0;
  Eigen::Vector2d s0;
  Problem problem = RandomProblem(&rng, &x0, &s0);
  // 5: 2 A_1 - A_3, consistent.
  int c = problem.AddConstraint(2.0 * problem.rhs(1) - problem.rhs(3));
  AddCombination(&problem, c, 1, 2.0);
  AddCombination(&problem, c, 3, -1.0);
  // 6: a repeat of A_0 (its slack entry too), consistent.
  c = problem.AddConstraint(problem.rhs(0));
  AddCombination(&problem, c, 0, 1.0);
  // 7: X_00 = 1 again (the fixed diagonal), consistent.
  c = problem.AddConstraint(1.0);
  problem.AddConstraintEntry(c, 0, 0, 0, 1.0);
  // 8: A_2 + A_4 with a right-hand side off by 0.25: contradicts them.
  c = problem.AddConstraint(problem.rhs(2) + problem.rhs(4) + 0.25);
  AddCombination(&problem, c, 2, 1.0);
  AddCombination(&problem, c, 4, 1.0);
  // 9: independent (a new entry).
  c = problem.AddConstraint(x0(5, 5));
  problem.AddConstraintEntry(c, 0, 5, 5, 1.0);

  DependentConstraints found = FindDependentConstraints(problem, 1e-10);
  const std::vector<bool> expected = {false, false, false, false, false,
                                      true,  true,  true,  true,  false};
  EXPECT_EQ(found.dependent, expected);
  EXPECT_EQ(found.num_dependent, 4);
  EXPECT_NEAR(found.max_inconsistency, 0.25 / (1.0 + std::fabs(problem.rhs(8))),
              1e-12);

  // Without row 8 the rest is consistent to round-off.
  std::vector<bool> drop(problem.num_constraints(), false);
  drop[8] = true;
  found = FindDependentConstraints(WithoutConstraints(problem, drop), 1e-10);
  EXPECT_EQ(found.num_dependent, 3);
  EXPECT_LT(found.max_inconsistency, 1e-13);
}

TEST(Presolve, WithoutConstraintsKeepsTheRest) {
  std::mt19937 rng(3);
  Eigen::MatrixXd x0;
  Eigen::Vector2d s0;
  Problem problem = RandomProblem(&rng, &x0, &s0);
  problem.SetTraceBound(1, 7.0);
  std::vector<bool> drop = {false, true, false, true, false};
  const Problem reduced = WithoutConstraints(problem, drop);
  ASSERT_EQ(reduced.num_blocks(), 2);
  EXPECT_EQ(reduced.block_type(1), BlockType::kDiagonal);
  EXPECT_EQ(reduced.trace_bound(1), 7.0);
  EXPECT_EQ(reduced.num_constraints(), 3);
  EXPECT_EQ(reduced.rhs(1), problem.rhs(2));
  EXPECT_EQ(reduced.constraint_entries(2).size(),
            problem.constraint_entries(4).size());
  EXPECT_EQ(reduced.objective_entries().size(),
            problem.objective_entries().size());
  EXPECT_EQ(reduced.identity_subblocks().size(), 1u);
}

TEST(Presolve, RemovingImpliedRowsKeepsTheOptimum) {
  // Max-cut on a random weighted graph with its unit diagonal as general
  // rows, and three rows they imply.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  constexpr int kN = 8;
  Problem problem;
  problem.AddPsdBlock(kN);
  for (int i = 0; i < kN; ++i) {
    for (int j = i + 1; j < kN; ++j) {
      if (uniform(rng) < 0.5) problem.AddObjectiveEntry(0, i, j, uniform(rng));
    }
  }
  for (int i = 0; i < kN; ++i) {
    problem.AddConstraintEntry(problem.AddConstraint(1.0), 0, i, i, 1.0);
  }
  int c = problem.AddConstraint(2.0);  // X_00 + X_11 = 2.
  problem.AddConstraintEntry(c, 0, 0, 0, 1.0);
  problem.AddConstraintEntry(c, 0, 1, 1, 1.0);
  c = problem.AddConstraint(kN);  // tr X = n.
  for (int i = 0; i < kN; ++i) problem.AddConstraintEntry(c, 0, i, i, 1.0);
  c = problem.AddConstraint(1.0);  // 2 X_33 - X_44 = 1.
  problem.AddConstraintEntry(c, 0, 3, 3, 2.0);
  problem.AddConstraintEntry(c, 0, 4, 4, -1.0);

  const DependentConstraints found = FindDependentConstraints(problem, 1e-10);
  ASSERT_EQ(found.num_dependent, 3);
  for (int i = kN; i < kN + 3; ++i) EXPECT_TRUE(found.dependent[i]);
  EXPECT_LT(found.max_inconsistency, 1e-14);
  const Problem reduced = WithoutConstraints(problem, found.dependent);
  Solver::Options options;
  Solution a, b;
  Solver::Summary sa, sb;
  Solver::Solve(options, problem, &a, &sa);
  Solver::Solve(options, reduced, &b, &sb);
  ASSERT_EQ(sb.termination_type, TerminationType::kConvergence) << sb.message;
  ASSERT_TRUE(sa.IsSolutionUsable()) << sa.message;
  EXPECT_NEAR(sa.primal_objective, sb.primal_objective,
              1e-6 * (1.0 + std::fabs(sb.primal_objective)));
  EXPECT_LE(sb.dual_bound, sb.primal_objective + 1e-7);
  EXPECT_GE(sb.dual_bound, sb.primal_objective - 1e-6);
}

}  // namespace
}  // namespace sdp
}  // namespace ceres_ik
