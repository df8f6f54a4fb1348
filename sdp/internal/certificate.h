// The optimality certificate and the rigorous dual bound
// (docs/sdp_solver.md Sec. 4, eq. 6-9), scaled units.
#ifndef CERES_IK_SDP_INTERNAL_CERTIFICATE_H_
#define CERES_IK_SDP_INTERNAL_CERTIFICATE_H_

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <vector>

#include "sdp/eigensolver.h"
#include "sdp/internal/model.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

struct Certificate {
  std::vector<double> lambda_min;  // per block, scaled units
  std::vector<Eigen::VectorXd> vectors;
  std::vector<Eigen::MatrixXd> group_multipliers;  // per block, per group
  double dual_value = 0.0;  // b^T y + sum t tr(Lambda), scaled
  double dual_bound = 0.0;  // corrected, scaled; -inf if none
  double trace_bound = 0.0;

  // min_k lambda_min(S_k) (+inf without blocks).
  double MinEigenvalue() const;
};

// Multipliers Lambda_g = sym((S_eff Y)_I Y_I^T) / t from the half-gradient
// H = (C - sum y_i A_i) Y (eq. 6), per block and row group.
std::vector<std::vector<Eigen::MatrixXd>> GroupMultipliers(
    const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& y);

// S_k = C_k - sum_i y_i (A_i)_k - sum_g E_g Lambda_g E_g^T (eq. 6), both
// triangles stored.
Eigen::SparseMatrix<double> SlackMatrix(
    const Model& model, int k, const Eigen::VectorXd& y,
    const std::vector<Eigen::MatrixXd>& lambdas);

// lambda_min(S_k) per block and the best rigorous bound of eq. (8), (8a),
// (9), (9c) at (x, y). zero_group_multipliers: Lambda_g = 0 instead of
// eq. (6) (any Lambda gives a valid bound; with y = 0 this is the trivial
// bound 0 of a PSD C).
Certificate ComputeCertificate(const Model& model, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& y,
                               const MinEigenOptions& eig_options,
                               bool zero_group_multipliers = false);

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_CERTIFICATE_H_
