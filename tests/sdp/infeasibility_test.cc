// Primal infeasibility (Farkas) certificates: sdp/internal/infeasibility.h,
// docs/sdp_solver.md Sec. 4.1.
#include "sdp/internal/infeasibility.h"

#include <Eigen/Core>
#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "sdp/internal/model.h"
#include "sdp/solver.h"

namespace ceres_ik {
namespace sdp {
namespace {

// No wall-clock limit (the solver's default): the outcome must not depend on
// the machine's load; `max_iterations` (total inner iterations) ends a solve
// that does not converge.
Solver::Summary Solve(const Problem& p, int max_iterations = 200000) {
  Solver::Options options;
  options.max_iterations = max_iterations;
  Solution solution;
  Solver::Summary summary;
  Solver::Solve(options, p, &solution, &summary);
  return summary;
}

void ExpectProvenInfeasible(const Solver::Summary& s) {
  EXPECT_EQ(s.termination_type, TerminationType::kPrimalInfeasible)
      << s.FullReport();
  EXPECT_GT(s.farkas_bound, 0.0);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_NE(s.message.find("primal infeasible"), std::string::npos)
      << s.message;
  EXPECT_NE(s.FullReport().find("Farkas bound"), std::string::npos);
}

// tr(X) = -1 over a 3 x 3 PSD block (the trace of a PSD matrix is >= 0).
TEST(PrimalInfeasibility, NegativeTraceIsProven) {
  Problem p;
  p.AddPsdBlock(3);
  p.AddObjectiveEntry(0, 0, 0, 1.0);
  const int c = p.AddConstraint(-1.0);
  for (int i = 0; i < 3; ++i) p.AddConstraintEntry(c, 0, i, i, 1.0);
  const int d = p.AddConstraint(0.5);
  p.AddConstraintEntry(d, 0, 0, 1, 0.5);
  ExpectProvenInfeasible(Solve(p));
}

// diag(X) = 1 (on the manifold) and X_01 = 2 (augmented Lagrangian): a PSD
// matrix with a unit diagonal has |X_01| <= 1. The Farkas direction needs
// the diagonal's multipliers (Lambda) too.
TEST(PrimalInfeasibility, OffDiagonalBeyondAUnitDiagonalIsProven) {
  Problem p;
  p.set_sense(Sense::kMaximize);
  p.AddPsdBlock(2);
  p.AddObjectiveEntry(0, 0, 1, 1.0);
  for (int i = 0; i < 2; ++i) {
    const int c = p.AddConstraint(1.0);
    p.AddConstraintEntry(c, 0, i, i, 1.0);
  }
  const int c = p.AddConstraint(2.0);
  p.AddConstraintEntry(c, 0, 0, 1, 0.5);  // <A, X> = X_01
  ExpectProvenInfeasible(Solve(p));
}

// x_0 + x_1 = -1 with x >= 0 (an LP block).
TEST(PrimalInfeasibility, NegativeSumOfLpVariablesIsProven) {
  Problem p;
  p.AddDiagonalBlock(2);
  p.AddObjectiveEntry(0, 0, 0, 1.0);
  p.AddObjectiveEntry(0, 1, 1, 1.0);
  const int c = p.AddConstraint(-1.0);
  p.AddConstraintEntry(c, 0, 0, 0, 1.0);
  p.AddConstraintEntry(c, 0, 1, 1, 1.0);
  ExpectProvenInfeasible(Solve(p));
}

// X_00 = 0 and X_01 = 1: infeasible (X_00 = 0 forces X_01 = 0), but only
// weakly: no y has sum y_i A_i <= 0 with b^T y > 0, so no certificate
// exists and none may be claimed.
TEST(PrimalInfeasibility, WeaklyInfeasibleIsNotClaimed) {
  Problem p;
  p.AddPsdBlock(2);
  p.AddObjectiveEntry(0, 1, 1, 1.0);
  const int c0 = p.AddConstraint(0.0);
  p.AddConstraintEntry(c0, 0, 0, 0, 1.0);
  const int c1 = p.AddConstraint(1.0);
  p.AddConstraintEntry(c1, 0, 0, 1, 0.5);
  const Solver::Summary s = Solve(p, 20000);
  EXPECT_NE(s.termination_type, TerminationType::kPrimalInfeasible)
      << s.FullReport();
  EXPECT_NE(s.termination_type, TerminationType::kConvergence);
  EXPECT_FALSE(s.farkas_bound > 0.0);
}

// Weak duality: for constraints with a feasible point, no direction y and
// no factor x gives a bound above 0 (a wrong sign or a missing correction
// term would).
TEST(PrimalInfeasibility, FeasibleConstraintsNeverGiveAPositiveBound) {
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 3 + trial % 4, m = 2 + trial % 5;
    Eigen::MatrixXd F = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) F(i, j) = gauss(rng);
    const Eigen::MatrixXd X0 = F * F.transpose();  // feasible by construction
    Problem p;
    p.AddPsdBlock(n);
    p.AddObjectiveEntry(0, 0, 0, 1.0);
    for (int c = 0; c < m; ++c) {
      double rhs = 0.0;
      std::vector<Triplet> entries;
      for (int e = 0; e < 3; ++e) {
        const int i = (c + e) % n, j = (2 * c + e * e) % n;
        const double v = gauss(rng);
        rhs += (i == j ? 1.0 : 2.0) * v * X0(i, j);
        entries.push_back({0, std::min(i, j), std::max(i, j), v});
      }
      const int row = p.AddConstraint(rhs);
      for (const Triplet& t : entries)
        p.AddConstraintEntry(row, t.block, t.row, t.col, t.value);
    }
    // A trace bound makes the eq. (8a) correction available for any y.
    p.SetTraceBound(0, X0.trace() + 1.0);
    internal::Model model;
    std::string error;
    ASSERT_TRUE(model.Build(p, false, &error)) << error;
    model.set_rank(0, n);
    model.Layout();
    internal::InfeasibilityTest test(p, false);
    for (int draw = 0; draw < 5; ++draw) {
      Eigen::VectorXd x(model.num_vars());
      for (int v = 0; v < x.size(); ++v) x(v) = gauss(rng);
      model.Retract(&x);
      std::vector<Eigen::VectorXd> ys;
      for (int q = 0; q < 3; ++q) {
        Eigen::VectorXd y(model.num_alm());
        for (int v = 0; v < y.size(); ++v) y(v) = gauss(rng);
        ys.push_back(y);
      }
      const internal::FarkasCertificate fc =
          test.Test(model, x, ys, MinEigenOptions());
      EXPECT_LE(fc.bound, 1e-9) << "trial " << trial << " draw " << draw;
    }
  }
}

}  // namespace
}  // namespace sdp
}  // namespace ceres_ik
