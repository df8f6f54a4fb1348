// The moment relaxation of one IK problem (docs/sdp_ik.md Sec. 8): tight on
// inexact fits where the Gram relaxation (relaxation.h) is not.
//
// A degree-2 moment (Shor) relaxation on the vectorised rotations. With
// lengths divided by L (the skeleton's reach) and the root translation
// eliminated in closed form, as in (R5) of relaxation.h:
//
//   x = [1; vec(R_root); for every free hinge h: u_h, w_h, c_h, s_h],
//   X = x x^T relaxed to X >= 0 with X_00 = 1,
//
// where hinge h rotates frame h about its unit axis a by theta_h, (a, b, e)
// is an orthonormal basis, u_h = R_h b, w_h = R_h e (world directions of the
// frame's b and e axes) and (c_h, s_h) = (cos, sin) theta_h. The axis column
// is substituted, not constrained: R_h a = R_p B a holds exactly for a hinge
// with parent rotation R_p and constant offset B, so
//
//   R_h = (R_p B a) a^T + u_h b^T + w_h e^T              (linear in x)
//
// (imposing R_h a = R_p B a as a constraint instead leaves no Slater point).
// Every world rotation, joint position and f are then polynomials in x of
// degree <= 1, 1 and 2; a degree-2 polynomial p(x) is the linear function
// <P, X> of X. The constraint families (each a polynomial identity that
// every pose satisfies, so the lift of any pose within the limits is
// feasible with that pose's f, and the bound is a bound):
//
//   O1  R^T R = I             per rotation (root and hinges), 6 rows
//   O2  R R^T = I             per rotation, 6 rows
//   H   col_k x col_l = col_m per rotation, 9 rows (handedness, det R = 1)
//   U   c^2 + s^2 = 1         per hinge
//   K1  R_h = R_p B K(c, s)   per hinge, 9 rows (degree 1 in R_h, 2 on the
//                             right: "child rotation = parent rotation times
//                             the hinge", which the Gram lifting cannot say)
//   K2  R_p^T R_h = B K(c, s) per hinge, 9 rows
//   K3  R_p = R_h (B K)^T     per hinge, 9 rows
//   LIM cos(m) c + sin(m) s >= cos(w / 2)   per limited hinge (chord of the
//                             arc [lo, hi], m its middle, w its width)
//   LIMX l_i l_j >= 0         per pair of limited hinges, l the chord's
//                             left side minus its right (RLT products)
//
// with K(c, s) = a a^T + c (I - a a^T) + s [a]x. The row-handedness family
// (row cross products) adds nothing to O1 + O2 + H (measured: its rows are
// linear combinations of theirs) and is not built. Constraints whose matrix
// is a linear combination of the others' are removed (sdp/presolve.h): a
// third of the rows on the hand, with no change of the feasible set.
//
// The trace of X is fixed: X_00 = 1, O1 gives ||vec R_root||^2 = 3 and
// ||u_h||^2 = ||w_h||^2 = 1, U gives c^2 + s^2 = 1, so tr X = 4 + 3 H; the
// slacks are bounded too (LIM by 1 - cos(w / 2), LIMX by the product of
// (1 + |cos(w / 2)|)). The solver's bound b^T y + sum_k min(0,
// lambda_min(S_k)) trace_bound_k is therefore rigorous.
//
// DOFs that move no observed joint are fixed by the tie-break
// (tie_break.h) and enter as constant rotations.
#ifndef CERES_IK_MOMENT_RELAXATION_H_
#define CERES_IK_MOMENT_RELAXATION_H_

#include <array>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "ceres_ik/internal/quadratic_form.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/skeleton.h"
#include "sdp/problem.h"
#include "sdp/solution.h"

namespace ceres_ik {

// Which pairs of limited hinges get a LIMX product.
enum class LimitProducts {
  kNone,
  kAncestors,  // Pairs where one hinge is an ancestor of the other.
  kAll,        // Every pair.
};
const char* LimitProductsToString(LimitProducts products);
bool LimitProductsFromString(const std::string& text, LimitProducts* products);

struct MomentRelaxationOptions {
  // The families beyond the base (O1, U, K1, LIM), each redundant for the
  // poses but tightening the relaxation (docs/sdp_ik.md Sec. 8).
  bool row_orthonormality = true;  // O2
  bool handedness = true;          // H
  bool relative_rotation = true;   // K2
  bool parent_from_child = true;   // K3
  LimitProducts limit_products = LimitProducts::kAll;
  // Lengths are divided by this in the SDP (mm, > 0); 0 = the skeleton's
  // reach (largest rest-pose distance of a joint from the root).
  double length_scale_mm = 0.0;
  // Angular tolerance (rad) of the tie-break's "on the axis" test.
  double axis_alignment_tolerance = 1e-9;
  // A constraint is dropped as dependent when the part of its matrix
  // orthogonal to the kept ones has squared norm <= this times its own
  // (relative, in (0, 1); well above the round-off of the test, ~1e-16).
  // The hand's constraint matrix has singular values >= 0.55 on the kept
  // rows and <= 4e-15 on the dropped ones (largest 5.8).
  double dependency_tolerance = 1e-10;

