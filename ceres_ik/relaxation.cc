#include "ceres_ik/relaxation.h"

#include <cmath>

#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/internal/enum_names.h"
#include "ceres_ik/internal/relaxation_geometry.h"
#include "ceres_ik/rounding.h"
#include "ceres_ik/tie_break.h"
#include "sdp/internal/logging.h"

namespace ceres_ik {
namespace {

// A limit interval this close to a full circle gets no chord constraint: the
// disk is then already conv of the arc (to round-off).
constexpr double kFullCircleTolerance = 1e-9;

// Adds coefficient * G(row, col) (one entry of the Gram block, not its
// symmetric twin) to constraint i. sdp::Problem's off-diagonal triplets
// stand for both twins (2 * value * G_rc), hence the halving.
void AddGramTerm(sdp::Problem* problem, int constraint, int row, int col,
                 double coefficient) {
  if (coefficient == 0.0) return;
  if (row == col) {
    problem->AddConstraintEntry(constraint, Relaxation::kGramBlock, row, row,
                                coefficient);
  } else {
    problem->AddConstraintEntry(constraint, Relaxation::kGramBlock,
                                std::min(row, col), std::max(row, col),
                                0.5 * coefficient);
  }
}

// Adds scale * <row `row` of Y, sum_k x_k row k of Y> = scale * sum_k x_k
// G(row, k) to constraint i.
void AddRowForm(sdp::Problem* problem, int constraint, int row,
                const Eigen::VectorXd& x, double scale) {
  for (int k = 0; k < x.size(); ++k) {
    if (x[k] != 0.0) AddGramTerm(problem, constraint, row, k, scale * x[k]);
  }
}

}  // namespace

constexpr internal::EnumName<RotationCuts> kRotationCutsNames[] = {
    {RotationCuts::kNone, "none"},
    {RotationCuts::kRoot, "root"},
    {RotationCuts::kAll, "all"},
};

const char* RotationCutsToString(RotationCuts cuts) {
  return internal::EnumToString(kRotationCutsNames, cuts);
}

bool RotationCutsFromString(const std::string& text, RotationCuts* cuts) {
  return internal::EnumFromString(kRotationCutsNames, text, cuts);
}

bool RelaxationOptions::IsValid(std::string* error) const {
  if (!(length_scale_mm >= 0.0) || !std::isfinite(length_scale_mm)) {
    *error = "length_scale_mm must be finite and >= 0 (0 = automatic)";
    return false;
  }
  if (!(axis_alignment_tolerance >= 0.0)) {
    *error = "axis_alignment_tolerance must be >= 0";
    return false;
  }
  return true;
}

Eigen::Matrix4d QuaternionGramOfRotation(const Eigen::Matrix3d& r) {
  Eigen::Matrix4d q;
  q(0, 0) = 1 + r(0, 0) + r(1, 1) + r(2, 2);
  q(1, 1) = 1 + r(0, 0) - r(1, 1) - r(2, 2);
  q(2, 2) = 1 - r(0, 0) + r(1, 1) - r(2, 2);
  q(3, 3) = 1 - r(0, 0) - r(1, 1) + r(2, 2);
  q(0, 1) = q(1, 0) = r(2, 1) - r(1, 2);
  q(0, 2) = q(2, 0) = r(0, 2) - r(2, 0);
  q(0, 3) = q(3, 0) = r(1, 0) - r(0, 1);
  q(1, 2) = q(2, 1) = r(0, 1) + r(1, 0);
  q(1, 3) = q(3, 1) = r(0, 2) + r(2, 0);
  q(2, 3) = q(3, 2) = r(1, 2) + r(2, 1);
  return 0.25 * q;
}

int Relaxation::num_fixed_dofs() const {
  int n = 0;
  for (bool f : fixed_dof_) n += f ? 1 : 0;
  return n;
}

bool Relaxation::Build(const Skeleton& skeleton,
                       const Observations& observations,
                       const RelaxationOptions& options, Relaxation* relaxation,
                       std::string* error) {
  if (!options.IsValid(error)) return false;
  if (!ValidateObservations(skeleton, observations, error)) return false;
  Relaxation out;
  out.skeleton_ = &skeleton;
  out.observations_ = observations;
  out.length_scale_mm_ = options.length_scale_mm > 0.0
                             ? options.length_scale_mm
                             : std::max(1.0, internal::SkeletonReach(skeleton));
  const int num_frames = skeleton.num_frames();
  const int num_dofs = skeleton.num_dofs();

  // ---- Tie-break: DOFs that no observed position depends on. -----------
  const TieBreak tie_break = FixUnobservableDofs(
      skeleton, observations, options.axis_alignment_tolerance);
  out.fixed_dof_ = tie_break.fixed;
  out.fixed_value_ = tie_break.value;

  // ---- Rotation variables and the frames' constant offsets. -----------
  out.variable_of_frame_.assign(num_frames, -1);
  out.constant_of_frame_.assign(num_frames, Eigen::Matrix3d::Identity());
  out.hinge_of_dof_.assign(num_dofs, -1);
  int num_variables = 2;  // World, root.
  out.variable_of_frame_[0] = 1;
  for (int f = 1; f < num_frames; ++f) {
    const OneDofFrame& frame = skeleton.frame(f);
    const int p = frame.parent;
    const Eigen::Matrix3d b_matrix =
        out.constant_of_frame_[p] * frame.parent_R_rest;
    if (frame.dof >= 0 && !out.fixed_dof_[frame.dof]) {
      Hinge hinge;
      hinge.dof = frame.dof;
      hinge.frame = f;
      hinge.parent_variable = out.variable_of_frame_[p];
      hinge.variable = num_variables;
      hinge.b_matrix = b_matrix;
      hinge.a = frame.axis;
      hinge.b = internal::UnitOrthogonal(frame.axis);
      hinge.e = hinge.a.cross(hinge.b);
      out.hinge_of_dof_[frame.dof] = static_cast<int>(out.hinges_.size());
      out.hinges_.push_back(hinge);
      out.variable_of_frame_[f] = num_variables++;
    } else {
      out.variable_of_frame_[f] = out.variable_of_frame_[p];
      out.constant_of_frame_[f] = b_matrix;
      if (frame.dof >= 0) {
        const double m = out.fixed_value_[frame.dof];
        out.constant_of_frame_[f] *=
            AxisRotation<double>(frame.axis, std::cos(m), std::sin(m));
      }
    }
  }
  out.num_variables_ = num_variables;

  // ---- The factor's rows (R1) and each variable's virtual block. --------
  // World and root own 3 rows each, a hinge 2 (its b and e directions);
  // a hinge's axis row is its parent's (B a) row, so the virtual block
  // Y_v = T_v Y with T_v = a (B a)^T T_p + b e_{r1}^T + e e_{r2}^T.
  const int gram_size = 6 + 2 * static_cast<int>(out.hinges_.size());
  out.virtual_rows_.assign(num_variables, Eigen::MatrixXd::Zero(3, gram_size));
  out.virtual_rows_[0].block<3, 3>(0, 0).setIdentity();
  out.virtual_rows_[1].block<3, 3>(0, 3).setIdentity();
  for (size_t h = 0; h < out.hinges_.size(); ++h) {
    Hinge& hinge = out.hinges_[h];
    hinge.row_b = 6 + 2 * static_cast<int>(h);
    hinge.row_e = hinge.row_b + 1;
    const Eigen::MatrixXd& parent = out.virtual_rows_[hinge.parent_variable];
    Eigen::MatrixXd& t = out.virtual_rows_[hinge.variable];
    t = hinge.a * ((hinge.b_matrix * hinge.a).transpose() * parent);
    t.col(hinge.row_b) += hinge.b;
    t.col(hinge.row_e) += hinge.e;
  }

  sdp::Problem& problem = out.problem_;
  CHECK_EQ(problem.AddPsdBlock(gram_size), kGramBlock);
  problem.AddIdentitySubblock(kGramBlock, 0, 3);  // World.
  problem.AddIdentitySubblock(kGramBlock, 3, 3);  // Root.
  for (const Hinge& hinge : out.hinges_) {
    problem.AddIdentitySubblock(kGramBlock, hinge.row_b, 2);
  }

  // ---- Objective (R5). ---------------------------------------------------
  // observed_u_[j]: sum_v T_v^T u_jv, the joint's offset sum in factor
  // coordinates.
  const int num_observed = static_cast<int>(observations.joints.size());
  out.observed_u_.assign(num_observed, Eigen::VectorXd::Zero(gram_size));
  for (int j = 0; j < num_observed; ++j) {
    for (int k : skeleton.position_chain(observations.joints[j].joint)) {
      const int p = skeleton.frame(k).parent;
      const int v = out.variable_of_frame_[p];
      out.observed_u_[j] +=
          out.virtual_rows_[v].transpose() *
          (out.constant_of_frame_[p] * skeleton.frame(k).offset);
    }
  }
  out.SetObjective();

  // ---- Hinges (R2) and limits (R3). -------------------------------------
  std::vector<int> limited;  // Hinges with a chord constraint.
  double slack_trace_bound = 0.0;
  for (size_t h = 0; h < out.hinges_.size(); ++h) {
    const DofInfo& info = skeleton.dof(out.hinges_[h].dof);
    if (info.upper - info.lower < 2.0 * M_PI - kFullCircleTolerance) {
      limited.push_back(static_cast<int>(h));
      // slack = cos(theta - m) - cos(w / 2) <= 1 - cos(w / 2).
      slack_trace_bound += 1.0 - std::cos(0.5 * (info.upper - info.lower));
    }
  }
  const int slack_block =
      limited.empty()
          ? -1
          : problem.AddDiagonalBlock(static_cast<int>(limited.size()));
  if (slack_block >= 0) {
    problem.SetTraceBound(slack_block, std::max(slack_trace_bound, 1e-12));
  }
  out.limited_hinges_ = limited;
  out.slack_block_ = slack_block;
  for (const Hinge& hinge : out.hinges_) {
    const Eigen::MatrixXd& parent = out.virtual_rows_[hinge.parent_variable];
    // The parent's rows along B a, B b, B e, in factor coordinates.
    const Eigen::VectorXd w = parent.transpose() * (hinge.b_matrix * hinge.a);
    const Eigen::VectorXd pb = parent.transpose() * (hinge.b_matrix * hinge.b);
    const Eigen::VectorXd pe = parent.transpose() * (hinge.b_matrix * hinge.e);
    // u_b, u_e orthogonal to the axis row (the axis itself is shared).
    int i = problem.AddConstraint(0.0);
    AddRowForm(&problem, i, hinge.row_b, w, 1.0);
    i = problem.AddConstraint(0.0);
    AddRowForm(&problem, i, hinge.row_e, w, 1.0);
    // <p_b, u_b> = <p_e, u_e> and <p_b, u_e> = -<p_e, u_b>.
    i = problem.AddConstraint(0.0);
    AddRowForm(&problem, i, hinge.row_b, pb, 1.0);
    AddRowForm(&problem, i, hinge.row_e, pe, -1.0);
    i = problem.AddConstraint(0.0);
    AddRowForm(&problem, i, hinge.row_e, pb, 1.0);
    AddRowForm(&problem, i, hinge.row_b, pe, 1.0);
  }
  for (size_t l = 0; l < limited.size(); ++l) {
    const Hinge& hinge = out.hinges_[limited[l]];
    const DofInfo& info = skeleton.dof(hinge.dof);
    const double mid = 0.5 * (info.lower + info.upper);
    const double half_width = 0.5 * (info.upper - info.lower);
    const Eigen::MatrixXd& parent = out.virtual_rows_[hinge.parent_variable];
    const Eigen::VectorXd pb = parent.transpose() * (hinge.b_matrix * hinge.b);
    const Eigen::VectorXd pe = parent.transpose() * (hinge.b_matrix * hinge.e);
    // cos(m) c + sin(m) s - slack = cos(w/2), c = <p_b, u_b>, s = <p_e, u_b>.
    const int i = problem.AddConstraint(std::cos(half_width));
    AddRowForm(&problem, i, hinge.row_b, pb, std::cos(mid));
    AddRowForm(&problem, i, hinge.row_b, pe, std::sin(mid));
    problem.AddConstraintEntry(i, slack_block, static_cast<int>(l),
                               static_cast<int>(l), -1.0);
  }

  // ---- Rotation cuts (R4): Z_v = Q(G_{w,v}) >= 0. -----------------------
  std::vector<int> cut_variables;
  if (options.rotation_cuts == RotationCuts::kRoot) cut_variables = {1};
  if (options.rotation_cuts == RotationCuts::kAll) {
    for (int v = 1; v < num_variables; ++v) cut_variables.push_back(v);
  }
  out.cut_variables_ = cut_variables;
  const Eigen::Matrix4d q0 = QuaternionGramOfRotation(Eigen::Matrix3d::Zero());
  for (int v : cut_variables) {
    const int z = problem.AddPsdBlock(4);
    problem.SetTraceBound(z, 1.0);  // trace Q(R) = 1.
    out.cut_blocks_.push_back(z);
    // Q(R) = Q0 + sum_rc R_rc (Q(E_rc) - Q0), R_rc = e_r^T G_{w,v} e_c.
    for (int a = 0; a < 4; ++a) {
      for (int b = a; b < 4; ++b) {
        const int i = problem.AddConstraint(q0(a, b));
        problem.AddConstraintEntry(i, z, a, b, a == b ? 1.0 : 0.5);
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 3; ++c) {
            Eigen::Matrix3d unit = Eigen::Matrix3d::Zero();
            unit(r, c) = 1.0;
            const double coefficient =
                QuaternionGramOfRotation(unit)(a, b) - q0(a, b);
            // World row r is factor row r.
            AddRowForm(&problem, i, r, out.virtual_rows_[v].row(c).transpose(),
                       -coefficient);
          }
        }
      }
    }
  }
  *relaxation = std::move(out);
  return true;
}

