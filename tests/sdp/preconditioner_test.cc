#include "sdp/internal/preconditioner.h"

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "sdp/internal/model.h"
#include "sdp/internal/trust_region.h"
#include "sdp/problem.h"
#include "tests/sdp/ik_hand_problem.h"
#include "tests/sdp/theta_problem.h"

namespace ceres_ik {
namespace sdp {
namespace internal {
namespace {

// A(YY^T) is quadratic in Y, so central differences are exact up to
// round-off of the O(1) entries.
constexpr double kDifferenceStep = 1e-4;
constexpr double kTolerance = 1e-8;
// A single-precision dense factor (theta2-sized Gram matrices) inverts M to
// about FLT_EPSILON times the amplification sigma |J J^T| / c of the
// Woodbury difference: measured 1e-5 relative on K_16 at sigma = 50.
constexpr double kSingleTolerance = 1e-4;

// The exported IK hand instance: Stiefel groups, an LP block and a free
// 4 x 4 block; the model at random factors of the automatic ranks.
struct Fixture {
  Problem problem;
  Model model;
  Eigen::VectorXd x;
};
void MakeFixture(Fixture* f) {
  ASSERT_TRUE(ReadIkHandProblem(&f->problem));
  std::string error;
  ASSERT_TRUE(f->model.Build(f->problem, true, &error)) << error;
  for (int k = 0; k < f->model.num_blocks(); ++k) {
    const Block& b = f->model.block(k);
    f->model.set_rank(k, b.diagonal ? 1 : std::min(b.n, 5));
  }
  f->model.Layout();
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0.0, 1.0);
  f->x.resize(f->model.num_vars());
  for (int i = 0; i < f->x.size(); ++i) f->x(i) = g(rng);
  f->model.Retract(&f->x);
}

// J by central differences of A(YY^T), rows projected onto the tangent
// space when `project`.
Eigen::MatrixXd Jacobian(const Model& model, const Eigen::VectorXd& x,
                         bool project) {
  const int nv = model.num_vars(), m = model.num_alm();
  Eigen::MatrixXd J(m, nv);
  Eigen::VectorXd ap, am, xp, xm;
  double obj;
  for (int v = 0; v < nv; ++v) {
    xp = x;
    xm = x;
    xp(v) += kDifferenceStep;
    xm(v) -= kDifferenceStep;
    model.Forward(xp, &obj, &ap);
    model.Forward(xm, &obj, &am);
    J.col(v) = (ap - am) / (2.0 * kDifferenceStep);
  }
  for (int a = 0; project && a < m; ++a) {
    Eigen::VectorXd row = J.row(a).transpose();
    model.Project(x, &row);
    J.row(a) = row.transpose();
  }
  return J;
}

TEST(PenaltyPreconditioner, InvertsTheDensePenaltyMatrixOnTheTangentSpace) {
  Fixture f;
  MakeFixture(&f);
  const Eigen::MatrixXd Jt = Jacobian(f.model, f.x, true);
  for (double sigma : {1.0, 100.0}) {
    SCOPED_TRACE("sigma " + std::to_string(sigma));
    const double c = 0.7;
    PenaltyPreconditioner prec(f.model);
    ASSERT_TRUE(prec.Setup(f.x, sigma, c));
    // M = I + (sigma / c) J_t^T J_t, dense.
    const int nv = f.model.num_vars();
    const Eigen::MatrixXd M =
        Eigen::MatrixXd::Identity(nv, nv) + (sigma / c) * Jt.transpose() * Jt;
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0.0, 1.0);
    for (int trial = 0; trial < 3; ++trial) {
      Eigen::VectorXd v(nv);
      for (int i = 0; i < nv; ++i) v(i) = g(rng);
      f.model.Project(f.x, &v);
      const Eigen::VectorXd r = M * v;  // tangent: J_t rows are
      Eigen::VectorXd z;
      prec.Apply(r, &z);
      EXPECT_LE((z - v).norm(), kTolerance * (1.0 + sigma) * v.norm());
      // z stays tangent.
      Eigen::VectorXd pz = z;
      f.model.Project(f.x, &pz);
      EXPECT_LE((pz - z).norm(), kTolerance * z.norm());
    }
  }
}

// Lovasz theta of a graph on n vertices: trace X = 1 is the Frobenius
// sphere, the edge constraints X_ij = 0 go to the ALM. The preconditioner
// uses the unprojected rows of J there (dense J_t on the block otherwise),
// i.e. M = I + (sigma / c) J^T J, and asks for its result to be projected.
// The second Setup is dense when the first sparse factor filled
// (`expect_dense`), and then in single precision at this sigma.
void CheckTraceSphere(int n, const std::vector<std::pair<int, int>>& edges,
                      bool expect_dense) {
  const Problem p = ThetaProblem(n, edges);
  Model model;
  std::string error;
  ASSERT_TRUE(model.Build(p, true, &error)) << error;
  ASSERT_EQ(model.num_alm(), static_cast<int>(edges.size()));
  model.set_rank(0, 3);
  model.Layout();
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::VectorXd x(model.num_vars());
  for (int i = 0; i < x.size(); ++i) x(i) = g(rng);
  model.Retract(&x);
  const Eigen::MatrixXd J = Jacobian(model, x, false);
  const double sigma = 50.0, c = 0.3;
  PenaltyPreconditioner prec(model);
  for (int setup = 0; setup < 2; ++setup) {
    SCOPED_TRACE("setup " + std::to_string(setup));
    ASSERT_TRUE(prec.Setup(x, sigma, c));
    EXPECT_TRUE(prec.project_output());
    EXPECT_EQ(prec.dense(), expect_dense && setup == 1);
    EXPECT_EQ(prec.single_precision(), expect_dense && setup == 1);
    const int nv = model.num_vars();
    const Eigen::MatrixXd M =
        Eigen::MatrixXd::Identity(nv, nv) + (sigma / c) * J.transpose() * J;
    for (int trial = 0; trial < 3; ++trial) {
      Eigen::VectorXd v(nv);
      for (int i = 0; i < nv; ++i) v(i) = g(rng);
      Eigen::VectorXd z;
      prec.Apply(M * v, &z);
      EXPECT_LE((z - v).norm(), prec.single_precision()
                                    ? kSingleTolerance * v.norm()
                                    : kTolerance * (1.0 + sigma) * v.norm());
      // P M^{-1} P is positive definite on the tangent space.
      Eigen::VectorXd t = v;
      model.Project(x, &t);
      prec.Apply(t, &z);
      model.Project(x, &z);
      EXPECT_GT(t.dot(z), 0.0);
    }
  }
}

// The 7-cycle with chords (0, 3), (2, 5): a sparse factor.
TEST(PenaltyPreconditioner, TraceSphereUsesTheUnprojectedJacobian) {
  std::vector<std::pair<int, int>> edges = {{0, 3}, {2, 5}};
  for (int i = 0; i < 7; ++i) edges.emplace_back(i, (i + 1) % 7);
  CheckTraceSphere(7, edges, false);
}

// K_16: J J^T has the pattern of the line graph of K_16 (each of the 120
// rows meets 28 others), whose factor fills; the second Setup is dense.
TEST(PenaltyPreconditioner, FilledFactorGoesDense) {
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < 16; ++i)
    for (int j = i + 1; j < 16; ++j) edges.emplace_back(i, j);
  CheckTraceSphere(16, edges, true);
}

// A random theta graph on `n` vertices (trace sphere), edge probability
// `percent`, at rank `rank` from a random point.
struct ThetaFixture {
  Problem problem;
  Model model;
  Eigen::VectorXd x;
};
void MakeThetaFixture(int n, int percent, int rank, ThetaFixture* f) {
  std::mt19937 rng(5);
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (static_cast<int>(rng() % 100) < percent) edges.emplace_back(i, j);
  f->problem = ThetaProblem(n, edges);
  std::string error;
  ASSERT_TRUE(f->model.Build(f->problem, true, &error)) << error;
  f->model.set_rank(0, rank);
  f->model.Layout();
  std::normal_distribution<double> g(0.0, 1.0);
  f->x.resize(f->model.num_vars());
  for (int i = 0; i < f->x.size(); ++i) f->x(i) = g(rng);
  f->model.Retract(&f->x);
}

// Single precision only while the regularisation c / sigma dominates its
// rounding (kSingleMargin): at sigma = 1e9 the dense factor of K_16 is in
// double and as exact as the sparse one.
TEST(PenaltyPreconditioner, SinglePrecisionOnlyAboveTheMargin) {
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < 16; ++i)
    for (int j = i + 1; j < 16; ++j) edges.emplace_back(i, j);
  const Problem p = ThetaProblem(16, edges);
  Model model;
  std::string error;
  ASSERT_TRUE(model.Build(p, true, &error)) << error;
  model.set_rank(0, 3);
  model.Layout();
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(model.num_vars(), -1, 2);
  model.Retract(&x);
  PenaltyPreconditioner prec(model);
  const double c = 0.3;
  ASSERT_TRUE(prec.Setup(x, 50.0, c));  // sparse, decides dense
  ASSERT_TRUE(prec.Setup(x, 50.0, c));
  EXPECT_TRUE(prec.single_precision());
  ASSERT_TRUE(prec.Setup(x, 1e9, c));
  EXPECT_TRUE(prec.dense());
  EXPECT_FALSE(prec.single_precision());
}

