// Every constraint on the manifold (Solver::Options::constraint_method,
// docs/sdp_solver.md Sec. 3.4): the same certified optimum as the augmented
// Lagrangian on SDPs with known values, the LICQ fallback, the automatic
// rule, determinism and the option checks.
#include "sdp/internal/constrained_manifold.h"

#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "sdp/internal/model.h"
#include "sdp/problem.h"
#include "sdp/solver.h"
#include "tests/sdp/ik_hand_problem.h"
#include "tests/sdp/theta_problem.h"

namespace ceres_ik {
namespace sdp {
namespace {

constexpr double kObjectiveTolerance = 1e-6;
constexpr double kBoundRoundOff = 1e-9;

std::vector<std::pair<int, int>> Cycle(int n) {
  std::vector<std::pair<int, int>> e;
  for (int i = 0; i < n; ++i) e.emplace_back(i, (i + 1) % n);
  return e;
}

// theta(C_n) for odd n (Lovasz 1979): n cos(pi/n) / (1 + cos(pi/n)).
double ThetaOddCycle(int n) {
  const double c = std::cos(M_PI / n);
  return n * c / (1.0 + c);
}

// Two St(2, r) groups, a sphere row and one general constraint (LICQ holds
// on M: the manifold path converges without a hand-off).
Problem StiefelProblem() {
  Problem p;
  p.AddPsdBlock(5);
  p.AddIdentitySubblock(0, 0, 2);
  p.AddIdentitySubblock(0, 2, 2);
  p.SetFixedDiagonal(0, 4, 1.0);
  p.AddObjectiveEntry(0, 0, 2, -1.0);
  p.AddObjectiveEntry(0, 1, 3, -1.0);
  p.AddObjectiveEntry(0, 0, 4, 0.3);
  const int c = p.AddConstraint(0.5);
  p.AddConstraintEntry(c, 0, 1, 4, 1.0);
  return p;
}

Solver::Summary Solve(const Problem& p, ConstraintMethod method, Solution* s) {
  Solver::Options options;
  options.constraint_method = method;
  Solver::Summary summary;
  Solver::Solve(options, p, s, &summary);
  return summary;
}

// A random point of the model's manifold (normal entries, retracted).
Eigen::VectorXd RandomPointOnM(const internal::Model& model,
                               std::mt19937* rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  Eigen::VectorXd x(model.num_vars());
  for (int i = 0; i < x.size(); ++i) x(i) = gauss(*rng);
  model.Retract(&x);
  return x;
}

// The theta problem of a random graph on 30 vertices (each edge with
// probability 1/5), compiled at rank 8: trials fail and LICQ degrades near
// its optimum. Draws the graph from *rng.
bool RandomGraphModel(std::mt19937* rng, internal::Model* model) {
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < 30; ++i)
    for (int j = i + 1; j < 30; ++j)
      if ((*rng)() % 100 < 20) edges.emplace_back(i, j);
  std::string error;
  if (!model->Build(ThetaProblem(30, edges), true, &error)) return false;
  model->set_rank(0, 8);
  model->Layout();
  return true;
}

// The multipliers a fresh factorisation of G gives at x (for the objective
// gradient projected on M), and x's residual on M.
void FreshMultipliers(const internal::Model& model, const Eigen::VectorXd& x,
                      Eigen::VectorXd* y, double* residual,
                      double* pivot_ratio) {
  internal::ConstraintProjector fresh(model);
  Eigen::VectorXd h;
  *residual = fresh.Residual(x, &h);
  ASSERT_TRUE(fresh.Factorize(x, 0.0));
  Eigen::VectorXd g = Eigen::VectorXd::Zero(model.num_vars());
  model.Backward(x, Eigen::VectorXd::Zero(model.num_alm()), &g);
  model.Project(x, &g);
  fresh.Multipliers(x, g, y);
  *pivot_ratio = fresh.pivot_ratio();
}

TEST(ConstrainedManifold, SameCertifiedOptimumAsAugmentedLagrangian) {
  for (int n : {5, 7, 9}) {
    SCOPED_TRACE("C_" + std::to_string(n));
    const Problem p = ThetaProblem(n, Cycle(n));
    const double optimum = ThetaOddCycle(n);
    Solution sm, sa;
    const Solver::Summary m = Solve(p, ConstraintMethod::kManifold, &sm);
    const Solver::Summary a =
        Solve(p, ConstraintMethod::kAugmentedLagrangian, &sa);
    for (const Solver::Summary* s : {&m, &a}) {
      ASSERT_EQ(s->termination_type, TerminationType::kConvergence)
          << s->FullReport();
      EXPECT_NEAR(s->primal_objective, optimum, kObjectiveTolerance);
      // An upper bound (maximisation), rigorous.
      EXPECT_GE(s->dual_bound, optimum - kBoundRoundOff);
      EXPECT_LE(s->primal_infeasibility, 1e-8);
    }
    EXPECT_TRUE(m.constraints_on_manifold);
    EXPECT_FALSE(m.manifold_fallback) << m.FullReport();
    EXPECT_FALSE(a.constraints_on_manifold);
    // The multipliers of the manifold path certify: the dual objective b^T y
    // (b = e_0, the trace row) is the bound.
    EXPECT_NEAR(sm.y(0), optimum, 1e-5);
  }
}

// A random graph (G(n, p) from a fixed mt19937 stream): LICQ fails near
// the optimum, as on SDPLIB theta1; the automatic method falls back after
// progress on the manifold and must reach the ALM's certified optimum.
TEST(ConstrainedManifold, RandomGraphFallbackReachesTheSameOptimum) {
  int fallbacks = 0;
  for (unsigned seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    const int n = 30;
    std::vector<std::pair<int, int>> edges;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        if (rng() % 100 < 20) edges.emplace_back(i, j);
    const Problem p = ThetaProblem(n, edges);
    Solution sm, sa;
    const Solver::Summary m = Solve(p, ConstraintMethod::kAutomatic, &sm);
    const Solver::Summary a =
        Solve(p, ConstraintMethod::kAugmentedLagrangian, &sa);
    ASSERT_EQ(m.termination_type, TerminationType::kConvergence)
        << m.FullReport();
    ASSERT_EQ(a.termination_type, TerminationType::kConvergence)
        << a.FullReport();
    EXPECT_TRUE(m.constraints_on_manifold);
    EXPECT_NEAR(m.primal_objective, a.primal_objective, kObjectiveTolerance);
    EXPECT_GE(m.dual_bound, a.primal_objective - kObjectiveTolerance);
    EXPECT_GE(a.dual_bound, m.primal_objective - kObjectiveTolerance);
    fallbacks += m.manifold_fallback;
  }
  // Seeds 1 and 3 fall back, seed 2 converges on the manifold: both paths
  // are exercised.
  EXPECT_GE(fallbacks, 1);
  EXPECT_LE(fallbacks, 2);
}

TEST(ConstrainedManifold, FallsBackWhenLicqFails) {
  const Problem p = ThetaProblem(5, Cycle(5), /*duplicate_first_edge=*/true);
  Solution s;
  const Solver::Summary m = Solve(p, ConstraintMethod::kManifold, &s);
  ASSERT_EQ(m.termination_type, TerminationType::kConvergence)
      << m.FullReport();
  EXPECT_TRUE(m.constraints_on_manifold);
  EXPECT_TRUE(m.manifold_fallback);
  EXPECT_NEAR(m.primal_objective, ThetaOddCycle(5), kObjectiveTolerance);
  EXPECT_GE(m.dual_bound, ThetaOddCycle(5) - kBoundRoundOff);
}

TEST(ConstrainedManifold, AutomaticRule) {
  const Problem theta = ThetaProblem(7, Cycle(7));
  Solution s;
  EXPECT_TRUE(
      Solve(theta, ConstraintMethod::kAutomatic, &s).constraints_on_manifold);
  {
    Solver::Options options;
    options.manifold_max_constraints = 6;  // m = 7 edge rows
    Solver::Summary summary;
    Solution s2;
    Solver::Solve(options, theta, &s2, &summary);
    EXPECT_EQ(summary.termination_type, TerminationType::kConvergence);
    EXPECT_FALSE(summary.constraints_on_manifold);
  }
  // Identity sub-blocks (Stiefel rows, the IK relaxations): the manifold
  // only when forced, with the ALM's certified optimum.
  const Problem stiefel = StiefelProblem();
  Solution s3, s4, s5;
  const Solver::Summary automatic =
      Solve(stiefel, ConstraintMethod::kAutomatic, &s3);
  const Solver::Summary forced =
      Solve(stiefel, ConstraintMethod::kManifold, &s4);
  const Solver::Summary alm =
      Solve(stiefel, ConstraintMethod::kAugmentedLagrangian, &s5);
  for (const Solver::Summary* s : {&automatic, &forced, &alm})
    EXPECT_EQ(s->termination_type, TerminationType::kConvergence)
        << s->FullReport();
  EXPECT_FALSE(automatic.constraints_on_manifold);
  EXPECT_TRUE(forced.constraints_on_manifold);
  EXPECT_FALSE(forced.manifold_fallback) << forced.FullReport();
  EXPECT_NEAR(forced.primal_objective, alm.primal_objective,
              kObjectiveTolerance);
  EXPECT_GE(forced.dual_bound, alm.primal_objective - kBoundRoundOff);
}

TEST(ConstrainedManifold, StiefelProjectionIsTangentToTheConstraints) {
  Problem problem;
  std::string error;
  ASSERT_TRUE(ReadIkHandProblem(&problem));
  internal::Model model;
  ASSERT_TRUE(model.Build(problem, true, &error)) << error;
  ASSERT_TRUE(internal::ConstraintProjector::Applicable(model));
  int stiefel_groups = 0;
  for (int k = 0; k < model.num_blocks(); ++k) {
    const internal::Block& b = model.block(k);
    for (const internal::Group& g : b.groups) stiefel_groups += g.size > 1;
    model.set_rank(k, b.diagonal ? 1 : std::min(b.n, 5));
  }
  ASSERT_GT(stiefel_groups, 0);
  model.Layout();
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Eigen::VectorXd x(model.num_vars()), v(model.num_vars());
  for (int i = 0; i < x.size(); ++i) x(i) = gauss(rng);
  model.Retract(&x);
  internal::ConstraintProjector projector(model);
  ASSERT_TRUE(projector.Factorize(x, 0.0));
  for (int trial = 0; trial < 3; ++trial) {
    for (int i = 0; i < v.size(); ++i) v(i) = gauss(rng);
    model.Project(x, &v);
    const double scale = v.norm();
    Eigen::VectorXd pv = v;
    projector.Project(x, &pv);
    Eigen::VectorXd jpv;
    model.LinearizedA(x, pv, &jpv);
    Eigen::VectorXd jv;
    model.LinearizedA(x, v, &jv);
    EXPECT_GT(jv.norm(), 1e-3 * scale);
    EXPECT_LE(jpv.norm(), 1e-10 * scale);
    Eigen::VectorXd bpv = pv;
    model.Project(x, &bpv);
    EXPECT_LE((bpv - pv).norm(), 1e-12 * scale);
    Eigen::VectorXd ppv = pv;
    projector.Project(x, &ppv);
    EXPECT_LE((ppv - pv).norm(), 1e-10 * scale);
  }
}

// Restore's stall_above: above that residual a chord step that keeps more
// than 0.8 of ||h|| (kChordStall) is the last one (a trial retraction that
// would fail anyway); below it, or with the default, all steps run. The
// reference is the same chord steps taken one at a time.
TEST(ConstrainedManifold, ChordStepsStopWhenTheyStall) {
  // |eta| / |Y| of the trial (0.3 and more: the first chord step does not
  // reduce ||h|| at all from this start; 0.2 contracts, then stalls).
  constexpr double kTrialStep = 0.2;
  const Problem problem = ThetaProblem(9, Cycle(9));
  internal::Model model;
  std::string error;
  ASSERT_TRUE(model.Build(problem, true, &error)) << error;
  for (int k = 0; k < model.num_blocks(); ++k) model.set_rank(k, 3);
  model.Layout();
  std::mt19937 rng(3);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Eigen::VectorXd x0(model.num_vars());
  for (int i = 0; i < x0.size(); ++i) x0(i) = gauss(rng);
  model.Retract(&x0);
  internal::ConstraintProjector projector(model);
  // Onto M by Newton steps, then a long tangent step off it (a trial point
  // of the trust region) and its chord steps with the base point's factor.
  Eigen::VectorXd h;
  for (int s = 0; s < 30 && projector.Residual(x0, &h) > 1e-13; ++s) {
    ASSERT_TRUE(projector.Factorize(x0, 0.0));
    projector.Restore(&x0, 1e-13, 1);
  }
  ASSERT_LE(projector.Residual(x0, &h), 1e-12);
  ASSERT_TRUE(projector.Factorize(x0, 0.0));
  Eigen::VectorXd eta(model.num_vars());
  for (int i = 0; i < eta.size(); ++i) eta(i) = gauss(rng);
  model.Project(x0, &eta);
  projector.Project(x0, &eta);
  x0 += (kTrialStep * x0.norm() / eta.norm()) * eta;
  model.Retract(&x0);
  // The chord steps, one at a time, and where they stall.
  Eigen::VectorXd x = x0;
  double res = projector.Residual(x, &h);
  const double res0 = res;
  int stall_step = -1;
  std::vector<double> after;  // ||h|| after each of 10 steps
  for (int s = 0; s < 10; ++s) {
    const double r = projector.Restore(&x, 0.0, 1);
    if (stall_step < 0 && r < res && r > 0.8 * res) stall_step = s;
    after.push_back(r);
    res = r;
  }
  ASSERT_GT(res0, after[0]);
  Eigen::VectorXd xa = x0;
  EXPECT_EQ(projector.Restore(&xa, 0.0, 10), after[9]);
  Eigen::VectorXd xb = x0;
  EXPECT_EQ(projector.Restore(&xb, 0.0, 10, 1e300), after[9]);
  Eigen::VectorXd xc = x0;
  const double stalled = projector.Restore(&xc, 0.0, 10, 0.0);
  if (stall_step >= 0) {
    EXPECT_EQ(stalled, after[stall_step]);
  } else {
    EXPECT_EQ(stalled, after[9]);
  }
  // This start stalls within the 10 steps (x0's factor is far from the
  // Jacobian's as the chord steps move), so both branches above are not
  // the same test.
  EXPECT_GE(stall_step, 0);
}

// After a rejected trial the CG's recorded steps are cut at the smaller
// radius (ReplayCg): the same trust-region path bit for bit as running the
// CG again, with fewer Hessian-vector products. It also needs the Hessian
// to stay at the current iterate across trials (before, it referenced the
// vector that became the next trial point: replayed and fresh steps then
// differed from the first rejection on). A random graph on 30 vertices,
// where trials fail (LICQ degrades near the optimum).
TEST(ConstrainedManifold, ReplayAfterRejectionTakesTheSameSteps) {
  std::mt19937 rng(1);
  internal::Model model;
  ASSERT_TRUE(RandomGraphModel(&rng, &model));
  const Eigen::VectorXd x0 = RandomPointOnM(model, &rng);
  Eigen::VectorXd x[2], y[2];
  internal::ConstrainedResult res[2];
  long products[2];
  for (int replay = 0; replay < 2; ++replay) {
    internal::ConstrainedManifoldSolver solver(model);
    solver.set_replay_rejected(replay == 1);
    x[replay] = x0;
    res[replay] =
        solver.Minimize(&x[replay], &y[replay], 1e-9, 200,
                        internal::Clock::now() + std::chrono::seconds(10));
    products[replay] = solver.cg_iterations();
    // The Hessian references the iterate, not the trial-point vector the
    // accepted point was linearized in before it was swapped into x.
    EXPECT_TRUE(solver.HessianAt(x[replay]));
  }
  EXPECT_GT(res[0].iterations, 5);
  EXPECT_EQ(res[0].iterations, res[1].iterations);
  EXPECT_EQ(res[0].licq_failed, res[1].licq_failed);
  EXPECT_EQ(x[0], x[1]);
  EXPECT_EQ(y[0], y[1]);
  EXPECT_LT(products[1], products[0]);
}

// An accepted trial point that was refactorised for its Newton steps keeps
// that factor (Minimize): G of the point before those steps. On this graph
// LICQ fails late (the hand-off exit: x and y are the last good iterate,
// G's pivot ratio ~1e-3 there), and the multipliers of the reused factor
// agree with a fresh factorisation to the Newton correction times the
// condition of G; the iterate is within the acceptance residual of M.
TEST(ConstrainedManifold, ReusedTrialFactorGivesTheIterateMultipliers) {
  std::mt19937 rng(1);
  internal::Model model;
  ASSERT_TRUE(RandomGraphModel(&rng, &model));
  Eigen::VectorXd x = RandomPointOnM(model, &rng), y;
  internal::ConstrainedManifoldSolver solver(model);
  const internal::ConstrainedResult res = solver.Minimize(
      &x, &y, 1e-3, 200, internal::Clock::now() + std::chrono::seconds(10));
  ASSERT_GT(res.iterations, 5);
  ASSERT_EQ(y.size(), model.num_alm());
  // Fewer factorisations than accepted steps plus trial refactorisations:
  // at most one per step after the restoration (it takes <= 6 here; 115 in
  // 84 steps without the reuse).
  EXPECT_LE(solver.factorizations(), res.iterations + 6);
  Eigen::VectorXd y_fresh;
  double residual = 0.0, pivot_ratio = 0.0;
  ASSERT_NO_FATAL_FAILURE(
      FreshMultipliers(model, x, &y_fresh, &residual, &pivot_ratio));
  EXPECT_LE(residual, 1e-8);
  EXPECT_LE((y - y_fresh).norm(), 1e-6 / pivot_ratio * (1.0 + y_fresh.norm()));
}

// Where the trust region converges on M (LICQ holds: the Stiefel problem
// above), the exit restores x onto M and linearizes it with a fresh factor:
// exact multipliers for the certificate.
TEST(ConstrainedManifold, ConvergedExitIsOnMWithFreshMultipliers) {
  const Problem problem = StiefelProblem();
  internal::Model model;
  std::string error;
  ASSERT_TRUE(model.Build(problem, true, &error)) << error;
  model.set_rank(0, 3);
  model.Layout();
  std::mt19937 rng(2);
  Eigen::VectorXd x = RandomPointOnM(model, &rng), y;
  internal::ConstrainedManifoldSolver solver(model);
  const internal::ConstrainedResult res = solver.Minimize(
      &x, &y, 1e-9, 500, internal::Clock::now() + std::chrono::seconds(10));
  ASSERT_TRUE(res.converged);
  Eigen::VectorXd y_fresh;
  double residual = 0.0, pivot_ratio = 0.0;
  ASSERT_NO_FATAL_FAILURE(
      FreshMultipliers(model, x, &y_fresh, &residual, &pivot_ratio));
  EXPECT_LE(residual, 1e-12);
  EXPECT_LE((y - y_fresh).norm(), 1e-8 * (1.0 + y_fresh.norm()));
}

TEST(ConstrainedManifold, DeterministicForASeed) {
  const Problem p = ThetaProblem(9, Cycle(9));
  Solution a, b;
  const Solver::Summary sa = Solve(p, ConstraintMethod::kManifold, &a);
  const Solver::Summary sb = Solve(p, ConstraintMethod::kManifold, &b);
  EXPECT_EQ(sa.primal_objective, sb.primal_objective);
  EXPECT_EQ(sa.inner_iterations, sb.inner_iterations);
  EXPECT_EQ(sa.cg_iterations, sb.cg_iterations);
  EXPECT_EQ(a.factors[0], b.factors[0]);
  EXPECT_EQ(a.y, b.y);
}

// The exported IK hand (Stiefel groups, LP slacks, the 4 x 4 rotation cut):
// LICQ fails where the restoration onto M ends (docs/sdp_solver.md Sec.
// 7.8), so the forced manifold hands over at the first point and must then
// run exactly the ALM path; the automatic rule does not choose it.
TEST(ConstrainedManifold, IkHandOffAtTheFirstPointKeepsTheAlmPath) {
  Problem p;
  ASSERT_TRUE(ReadIkHandProblem(&p));
  Solution sm, sa, sx;
  const Solver::Summary m = Solve(p, ConstraintMethod::kManifold, &sm);
  const Solver::Summary a =
      Solve(p, ConstraintMethod::kAugmentedLagrangian, &sa);
  const Solver::Summary x = Solve(p, ConstraintMethod::kAutomatic, &sx);
  EXPECT_TRUE(m.constraints_on_manifold);
  EXPECT_TRUE(m.manifold_fallback);
  EXPECT_FALSE(x.constraints_on_manifold);
  for (const Solver::Summary* s : {&m, &x}) {
    EXPECT_EQ(s->termination_type, a.termination_type);
    EXPECT_EQ(s->primal_objective, a.primal_objective);
    EXPECT_EQ(s->inner_iterations, a.inner_iterations);
    EXPECT_EQ(s->cg_iterations, a.cg_iterations);
  }
  EXPECT_EQ(sm.y, sa.y);
}

TEST(ConstrainedManifold, StiefelDeterministicForASeed) {
  const Problem p = StiefelProblem();
  Solution a, b;
  const Solver::Summary sa = Solve(p, ConstraintMethod::kManifold, &a);
  const Solver::Summary sb = Solve(p, ConstraintMethod::kManifold, &b);
  ASSERT_TRUE(sa.constraints_on_manifold);
  EXPECT_GT(sa.inner_iterations, 0);
  EXPECT_EQ(sa.primal_objective, sb.primal_objective);
  EXPECT_EQ(sa.inner_iterations, sb.inner_iterations);
  EXPECT_EQ(a.factors[0], b.factors[0]);
  EXPECT_EQ(a.y, b.y);
}

TEST(ConstrainedManifold, InvalidOptions) {
  std::string error;
  Solver::Options options;
  options.manifold_max_constraints = -1;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("manifold_max_constraints"), std::string::npos);
  options = Solver::Options();
  options.constraint_method = static_cast<ConstraintMethod>(7);
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("constraint_method"), std::string::npos);
  EXPECT_STREQ(ConstraintMethodToString(ConstraintMethod::kManifold),
               "MANIFOLD");
  EXPECT_TRUE(Solver::Options().IsValid(&error));
}

}  // namespace
}  // namespace sdp
}  // namespace ceres_ik
