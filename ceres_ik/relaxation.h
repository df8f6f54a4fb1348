// The SDP relaxation of one IK problem: the only bridge from kinematics into
// sdp/ (docs/sdp_ik.md; design: ../shared/docs/sdp_design.md Sec. 2).
//
// One Gram matrix (SE-Sync style) instead of the paper's many lifted blocks.
// Every rotation variable v (the world frame w, the root, and every free
// one-DOF frame) has a virtual lifted block Y_v with 3 orthonormal rows
// (a point of St(3, r)), Y_v^T standing for world_R_v, so that the 3 x 3
// block G_{u,v} = Y_u Y_v^T of the Gram matrix stands for R_u^T R_v. The
// paper's product blocks (eq. 14, matrix M) are principal submatrices, so
// this is at least as tight as eq. (14).
//
// Hinge (one-DOF frame j about unit axis a, parent variable p, constant
// frame offset B = C_parent * parent_R_rest_j, M = B^T G_{p,j}), with (a, b,
// e = a x b) an orthonormal basis. The exact rotation about a keeps the axis
// fixed: Y_j^T a = Y_p^T B a. So the factor stores only the hinge's b and e
// rows u_b, u_e (an St(2, r) block); its axis row IS the parent's row along
// B a, and Y_j = a (B a)^T Y_p + b u_b^T + e u_e^T. The axis equality
// a^T M a = 1 of a naive lifting sits on the boundary of G >= 0 (no Slater
// point, so the dual is not attained, measured in docs/sdp_solver.md);
// sharing the row removes it. What remains, with p_x = Y_p^T B x:
//
//   G = Y Y^T,  Y = [Y_w; Y_root; u_b1; u_e1; ...],
//   Y_w Y_w^T = Y_root Y_root^T = I_3,  [u_b u_e]^T [u_b u_e] = I_2   (R1)
//   <u_b, p_a> = <u_e, p_a> = 0,
//   <p_b, u_b> = <p_e, u_e>,  <p_b, u_e> = -<p_e, u_b>                (R2)
//
// which force M = K(a, theta) relaxed to the disk: c = <p_b, u_b>,
// s = <p_e, u_b>, c^2 + s^2 <= 1 (paper eq. 8).
// Joint limit [lo, hi], mid m and width w < 2 pi (the chord half-space of
// the paper, exactly conv of the arc together with the disk):
//
//   cos(m) c + sin(m) s >= cos(w / 2)                                  (R3)
//
// Rotation cut (Saunderson, Parrilo, Willsky, SIAM J. Optim. 25(3) 2015):
// for R = G_{w,v}, the 4 x 4 matrix Q(R) below is PSD iff R in conv(SO(3));
// it excludes reflections, which the Stiefel lifting alone allows:
//
//   4 Q(R) = [1+R11+R22+R33  R32-R23        R13-R31        R21-R12      ]
//            [               1+R11-R22-R33  R12+R21        R13+R31      ]
//            [                              1-R11+R22-R33  R23+R32      ]
//            [ (symmetric)                                 1-R11-R22+R33]  (R4)
//
// Objective. Positions are linear in the rotations: p_j = t + A_j(R). The
// root translation t is eliminated in closed form (t = weighted mean of
// y_j - A_j), which leaves a quadratic form in G with constant-trace blocks
// only, so the solver's dual bound needs no bound on ||t||:
//
//   f = sum_j w_j || (y_j - ybar) - (A_j - Abar) ||^2 = <Q, G>,
//   Q = sum_j w_j z_j z_j^T                                            (R5)
//
// with z_j stacking (y_j - ybar) in the world block and -(u_jv - ubar_v) in
// block v (A_j = sum_v R_v u_jv). Lengths are divided by length_scale_mm
// so the SDP is well scaled; <Q, G> * scale^2 is in mm^2.
//
// Tie-break (the optimum must be unique): a DOF that no observed position
// depends on (no observed joint below it, or all observed joints below it
// on its axis with no DOF in between, e.g. a neck twist with only the head
// end observed) does not change f at all. It is fixed at the middle of its
// interval and enters the relaxation as a constant rotation; min f is the
// same, so the bound stays rigorous.
#ifndef CERES_IK_RELAXATION_H_
#define CERES_IK_RELAXATION_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "ceres_ik/ik_relaxation.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"
#include "sdp/problem.h"
#include "sdp/solver.h"

namespace ceres_ik {

enum class RotationCuts {
  kNone,  // Stiefel lifting and hinges only.
  kRoot,  // (R4) on the root rotation (excludes a mirrored skeleton).
  kAll,   // (R4) on every variable frame's world rotation.
};
const char* RotationCutsToString(RotationCuts cuts);
bool RotationCutsFromString(const std::string& text, RotationCuts* cuts);

struct RelaxationOptions {
  RotationCuts rotation_cuts = RotationCuts::kRoot;
  // Lengths are divided by this in the SDP (mm, > 0); 0 = the skeleton's
  // reach (largest rest-pose distance of a joint from the root).
  double length_scale_mm = 0.0;
  // Angular tolerance (rad) of the "observed joints on the axis" test of the
  // tie-break.
  double axis_alignment_tolerance = 1e-9;