// A dense single-precision factor kept across solves and sigma changes
// (TrustRegionSolver::RenewalDue) is still a valid preconditioner: the ALM
// subproblems of a 50-vertex theta graph (m = 252, dense Gram factor) at
// sigma = 10, 40, 160, solved one after the other by the same solver, end
// at the same values of L as without the preconditioner, with fewer set-ups
// than the Amortized refresh made.
TEST(PenaltyPreconditioner, KeptDenseFactorGivesTheSameSolutions) {
  ThetaFixture f;
  MakeThetaFixture(50, 20, 8, &f);
  ASSERT_GE(f.model.num_alm(), 100);
  const Eigen::VectorXd y = Eigen::VectorXd::Zero(f.model.num_alm());
  std::vector<double> values[2];
  for (int preconditioned = 0; preconditioned < 2; ++preconditioned) {
    TrustRegionOptions options;
    options.preconditioner = preconditioned == 1;
    TrustRegionSolver solver(f.model, options);
    Eigen::VectorXd x = f.x;
    for (double sigma : {10.0, 40.0, 160.0}) {
      SCOPED_TRACE("sigma " + std::to_string(sigma));
      const InnerResult res =
          solver.Minimize(&x, y, sigma, 1e-9, 2000,
                          Clock::now() + std::chrono::seconds(20), nullptr);
      EXPECT_LE(res.gradient_norm, 1e-9);
      values[preconditioned].push_back(res.value);
    }
    if (preconditioned == 1) {
      EXPECT_TRUE(solver.preconditioner_dense());
      // 5 (the first sparse); 8 when a dense factor was re-formed after
      // preconditioner_refresh steps and on a new sigma once Amortized.
      EXPECT_LE(solver.preconditioner_setups(), 6);
    }
  }
  for (size_t s = 0; s < values[0].size(); ++s)
    EXPECT_NEAR(values[0][s], values[1][s], 1e-7 * std::fabs(values[0][s]));
}

