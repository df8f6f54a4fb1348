// Extreme eigenpairs of symmetric matrices for the optimality certificate
// (docs/sdp_solver.md Sec. 3): lambda_min(S_k) and its eigenvector.
//
// Small matrices (n <= Options::dense_max_size) use a dense self-adjoint
// eigensolver. Larger ones never form a dense n x n matrix: Lanczos (Spectra)
// on rho*I - S with rho >= lambda_max(S) from Gershgorin's theorem, so the
// wanted eigenvalue is the largest of a PSD operator; the value is then
// verified by a sparse LDL^T factorisation of S - (lambda - delta) I, which
// proves lambda_min(S) >= lambda - delta (SE-Sync's verification step). When
// the factorisation is indefinite the value falls back to the dense solver.
#ifndef CERES_IK_SDP_EIGENSOLVER_H_
#define CERES_IK_SDP_EIGENSOLVER_H_

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <limits>

namespace ceres_ik {
namespace sdp {

struct MinEigenOptions {
  // Matrices up to this size use the dense solver.
  int dense_max_size = 100;
  // Lanczos: relative tolerance on the Ritz value of rho*I - S.
  double lanczos_tolerance = 1e-10;
  int lanczos_max_iterations = 2000;
  // Lanczos subspace dimension (clamped to [3, n]).
  int lanczos_subspace = 24;
  // The dense solver computes the eigenvector only when the value is below
  // this (otherwise MinEigenResult::vector is empty): the eigenvalues alone
  // cost ~1/4 of the full decomposition (n = 50: 1.9 vs 0.4 M instructions),
  // and the solver needs the vector only for a saddle escape.
  double vector_below = std::numeric_limits<double>::infinity();
};

struct MinEigenResult {
  // A value v with v <= lambda_min(S) up to round-off (rigorous lower value
  // after verification), and an approximate unit eigenvector (empty from
  // the dense solver when value >= MinEigenOptions::vector_below).
  double value = 0.0;
  Eigen::VectorXd vector;
  bool used_dense = true;
};

// S must be symmetric with both triangles stored.
MinEigenResult MinEigenpair(const Eigen::SparseMatrix<double>& S,
                            const MinEigenOptions& options);

// Gershgorin upper bound on lambda_max(S).
double GershgorinUpperBound(const Eigen::SparseMatrix<double>& S);

}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_EIGENSOLVER_H_
