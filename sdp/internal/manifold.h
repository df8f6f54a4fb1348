// The factor manifold of one block (docs/sdp_solver.md Sec. 2, eq. 2, 5,
// 5a): its row groups Y_I Y_I^T = t I (sphere, scaled Stiefel, oblique),
// the Frobenius sphere ||Y_k||_F^2 = t of a trace constraint, and the linear
// constraint a^T Y = 0 (Block::lin) next to single-row spheres. Free rows
// are unconstrained. Tangent projection, retraction, and the normal-space
// coefficients that give both the Weingarten term of the Riemannian Hessian
// (eq. 5) and the manifold's multipliers Lambda_I (eq. 6).
#ifndef CERES_IK_SDP_INTERNAL_MANIFOLD_H_
#define CERES_IK_SDP_INTERNAL_MANIFOLD_H_

#include <Eigen/Core>
#include <vector>

#include "sdp/internal/block.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

using ConstFactor = Eigen::Map<const RowMatrix>;
using Factor = Eigen::Map<RowMatrix>;

// V_k <- P_Y(V_k): V_I -= sym(V_I Y_I^T) Y_I / t per group (eq. 5a with
// Block::lin).
void ProjectToTangent(const Block& b, const ConstFactor& Yk, Factor Vk);
// The same for the rows of one group (not for blocks with Block::lin; a
// trace group acts on the whole block).
void ProjectGroup(const Group& g, const ConstFactor& Yk, Factor Vk);

// Y_k <- R(Y_k): the polar factor sqrt(t) (Y_I Y_I^T)^{-1/2} Y_I per group,
// normalisation for one row and the Frobenius sphere, alternating
// projections for a^T Y = 0.
void RetractBlock(const Block& b, Factor Yk);

// Per group of b: sym(G_I Y_I^T) / t (1 x 1 for a sphere row or the
// Frobenius sphere; alpha_i of eq. 5a with Block::lin). With G the
// Euclidean gradient this is the Weingarten matrix M_I of eq. (5); with G
// the half-gradient (C - sum y_i A_i) Y it is Lambda_I of eq. (6).
void NormalMultipliers(const Block& b, const ConstFactor& Yk,
                       const ConstFactor& Gk, std::vector<Eigen::MatrixXd>* m);

// O_k -= M_I U_I per group (the Weingarten term of eq. 5).
void ApplyWeingartenBlock(const Block& b, const std::vector<Eigen::MatrixXd>& m,
                          const ConstFactor& Uk, Factor Ok);

// Normal-space coefficients of V at Y for a block with b.lin = a and
// single-row sphere groups (rows i in R, ||Y_i||^2 = t_i): V = P(V) +
// diag(alpha) Y + a beta^T with alpha_i = 0 off R (eq. 5a). An r x r system
// per call.
void LinearNormal(const Block& b, const ConstFactor& Yk, const ConstFactor& Vk,
                  Eigen::VectorXd* alpha, Eigen::VectorXd* beta);

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_MANIFOLD_H_