  bool IsValid(std::string* error) const;
};

class MomentRelaxation {
 public:
  // The one PSD block, X; the slacks of LIM and LIMX are block 1.
  static constexpr int kMomentBlock = 0;

  // Builds the SDP. Observations must be valid for the skeleton.
  static bool Build(const Skeleton& skeleton, const Observations& observations,
                    const MomentRelaxationOptions& options,
                    MomentRelaxation* relaxation, std::string* error);

  // As Relaxation::UpdateObservations: the same joints in the same order
  // (positions and weights may differ) rebuild only the objective. False,
  // unchanged, otherwise.
  bool UpdateObservations(const Observations& observations);

  const sdp::Problem& problem() const { return problem_; }
  double length_scale_mm() const { return length_scale_mm_; }
  // SDP objective value -> mm^2 of eq. (4).
  double ToMm2(double sdp_value) const {
    return sdp_value * length_scale_mm_ * length_scale_mm_;
  }
  // Size of X (1 + 9 + 8 per free hinge).
  int size() const { return problem_.block_size(kMomentBlock); }
  int num_hinges() const { return static_cast<int>(hinges_.size()); }
  int num_fixed_dofs() const;
  bool dof_is_fixed(int dof) const { return fixed_dof_[dof]; }

  // Rows per family as built and after the dependent ones were removed.
  struct FamilyRows {
    std::string name;  // "O1", "O2", "H", "U", "K1", "K2", "K3", "LIM", "LIMX"
    int built = 0;
    int kept = 0;
  };
  const std::vector<FamilyRows>& family_rows() const { return family_rows_; }

  // The rank-one point x x^T a pose stands for, with its slacks: feasible
  // when the pose is within the limits, and <C, X> is then f of the pose
  // with the optimal root translation (mm^2 via ToMm2). Factors only (no
  // multipliers).
  sdp::Solution Lift(const Pose& pose) const;
  // x of Lift (the moment vector of the pose).
  Eigen::VectorXd MomentVector(const Pose& pose) const;

  // A pose from a solution's first moments X_0j: the root rotation projected
  // to SO(3), each angle atan2(s, c), fixed DOFs at their value, angles
  // wrapped into their limits, the root translation optimal for them.
  Pose FirstMomentPose(const sdp::Solution& solution) const;

  // The root translation optimal for the pose's rotations (the closed form
  // eliminated from the objective).
  Eigen::Vector3d OptimalRootTranslation(const Pose& pose) const;

 private:
  struct Hinge {
    int dof = -1;
    int frame = -1;
    int parent_variable = -1;  // 0 = root, h + 1 = hinge h.
    Eigen::Matrix3d b_matrix = Eigen::Matrix3d::Identity();  // B
    Eigen::Vector3d a, b, e;
    int first = -1;  // Index of u_h in x; w, c, s follow.
    int c() const { return first + 6; }
    int s() const { return first + 7; }
  };
  using RotationForms = std::array<internal::LinearForm, 9>;  // (i, k) at
                                                              // i + 3 k.

  void SetObjective();

  const Skeleton* skeleton_ = nullptr;
  Observations observations_;
  sdp::Problem problem_;
  double length_scale_mm_ = 1.0;
  std::vector<bool> fixed_dof_;
  std::vector<double> fixed_value_;
  std::vector<Hinge> hinges_;
  std::vector<RotationForms> rotation_;  // Per rotation variable.
  std::vector<int> variable_of_frame_;
  std::vector<Eigen::Matrix3d> constant_of_frame_;
  // Per observation: its joint's position relative to the root (lengths in
  // units of L), 3 linear forms in x.
  std::vector<std::array<internal::LinearForm, 3>> observed_forms_;
  // The slack rows: hinge index pairs (second = -1 for a LIM row).
  std::vector<std::pair<int, int>> slack_rows_;
  int slack_block_ = -1;
  std::vector<FamilyRows> family_rows_;
};

}  // namespace ceres_ik

#endif  // CERES_IK_MOMENT_RELAXATION_H_
