#include "ceres_ik/moment_relaxation.h"

#include <cmath>

#include "Eigen/SVD"
#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/internal/enum_names.h"
#include "ceres_ik/internal/relaxation_geometry.h"
#include "ceres_ik/rounding.h"
#include "ceres_ik/tie_break.h"
#include "sdp/presolve.h"

namespace ceres_ik {
namespace {

using internal::AddScaled;
using internal::LinearForm;
using internal::Merged;
using internal::Monomial;
using internal::QuadraticForm;

// A limit interval this close to a full circle gets no chord: the disk is
// then already conv of the arc (to round-off), as in relaxation.cc.
constexpr double kFullCircleTolerance = 1e-9;
// Coefficients below this are round-off of products of unit axes.
constexpr double kCoefficientRoundOff = 1e-14;

LinearForm Variable(int v) { return {{v, 1.0}}; }
const LinearForm kOne = {{0, 1.0}};

// sum_m forms[i + 3 m] * vector[m]: row i of a rotation times a vector.
LinearForm RowTimes(const std::array<LinearForm, 9>& r, int i,
                    const Eigen::Vector3d& vector) {
  LinearForm out;
  for (int m = 0; m < 3; ++m) AddScaled(r[i + 3 * m], vector[m], &out);
  return Merged(out);
}

// One row of the SDP before the dependent ones are removed.
struct Row {
  QuadraticForm polynomial;  // p(x) = 0, or p(x) >= 0 for an inequality.
  bool inequality = false;
  std::pair<int, int> slack = {-1, -1};  // Hinges of a LIM / LIMX row.
  double slack_bound = 0.0;              // Largest value of its slack.
  int family = 0;
};

}  // namespace

constexpr internal::EnumName<LimitProducts> kLimitProductsNames[] = {
    {LimitProducts::kNone, "none"},
    {LimitProducts::kAncestors, "ancestors"},
    {LimitProducts::kAll, "all"},
};

const char* LimitProductsToString(LimitProducts products) {
  return internal::EnumToString(kLimitProductsNames, products);
}

bool LimitProductsFromString(const std::string& text, LimitProducts* products) {
  return internal::EnumFromString(kLimitProductsNames, text, products);
}

bool MomentRelaxationOptions::IsValid(std::string* error) const {
  if (!(length_scale_mm >= 0.0) || !std::isfinite(length_scale_mm)) {
    *error = "length_scale_mm must be finite and >= 0 (0 = automatic)";
    return false;
  }
  if (!(axis_alignment_tolerance >= 0.0) ||
      !std::isfinite(axis_alignment_tolerance)) {
    *error = "axis_alignment_tolerance must be finite and >= 0";
    return false;
  }
  if (!(dependency_tolerance > 0.0 && dependency_tolerance < 1.0)) {
    *error = "dependency_tolerance must be in (0, 1)";
    return false;
  }
  return true;
}

int MomentRelaxation::num_fixed_dofs() const {
  int n = 0;
  for (bool f : fixed_dof_) n += f ? 1 : 0;
  return n;
}

bool MomentRelaxation::Build(const Skeleton& skeleton,
                             const Observations& observations,
                             const MomentRelaxationOptions& options,
                             MomentRelaxation* relaxation, std::string* error) {
  if (!options.IsValid(error)) return false;
  if (!ValidateObservations(skeleton, observations, error)) return false;
  MomentRelaxation out;
  out.skeleton_ = &skeleton;
  out.observations_ = observations;
  out.length_scale_mm_ = options.length_scale_mm > 0.0
                             ? options.length_scale_mm
                             : std::max(1.0, internal::SkeletonReach(skeleton));
  const TieBreak tie_break = FixUnobservableDofs(
      skeleton, observations, options.axis_alignment_tolerance);
  out.fixed_dof_ = tie_break.fixed;
  out.fixed_value_ = tie_break.value;

  // ---- Variables: x = [1; vec(R_root); u, w, c, s per free hinge]. -------
  const int num_frames = skeleton.num_frames();
  out.variable_of_frame_.assign(num_frames, 0);
  out.constant_of_frame_.assign(num_frames, Eigen::Matrix3d::Identity());
  out.rotation_.resize(1);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      out.rotation_[0][i + 3 * k] = Variable(1 + i + 3 * k);
    }
  }
  int size = 10;
  for (int f = 1; f < num_frames; ++f) {
    const OneDofFrame& frame = skeleton.frame(f);
    const int p = frame.parent;
    const Eigen::Matrix3d b_matrix =
        out.constant_of_frame_[p] * frame.parent_R_rest;
    if (frame.dof < 0 || out.fixed_dof_[frame.dof]) {
      out.variable_of_frame_[f] = out.variable_of_frame_[p];
      out.constant_of_frame_[f] = b_matrix;
      if (frame.dof >= 0) {
        const double m = out.fixed_value_[frame.dof];
        out.constant_of_frame_[f] *=
            AxisRotation<double>(frame.axis, std::cos(m), std::sin(m));
      }
      continue;
    }
    Hinge hinge;
    hinge.dof = frame.dof;
    hinge.frame = f;
    hinge.parent_variable = out.variable_of_frame_[p];
    hinge.b_matrix = b_matrix;
    hinge.a = frame.axis;
    hinge.b = internal::UnitOrthogonal(frame.axis);
    hinge.e = hinge.a.cross(hinge.b);
    hinge.first = size;
    size += 8;
    // R_h = n a^T + u b^T + w e^T with n = R_p B a.
    const std::array<LinearForm, 9>& parent =
        out.rotation_[hinge.parent_variable];
    const Eigen::Vector3d ba = b_matrix * hinge.a;
    RotationForms r;
    for (int i = 0; i < 3; ++i) {
      const LinearForm n = RowTimes(parent, i, ba);
      for (int k = 0; k < 3; ++k) {
        LinearForm entry;
        AddScaled(n, hinge.a[k], &entry);
        entry.push_back({hinge.first + i, hinge.b[k]});
        entry.push_back({hinge.first + 3 + i, hinge.e[k]});
        r[i + 3 * k] = Merged(entry);
      }
    }
    out.hinges_.push_back(hinge);
    out.rotation_.push_back(r);
    out.variable_of_frame_[f] = static_cast<int>(out.hinges_.size());
  }
  const int num_hinges = static_cast<int>(out.hinges_.size());

  // ---- Constraint families. ----------------------------------------------
  enum Family { kO1, kO2, kH, kU, kK1, kK2, kK3, kLim, kLimX, kNumFamilies };
  static const char* const kFamilyNames[kNumFamilies] = {
      "O1", "O2", "H", "U", "K1", "K2", "K3", "LIM", "LIMX"};
  std::vector<Row> rows;
  auto add_equality = [&](QuadraticForm p, int family) {
    p.Compress(kCoefficientRoundOff);
    // An identity that holds for every x (e.g. a product of a constant
    // rotation's entries) is no constraint.
    bool only_constant = true;
    for (const Monomial& m : p.monomials()) {
      if (m.a != 0 || m.b != 0) only_constant = false;
    }
    if (only_constant) return;
    Row row;
    row.polynomial = std::move(p);
    row.family = family;
    rows.push_back(std::move(row));
  };
  // Orthonormality and handedness of every rotation variable.
  for (const RotationForms& r : out.rotation_) {
    auto entry = [&](int i, int k) -> const LinearForm& {
      return r[i + 3 * k];
    };
    for (int k = 0; k < 3; ++k) {
      for (int l = k; l < 3; ++l) {
        QuadraticForm p;
        for (int i = 0; i < 3; ++i) p.AddProduct(entry(i, k), entry(i, l));
        p.AddConstant(k == l ? -1.0 : 0.0);
        add_equality(std::move(p), kO1);
      }
    }
    if (options.row_orthonormality) {
      for (int i = 0; i < 3; ++i) {
        for (int j = i; j < 3; ++j) {
          QuadraticForm p;
          for (int k = 0; k < 3; ++k) p.AddProduct(entry(i, k), entry(j, k));
          p.AddConstant(i == j ? -1.0 : 0.0);
          add_equality(std::move(p), kO2);
        }
      }
    }
    if (options.handedness) {
      // col_k x col_l = col_m for (k, l, m) cyclic; component i of the
      // cross product is c_k[j] c_l[n] - c_k[n] c_l[j], (i, j, n) cyclic.
      const int cyclic[3][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}};
      for (const auto& klm : cyclic) {
        for (const auto& ijn : cyclic) {
          QuadraticForm p;
          p.AddProduct(entry(ijn[1], klm[0]), entry(ijn[2], klm[1]));
          p.AddProduct(entry(ijn[2], klm[0]), entry(ijn[1], klm[1]), -1.0);
          p.AddLinear(entry(ijn[0], klm[2]), -1.0);
          add_equality(std::move(p), kH);
        }
      }
    }
  }
  // Hinges: U, K1, K2, K3.
  for (int h = 0; h < num_hinges; ++h) {
    const Hinge& hinge = out.hinges_[h];
    const RotationForms& rp = out.rotation_[hinge.parent_variable];
    const RotationForms& rc = out.rotation_[h + 1];
    {
      QuadraticForm p;
      p.AddProduct(Variable(hinge.c()), Variable(hinge.c()));
      p.AddProduct(Variable(hinge.s()), Variable(hinge.s()));
      p.AddConstant(-1.0);
      add_equality(std::move(p), kU);
    }
    // M = B K(c, s) = M0 + c Mc + s Ms, entries as linear forms in (1, c, s).
    const Eigen::Matrix3d aa = hinge.a * hinge.a.transpose();
    Eigen::Matrix3d hat;
    hat << 0, -hinge.a.z(), hinge.a.y(), hinge.a.z(), 0, -hinge.a.x(),
        -hinge.a.y(), hinge.a.x(), 0;
    const Eigen::Matrix3d m0 = hinge.b_matrix * aa;
    const Eigen::Matrix3d mc =
        hinge.b_matrix * (Eigen::Matrix3d::Identity() - aa);
    const Eigen::Matrix3d ms = hinge.b_matrix * hat;
    auto m = [&](int k, int l) {
      return Merged(
          {{0, m0(k, l)}, {hinge.c(), mc(k, l)}, {hinge.s(), ms(k, l)}});
    };
    for (int i = 0; i < 3; ++i) {
      for (int l = 0; l < 3; ++l) {
        // K1: R_c(i, l) - sum_k R_p(i, k) M(k, l) = 0.
        QuadraticForm p;
        p.AddLinear(rc[i + 3 * l]);
        for (int k = 0; k < 3; ++k) p.AddProduct(rp[i + 3 * k], m(k, l), -1.0);
        add_equality(std::move(p), kK1);
      }
    }
    if (options.relative_rotation) {
      for (int k = 0; k < 3; ++k) {
        for (int l = 0; l < 3; ++l) {
          // K2: sum_i R_p(i, k) R_c(i, l) - M(k, l) = 0.
          QuadraticForm p;
          for (int i = 0; i < 3; ++i)
            p.AddProduct(rp[i + 3 * k], rc[i + 3 * l]);
          p.AddLinear(m(k, l), -1.0);
          add_equality(std::move(p), kK2);
        }
      }
    }
    if (options.parent_from_child) {
      for (int i = 0; i < 3; ++i) {
        for (int k = 0; k < 3; ++k) {
          // K3: R_p(i, k) - sum_l R_c(i, l) M(k, l) = 0.
          QuadraticForm p;
          p.AddLinear(rp[i + 3 * k]);
          for (int l = 0; l < 3; ++l)
            p.AddProduct(rc[i + 3 * l], m(k, l), -1.0);
          add_equality(std::move(p), kK3);
        }
      }
    }
  }
  // Limits: LIM chords l_h = cos(m) c + sin(m) s - cos(w / 2) >= 0, and the
  // LIMX products l_i l_j >= 0.
  std::vector<int> limited;
  std::vector<LinearForm> chord(num_hinges);
  for (int h = 0; h < num_hinges; ++h) {
    const Hinge& hinge = out.hinges_[h];
    const DofInfo& info = skeleton.dof(hinge.dof);
    const double width = info.upper - info.lower;
    if (width >= 2.0 * M_PI - kFullCircleTolerance) continue;
    const double mid = 0.5 * (info.lower + info.upper);
    chord[h] = {{0, -std::cos(0.5 * width)},
                {hinge.c(), std::cos(mid)},
                {hinge.s(), std::sin(mid)}};
    limited.push_back(h);
    Row row;
    row.polynomial.AddLinear(chord[h]);
    row.inequality = true;
    row.slack = {h, -1};
    // |cos(m) c + sin(m) s| <= 1 on the relaxation (its (c, s) lie in the
    // unit disk).
    row.slack_bound = 1.0 - std::cos(0.5 * width);
    row.family = kLim;
    rows.push_back(std::move(row));
  }
  auto is_ancestor = [&](int h, int g) {  // Hinge h above hinge g.
    int v = out.hinges_[g].parent_variable;
    while (v > 0) {
      if (v == h + 1) return true;
      v = out.hinges_[v - 1].parent_variable;
    }
    return false;
  };
  if (options.limit_products != LimitProducts::kNone) {
    for (size_t i = 0; i < limited.size(); ++i) {
      for (size_t j = i + 1; j < limited.size(); ++j) {
        const int g = limited[i], h = limited[j];
        if (options.limit_products == LimitProducts::kAncestors &&
            !is_ancestor(g, h) && !is_ancestor(h, g)) {
          continue;
        }
        Row row;
        row.polynomial.AddProduct(chord[g], chord[h]);
        row.inequality = true;
        row.slack = {g, h};
        // ||l||_X <= 1 + |cos(w / 2)| (triangle inequality in the X
        // semi-norm), so l_g l_h <= the product of the two.
        row.slack_bound = (1.0 + std::fabs(chord[g][0].coefficient)) *
                          (1.0 + std::fabs(chord[h][0].coefficient));
        row.family = kLimX;
        rows.push_back(std::move(row));
      }
    }
  }

  // ---- Assemble the SDP, then remove the dependent equalities. ----------
  sdp::Problem full;
  full.AddPsdBlock(size);  // kMomentBlock
  full.SetFixedDiagonal(kMomentBlock, 0, 1.0);
  int num_slacks = 0;
  double slack_trace_bound = 0.0;
  for (const Row& row : rows) {
    if (row.inequality) {
      ++num_slacks;
      slack_trace_bound += row.slack_bound;
    }
  }
  const int slack_block =
      num_slacks > 0 ? full.AddDiagonalBlock(num_slacks) : -1;
  full.SetTraceBound(kMomentBlock, 4.0 + 3.0 * num_hinges);
  if (slack_block >= 0) {
    full.SetTraceBound(slack_block, std::max(slack_trace_bound, 1e-12));
  }
  int slack = 0;
  for (Row& row : rows) {
    row.polynomial.Compress(kCoefficientRoundOff);
    double rhs = 0.0;
    for (const Monomial& mono : row.polynomial.monomials()) {
      if (mono.a == 0 && mono.b == 0) rhs -= mono.coefficient;
    }
    const int i = full.AddConstraint(rhs);
    for (const Monomial& mono : row.polynomial.monomials()) {
      if (mono.a == 0 && mono.b == 0) continue;
      full.AddConstraintEntry(
          i, kMomentBlock, mono.a, mono.b,
          mono.a == mono.b ? mono.coefficient : 0.5 * mono.coefficient);
    }
    if (row.inequality) {
      full.AddConstraintEntry(i, slack_block, slack, slack, -1.0);
      out.slack_rows_.push_back(row.slack);
      ++slack;
    }
  }
  const sdp::DependentConstraints dependent =
      sdp::FindDependentConstraints(full, options.dependency_tolerance);
  if (dependent.max_inconsistency > 1e-9) {
    *error = "moment relaxation: inconsistent constraints (internal error)";
    return false;
  }
  out.problem_ = sdp::WithoutConstraints(full, dependent.dependent);
  out.slack_block_ = slack_block;
  out.family_rows_.resize(kNumFamilies);
  for (int f = 0; f < kNumFamilies; ++f)
    out.family_rows_[f].name = kFamilyNames[f];
  for (size_t r = 0; r < rows.size(); ++r) {
    ++out.family_rows_[rows[r].family].built;
    if (!dependent.dependent[r]) ++out.family_rows_[rows[r].family].kept;
  }

  // ---- Objective: joint positions relative to the root. -----------------
  const double inverse_scale = 1.0 / out.length_scale_mm_;
  for (const JointObservation& o : observations.joints) {
    std::array<LinearForm, 3> position;
    for (int k : skeleton.position_chain(o.joint)) {
      const int p = skeleton.frame(k).parent;
      const Eigen::Vector3d offset =
          out.constant_of_frame_[p] * skeleton.frame(k).offset * inverse_scale;
      const RotationForms& r = out.rotation_[out.variable_of_frame_[p]];
      for (int i = 0; i < 3; ++i)
        AddScaled(RowTimes(r, i, offset), 1.0, &position[i]);
    }
    for (int i = 0; i < 3; ++i) position[i] = Merged(position[i]);
    out.observed_forms_.push_back(position);
  }
  out.SetObjective();
  *relaxation = std::move(out);
  return true;
}