void Relaxation::SetObjective() {
  const int gram_size = problem_.block_size(kGramBlock);
  const double scale = 1.0 / length_scale_mm_;
  const int num_observed = static_cast<int>(observations_.joints.size());
  Eigen::VectorXd u_mean = Eigen::VectorXd::Zero(gram_size);
  Eigen::Vector3d y_mean = Eigen::Vector3d::Zero();
  double total_weight = 0.0;
  for (int j = 0; j < num_observed; ++j) {
    const JointObservation& o = observations_.joints[j];
    u_mean += o.weight * observed_u_[j];
    y_mean += o.weight * o.position;
    total_weight += o.weight;
  }
  u_mean /= total_weight;
  y_mean /= total_weight;
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(gram_size, gram_size);
  for (int j = 0; j < num_observed; ++j) {
    const JointObservation& o = observations_.joints[j];
    Eigen::VectorXd z = -(observed_u_[j] - u_mean) * scale;
    z.head<3>() += (o.position - y_mean) * scale;  // World rows.
    q.selfadjointView<Eigen::Upper>().rankUpdate(z, o.weight);
  }
  problem_.ClearObjective();
  for (int c = 0; c < gram_size; ++c) {
    for (int r = 0; r <= c; ++r) {
      if (q(r, c) != 0.0) {
        problem_.AddObjectiveEntry(kGramBlock, r, c, q(r, c));
      }
    }
  }
}