// TrustRegionOptions::replay_rejected: after a rejected step the
// preconditioned CG path recorded at the larger radius is cut at the new
// one. A random theta graph (trace sphere, 30 vertices) from a random
// point at sigma = 100: the same iterates, steps and result as running the
// CG again, with fewer Hessian-vector products.
TEST(PenaltyPreconditioner, ReplayAfterRejectionTakesTheSameSteps) {
  std::mt19937 rng(5);
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < 30; ++i)
    for (int j = i + 1; j < 30; ++j)
      if (rng() % 100 < 20) edges.emplace_back(i, j);
  const Problem problem = ThetaProblem(30, edges);
  Model model;
  std::string error;
  ASSERT_TRUE(model.Build(problem, true, &error)) << error;
  model.set_rank(0, 8);
  model.Layout();
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::VectorXd x0(model.num_vars());
  for (int i = 0; i < x0.size(); ++i) x0(i) = g(rng);
  model.Retract(&x0);
  const Eigen::VectorXd y = Eigen::VectorXd::Zero(model.num_alm());
  Eigen::VectorXd x[2];
  InnerResult res[2];
  long products[2], replayed[2];
  for (int replay = 0; replay < 2; ++replay) {
    TrustRegionOptions options;
    options.replay_rejected = replay == 1;
    TrustRegionSolver solver(model, options);
    x[replay] = x0;
    res[replay] =
        solver.Minimize(&x[replay], y, 100.0, 1e-10, 60,
                        Clock::now() + std::chrono::seconds(10), nullptr);
    products[replay] = solver.cg_iterations();
    replayed[replay] = solver.replayed_steps();
  }
  EXPECT_EQ(replayed[0], 0);
  EXPECT_GT(replayed[1], 0);
  EXPECT_EQ(res[0].iterations, res[1].iterations);
  EXPECT_EQ(x[0], x[1]);
  EXPECT_EQ(products[0], products[1] + replayed[1]);
}

TEST(PenaltyPreconditioner, NotUsedWithoutConstraints) {
  Problem p;
  p.AddPsdBlock(3);
  p.AddObjectiveEntry(0, 0, 1, 1.0);
  for (int i = 0; i < 3; ++i) p.SetFixedDiagonal(0, i, 1.0);
  Model model;
  std::string error;
  ASSERT_TRUE(model.Build(p, true, &error)) << error;
  model.set_rank(0, 2);
  model.Layout();
  Eigen::VectorXd x = Eigen::VectorXd::Ones(model.num_vars());
  model.Retract(&x);
  ASSERT_EQ(model.num_alm(), 0);
  PenaltyPreconditioner prec(model);
  EXPECT_FALSE(prec.Setup(x, 1.0, 1.0));
}

}  // namespace
}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