void MomentRelaxation::SetObjective() {
  // f / L^2 = sum_j w_j ||(y_j - ybar) - (D_j - Dbar) x||^2 (lengths / L),
  // ybar and Dbar the weighted means: the root translation eliminated.
  const int n = size();
  const double inverse_scale = 1.0 / length_scale_mm_;
  const double total_weight = observations_.total_weight();
  Eigen::Vector3d y_mean = Eigen::Vector3d::Zero();
  std::array<Eigen::VectorXd, 3> d_mean;
  for (int i = 0; i < 3; ++i) d_mean[i] = Eigen::VectorXd::Zero(n);
  for (size_t j = 0; j < observations_.joints.size(); ++j) {
    const JointObservation& o = observations_.joints[j];
    y_mean += o.weight / total_weight * o.position * inverse_scale;
    for (int i = 0; i < 3; ++i) {
      for (const internal::Term& t : observed_forms_[j][i]) {
        d_mean[i][t.variable] += o.weight / total_weight * t.coefficient;
      }
    }
  }
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(n, n);
  for (size_t j = 0; j < observations_.joints.size(); ++j) {
    const JointObservation& o = observations_.joints[j];
    for (int i = 0; i < 3; ++i) {
      Eigen::VectorXd z = -d_mean[i];
      for (const internal::Term& t : observed_forms_[j][i]) {
        z[t.variable] += t.coefficient;
      }
      z = -z;
      z[0] += o.position[i] * inverse_scale - y_mean[i];
      q.selfadjointView<Eigen::Upper>().rankUpdate(z, o.weight);
    }
  }
  problem_.ClearObjective();
  for (int c = 0; c < n; ++c) {
    for (int r = 0; r <= c; ++r) {
      if (q(r, c) != 0.0)
        problem_.AddObjectiveEntry(kMomentBlock, r, c, q(r, c));
    }
  }
}