bool Relaxation::UpdateObservations(const Observations& observations) {
  if (skeleton_ == nullptr ||
      !SameObservedJoints(observations, observations_)) {
    return false;
  }
  std::string error;
  if (!ValidateObservations(*skeleton_, observations, &error)) return false;
  observations_ = observations;
  SetObjective();
  return true;
}

Eigen::MatrixXd Relaxation::VirtualFactor(const sdp::Solution& solution) const {
  const Eigen::MatrixXd& y = solution.factors[kGramBlock];
  Eigen::MatrixXd virtual_factor(3 * num_variables_, y.cols());
  for (int v = 0; v < num_variables_; ++v) {
    virtual_factor.middleRows<3>(3 * v) = virtual_rows_[v] * y;
  }
  return virtual_factor;
}

void Relaxation::CosSin(const Eigen::MatrixXd& gram, int dof, double* c,
                        double* s) const {
  const Hinge& hinge = hinges_[hinge_of_dof_[dof]];
  const Eigen::Matrix3d block =
      gram.block<3, 3>(3 * hinge.parent_variable, 3 * hinge.variable);
  const Eigen::Matrix3d m = hinge.b_matrix.transpose() * block;
  *c = hinge.b.dot(m * hinge.b);
  *s = hinge.e.dot(m * hinge.b);
}