  bool IsValid(std::string* error) const;
};

class Relaxation : public IkRelaxation {
 public:
  // Builds the SDP. Observations must be valid for the skeleton.
  static bool Build(const Skeleton& skeleton, const Observations& observations,
                    const RelaxationOptions& options, Relaxation* relaxation,
                    std::string* error);

  // Replaces the observations of a built relaxation by `observations` of
  // the same joints in the same order (positions and weights may differ):
  // only the objective (R5) is rebuilt; the constraints, the tie-break and
  // the length unit stay, so sdp::Solver::Cache can reuse their compiled
  // form. False, the relaxation unchanged, when the joints differ or the
  // observations are invalid: then Build.
  bool UpdateObservations(const Observations& observations) override;

  RelaxationType type() const override { return RelaxationType::kGram; }
  const sdp::Problem& problem() const override { return problem_; }
  // Block index of the Gram matrix G in problem(); its rows are the factor
  // rows of (R1), not 3 per variable: use VirtualFactor() for rotations.
  static constexpr int kGramBlock = 0;
  double length_scale_mm() const override { return length_scale_mm_; }

  // Rotation variables: 0 = world (gauge), 1 = root, then the free DOF
  // frames. Frame f's world rotation is world_R_{variable(f)} * constant(f).
  int num_variables() const { return num_variables_; }
  int variable_of_frame(int f) const { return variable_of_frame_[f]; }
  const Eigen::Matrix3d& constant_of_frame(int f) const {
    return constant_of_frame_[f];
  }
  // DOFs fixed by the tie-break, and their value (rad).
  bool dof_is_fixed(int dof) const { return fixed_dof_[dof]; }
  double fixed_value(int dof) const { return fixed_value_[dof]; }
  int num_fixed_dofs() const override;

  // The virtual factor: 3 rows per variable (3 * num_variables() x r),
  // Y_v = T_v Y, so that its Gram matrix has the blocks G_{u,v} named in
  // (R2)-(R5). Rounding reads rotations from it.
  Eigen::MatrixXd VirtualFactor(const sdp::Solution& solution) const;

  // cos and sin of DOF `dof` (free) read from a virtual Gram matrix.
  void CosSin(const Eigen::MatrixXd& gram, int dof, double* c, double* s) const;
  // The hinge basis (a, b, e) and B of a free DOF, for rounding.
  struct Hinge {
    int dof = -1;
    int frame = -1;
    int parent_variable = -1;
    int variable = -1;
    Eigen::Matrix3d b_matrix = Eigen::Matrix3d::Identity();  // B
    Eigen::Vector3d a, b, e;
    int row_b = -1;  // The factor rows this hinge owns (its b and e
    int row_e = -1;  // directions); its axis row is the parent's.
  };
  const std::vector<Hinge>& hinges() const { return hinges_; }

  // The rank-3 point of the relaxation that a pose stands for: Y_v =
  // world_R_v^T per variable, the slacks of (R3), q of each cut (R4). It is
  // feasible when the pose is within the limits, and <C, X> is then f of the
  // pose with the optimal root translation. A warm start for tracking, and
  // the tests' ground truth.
  sdp::Solution Lift(const Pose& pose) const override;
  // RoundSolution (rounding.h): kHinge, kGlobal, kRank3.
  std::vector<RoundedPose> Round(const sdp::Solution& solution) const override;

  // The root translation that is optimal for given rotations (the closed
  // form eliminated in (R5)): t = sum_j w_j (y_j - A_j) / sum_j w_j, from
  // the pose's angles and root rotation.
  Eigen::Vector3d OptimalRootTranslation(const Pose& pose) const override;

 private:
  // (R5): Q = sum_j w_j z_j z_j^T from observations_ and observed_u_.
  void SetObjective();

  const Skeleton* skeleton_ = nullptr;
  Observations observations_;
  sdp::Problem problem_;
  double length_scale_mm_ = 1.0;
  int num_variables_ = 0;
  std::vector<int> variable_of_frame_;
  std::vector<Eigen::Matrix3d> constant_of_frame_;
  std::vector<bool> fixed_dof_;
  std::vector<double> fixed_value_;
  std::vector<Hinge> hinges_;
  std::vector<int> hinge_of_dof_;
  std::vector<int> limited_hinges_;  // Hinges with an (R3) row, slack order.
  int slack_block_ = -1;
  std::vector<int> cut_variables_;  // Variable of each cut block, in order.
  std::vector<int> cut_blocks_;
  std::vector<Eigen::MatrixXd> virtual_rows_;  // T_v, 3 x gram size.
  // Per observation j: u_j of (R5), the joint's offsets summed along its
  // chain in the coordinates of G's rows (its position relative to the
  // root is linear in G through u_j), mm.
  std::vector<Eigen::VectorXd> observed_u_;
};

// The 4 x 4 matrix Q(R) of (R4) (trace 1; Q = q q^T for R = R(q)).
Eigen::Matrix4d QuaternionGramOfRotation(const Eigen::Matrix3d& rotation);

}  // namespace ceres_ik

#endif  // CERES_IK_RELAXATION_H_