bool MomentRelaxation::UpdateObservations(const Observations& observations) {
  if (skeleton_ == nullptr ||
      !SameObservedJoints(observations, observations_)) {
    return false;
  }
  std::string error;
  if (!ValidateObservations(*skeleton_, observations, &error)) return false;
  // The tie-break depends on the observed joints only (not their positions)
  // up to the axis test, which uses no observed position: unchanged.
  observations_ = observations;
  SetObjective();
  return true;
}

Eigen::VectorXd MomentRelaxation::MomentVector(const Pose& pose) const {
  ForwardKinematicsData<double> fk;
  ComputeForwardKinematics(*skeleton_, pose, &fk);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(size());
  x[0] = 1.0;
  const Eigen::Matrix3d& root = fk.world_R_frame[0];
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) x[1 + i + 3 * k] = root(i, k);
  }
  for (const Hinge& h : hinges_) {
    const Eigen::Matrix3d& r = fk.world_R_frame[h.frame];
    x.segment<3>(h.first) = r * h.b;
    x.segment<3>(h.first + 3) = r * h.e;
    x[h.c()] = std::cos(pose.angles[h.dof]);
    x[h.s()] = std::sin(pose.angles[h.dof]);
  }
  return x;
}

sdp::Solution MomentRelaxation::Lift(const Pose& pose) const {
  const Eigen::VectorXd x = MomentVector(pose);
  sdp::Solution solution;
  solution.factors.resize(problem_.num_blocks());
  solution.factors[kMomentBlock] = x;
  if (slack_block_ >= 0) {
    auto chord = [&](int h) {
      const DofInfo& info = skeleton_->dof(hinges_[h].dof);
      const double mid = 0.5 * (info.lower + info.upper);
      return std::cos(mid) * x[hinges_[h].c()] +
             std::sin(mid) * x[hinges_[h].s()] -
             std::cos(0.5 * (info.upper - info.lower));
    };
    Eigen::MatrixXd& slack = solution.factors[slack_block_];
    slack.resize(slack_rows_.size(), 1);
    for (size_t l = 0; l < slack_rows_.size(); ++l) {
      const auto [g, h] = slack_rows_[l];
      const double value = h < 0 ? chord(g) : chord(g) * chord(h);
      slack(l, 0) = std::sqrt(std::max(0.0, value));
    }
  }
  return solution;
}