sdp::Solution Relaxation::Lift(const Pose& pose) const {
  const Skeleton& skeleton = *skeleton_;
  ForwardKinematicsData<double> fk;
  ComputeForwardKinematics(skeleton, pose, &fk);
  sdp::Solution solution;
  solution.factors.resize(problem_.num_blocks());
  Eigen::MatrixXd& y = solution.factors[kGramBlock];
  y = Eigen::MatrixXd::Zero(problem_.block_size(kGramBlock), 3);
  // Rows are world_R^T restricted to a row's direction: world I, root
  // world_R_root^T, hinge (R_v b)^T and (R_v e)^T.
  y.block<3, 3>(0, 0).setIdentity();
  y.block<3, 3>(3, 0) = fk.world_R_frame[0].transpose();
  std::vector<Eigen::Matrix3d> world_R(num_variables_,
                                       Eigen::Matrix3d::Identity());
  world_R[1] = fk.world_R_frame[0];
  for (const Hinge& h : hinges_) {
    world_R[h.variable] = fk.world_R_frame[h.frame];
    y.row(h.row_b) = (world_R[h.variable] * h.b).transpose();
    y.row(h.row_e) = (world_R[h.variable] * h.e).transpose();
  }
  if (slack_block_ >= 0) {
    Eigen::MatrixXd& slack = solution.factors[slack_block_];
    slack.resize(limited_hinges_.size(), 1);
    for (size_t l = 0; l < limited_hinges_.size(); ++l) {
      const Hinge& h = hinges_[limited_hinges_[l]];
      const DofInfo& info = skeleton.dof(h.dof);
      const double mid = 0.5 * (info.lower + info.upper);
      const double value = std::cos(pose.angles[h.dof] - mid) -
                           std::cos(0.5 * (info.upper - info.lower));
      slack(l, 0) = std::sqrt(std::max(0.0, value));
    }
  }
  for (size_t c = 0; c < cut_blocks_.size(); ++c) {
    const Eigen::Quaterniond q(world_R[cut_variables_[c]]);
    solution.factors[cut_blocks_[c]] =
        Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
  }
  return solution;
}

std::vector<RoundedPose> Relaxation::Round(
    const sdp::Solution& solution) const {
  return RoundSolution(*skeleton_, *this, solution);
}

Eigen::Vector3d Relaxation::OptimalRootTranslation(const Pose& pose) const {
  return ceres_ik::OptimalRootTranslation(*skeleton_, observations_, pose);
}

}  // namespace ceres_ik
