#include "sdp/eigensolver.h"

#include <Spectra/SymEigsSolver.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "sdp/internal/logging.h"

namespace ceres_ik {
namespace sdp {
namespace {

// y = rho * x - S x, the operator whose largest eigenvalue is
// rho - lambda_min(S).
class ShiftedNegativeOp {
 public:
  using Scalar = double;
  ShiftedNegativeOp(const Eigen::SparseMatrix<double>& S, double rho)
      : S_(S), rho_(rho) {}
  Eigen::Index rows() const { return S_.rows(); }
  Eigen::Index cols() const { return S_.cols(); }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, S_.rows());
    Eigen::Map<Eigen::VectorXd> y(y_out, S_.rows());
    y.noalias() = S_ * x;
    y = rho_ * x - y;
  }

 private:
  const Eigen::SparseMatrix<double>& S_;
  double rho_;
};

MinEigenResult Dense(const Eigen::SparseMatrix<double>& S,
                     double vector_below) {
  MinEigenResult result;
  const Eigen::MatrixXd dense = Eigen::MatrixXd(S);
  result.used_dense = true;
  // The values first: the same tridiagonal QR as with eigenvectors, without
  // accumulating the rotations (the values agree to round-off, ~1e-15
  // relative); the full decomposition only when the vector is wanted.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(dense,
                                                    Eigen::EigenvaluesOnly);
  result.value = es.eigenvalues()(0);
  if (!(result.value < vector_below)) return result;
  es.compute(dense);
  result.value = es.eigenvalues()(0);
  result.vector = es.eigenvectors().col(0);
  return result;
}

}  // namespace

double GershgorinUpperBound(const Eigen::SparseMatrix<double>& S) {
  Eigen::VectorXd bound = Eigen::VectorXd::Zero(S.rows());
  for (int c = 0; c < S.outerSize(); ++c) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(S, c); it; ++it) {
      bound(it.row()) +=
          it.row() == it.col() ? it.value() : std::fabs(it.value());
    }
  }
  return S.rows() == 0 ? 0.0 : bound.maxCoeff();
}

MinEigenResult MinEigenpair(const Eigen::SparseMatrix<double>& S,
                            const MinEigenOptions& options) {
  CHECK_EQ(S.rows(), S.cols());
  const int n = static_cast<int>(S.rows());
  if (n <= options.dense_max_size || n <= 3)
    return Dense(S, options.vector_below);

  // rho >= lambda_max(S), plus a margin so rho*I - S is positive definite
  // and its top eigenvalue is well separated from zero.
  const double rho = std::max(GershgorinUpperBound(S), 0.0) + 1.0;
  ShiftedNegativeOp op(S, rho);
  const int ncv = std::min(n, std::max(3, options.lanczos_subspace));
  Spectra::SymEigsSolver<ShiftedNegativeOp> eigs(op, 1, ncv);
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestAlge, options.lanczos_max_iterations,
               options.lanczos_tolerance);
  if (eigs.info() != Spectra::CompInfo::Successful) {
    VLOG(1) << "Lanczos did not converge (n = " << n << "); dense fallback";
    return Dense(S, options.vector_below);
  }
  MinEigenResult result;
  result.used_dense = false;
  result.value = rho - eigs.eigenvalues()(0);
  result.vector = eigs.eigenvectors().col(0);
  // Lanczos finds a Ritz value >= lambda_min; it may have missed a smaller
  // eigenvalue. Verify: S - (value - delta) I must be positive definite
  // (sparse LDL^T, all pivots > 0). The smallest margin that verifies is
  // used, from a round-off floor up: a fixed 1e-9 rho (the only margin
  // before) exceeded the certificate tolerance on arch0 (rho ~ 76 scaled:
  // lambda_min reported as -7.6e-8 = -3.2e-7 in user units at a point whose
  // dense lambda_min is -2e-12, so the staircase climbed from rank 19 to 82
  // and the gap stayed at 1.1e-6 = delta T).
  const double residual =
      (S * result.vector - result.value * result.vector).norm();
  const double floor =
      std::max(1e-12, 10.0 * n * std::numeric_limits<double>::epsilon()) * rho;
  for (const double delta :
       {floor, std::max(floor, 1e-3 * residual), std::max(floor, residual),
        std::max(1e-9 * rho, residual)}) {
    Eigen::SparseMatrix<double> shifted = S;
    for (int i = 0; i < n; ++i) shifted.coeffRef(i, i) -= result.value - delta;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(shifted);
    if (ldlt.info() == Eigen::Success && (ldlt.vectorD().array() > 0.0).all()) {
      result.value -= delta;
      return result;
    }
  }
  VLOG(1) << "Lanczos value " << result.value
          << " not verified by LDL^T; dense fallback (n = " << n << ")";
  return Dense(S, options.vector_below);
}

}  // namespace sdp
}  // namespace ceres_ik