Pose MomentRelaxation::PoseFromMoments(const Eigen::VectorXd& first) const {
  Eigen::Matrix3d root;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) root(i, k) = first[1 + i + 3 * k];
  }
  Pose pose = Pose::Zero(*skeleton_);
  pose.world_R_root = Eigen::Quaterniond(ProjectToSO3(root));
  for (int d = 0; d < skeleton_->num_dofs(); ++d) {
    if (fixed_dof_[d]) pose.angles[d] = fixed_value_[d];
  }
  for (const Hinge& h : hinges_) {
    pose.angles[h.dof] = std::atan2(first[h.s()], first[h.c()]);
  }
  WrapPoseIntoLimits(*skeleton_, &pose);
  pose.world_t_root = OptimalRootTranslation(pose);
  return pose;
}

Pose MomentRelaxation::FirstMomentPose(const sdp::Solution& solution) const {
  // X_0j = <Y_0, Y_j> / X_00 (X_00 = 1 on the manifold).
  const Eigen::MatrixXd& y = solution.factors[kMomentBlock];
  const double x00 = y.row(0).squaredNorm();
  return PoseFromMoments(y * y.row(0).transpose() / x00);
}

bool MomentRelaxation::EigenvectorPose(const sdp::Solution& solution,
                                       Pose* pose) const {
  const Eigen::MatrixXd& y = solution.factors[kMomentBlock];
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(y, Eigen::ComputeThinU);
  const Eigen::VectorXd u = svd.matrixU().col(0);
  if (!(std::fabs(u[0]) > 1e-12)) return false;
  *pose = PoseFromMoments(u / u[0]);
  return true;
}

std::vector<RoundedPose> MomentRelaxation::Round(
    const sdp::Solution& solution) const {
  std::vector<RoundedPose> out;
  RoundedPose first;
  first.method = RoundingMethod::kFirstMoments;
  first.pose = FirstMomentPose(solution);
  out.push_back(first);
  RoundedPose leading;
  leading.method = RoundingMethod::kEigenvector;
  if (EigenvectorPose(solution, &leading.pose)) out.push_back(leading);
  return out;
}

Eigen::Vector3d MomentRelaxation::OptimalRootTranslation(
    const Pose& pose) const {
  return ceres_ik::OptimalRootTranslation(*skeleton_, observations_, pose);
}

}  // namespace ceres_ik
