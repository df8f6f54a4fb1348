// The Python module ceres_ik._ceres_ik (docs/python.md): a thin pybind11
// layer over the library's public API with numpy arrays in and out.
//
//   Skeleton            <- Skeleton (+ the AsfSkeleton of an .asf, for AMC)
//   solve()             <- SdpIkProblem::Solve / LocalIkSolver
//   SdpIkProblem        <- SdpIkProblem (keeps its SDP warm start)
//   track()             <- SequenceSolver::Solve
//   load_bvh / load_amc / write_bvh / load_observations / ...  <- io/
//
// Conventions: lengths mm, angles rad, quaternions (w, x, y, z); joints and
// DOFs in the skeleton's order; an unobserved joint is a NaN row. Bad input
// raises ValueError (FileNotFoundError for a missing file); the library's
// numerical outcomes are result fields (status, message). Every solve runs
// without the GIL.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/io/asf_amc.h"
#include "ceres_ik/io/bvh.h"
#include "ceres_ik/io/limits_file.h"
#include "ceres_ik/io/observations_json.h"
#include "ceres_ik/io/sequence_output.h"
#include "ceres_ik/io/skeleton_file.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/io/urdf.h"
#include "ceres_ik/local_ik.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/pose_evaluation.h"
#include "ceres_ik/sdp_ik_problem.h"
#include "ceres_ik/sequence_solver.h"
#include "ceres_ik/synthetic.h"
#include "pybind11/functional.h"
#include "pybind11/numpy.h"
#include "pybind11/pybind11.h"
#include "pybind11/stl.h"
#include "python/src/options.h"
#include "sdp/solver.h"
#include "tools/ik_output.h"

namespace py = pybind11;

namespace ceres_ik {
namespace python {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Solves running without the GIL right now (for the test that the GIL is
// released: another Python thread can only see this > 0 if it is).
std::atomic<int> g_active_solves{0};

// Releases the GIL and counts the solve for as long as it lives.
class SolveScope {
 public:
  SolveScope() { ++g_active_solves; }
  ~SolveScope() { --g_active_solves; }

 private:
  py::gil_scoped_release release_;
};

// ---- Skeleton -------------------------------------------------------------

struct SkeletonHandle {
  std::shared_ptr<const Skeleton> skeleton;
  // Set when loaded from an .asf: what LoadAmc needs.
  std::shared_ptr<const AsfSkeleton> asf;
  std::vector<std::string> warnings;
  const Skeleton& get() const { return *skeleton; }
};

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void RequireFile(const std::string& path) {
  std::ifstream file(path);
  if (!file) {
    PyErr_SetString(PyExc_FileNotFoundError,
                    (path + ": cannot open the file").c_str());
    throw py::error_already_set();
  }
}

SkeletonHandle LoadSkeleton(const std::string& path, double bvh_mm_per_unit,
                            bool skip_unsupported_joints,
                            const std::string& limits_path) {
  RequireFile(path);
  SkeletonHandle handle;
  Skeleton skeleton;
  std::string error;
  if (EndsWith(path, ".asf")) {
    auto asf = std::make_shared<AsfSkeleton>();
    if (!LoadAsf(path, AsfImportOptions(), asf.get(), &error)) {
      throw py::value_error(error);
    }
    skeleton = asf->skeleton;
    handle.asf = asf;
  } else {
    SkeletonFileOptions options;
    options.bvh_mm_per_unit = bvh_mm_per_unit;
    options.skip_unsupported_urdf_joints = skip_unsupported_joints;
    if (!LoadSkeletonFile(path, options, &skeleton, &handle.warnings, &error)) {
      throw py::value_error(error);
    }
  }
  if (!limits_path.empty()) {
    RequireFile(limits_path);
    Skeleton limited;
    if (!ApplyLimitsFile(limits_path, skeleton, &limited, &error)) {
      throw py::value_error(error);
    }
    skeleton = limited;
    handle.asf.reset();  // Its copy of the skeleton has the old limits.
  }
  handle.skeleton = std::make_shared<const Skeleton>(skeleton);
  return handle;
}

Array Matrix(py::ssize_t rows, py::ssize_t cols) { return Array({rows, cols}); }

// ---- Poses ------------------------------------------------------------------

Eigen::Quaterniond QuaternionWxyz(const double* q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
}

void CheckShape(const Array& a, std::vector<py::ssize_t> shape,
                const char* name) {
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (size_t k = 0; ok && k < shape.size(); ++k) {
    ok = shape[k] < 0 || a.shape(k) == shape[k];
  }
  if (!ok) {
    std::string want = "(";
    for (size_t k = 0; k < shape.size(); ++k) {
      want += (k ? ", " : "") +
              (shape[k] < 0 ? std::string("T") : std::to_string(shape[k]));
    }
    want += shape.size() == 1 ? ",)" : ")";
    std::string got = "(";
    for (py::ssize_t k = 0; k < a.ndim(); ++k) {
      got += (k ? ", " : "") + std::to_string(a.shape(k));
    }
    got += a.ndim() == 1 ? ",)" : ")";
    throw py::value_error(std::string(name) + " must have shape " + want +
                          ", got " + got);
  }
}

// Poses from (T, 3), (T, 4) wxyz and (T, n) arrays.
std::vector<Pose> PosesFromArrays(const Skeleton& skeleton, const Array& t,
                                  const Array& q, const Array& angles) {
  const py::ssize_t n = skeleton.num_dofs();
  CheckShape(angles, {-1, n}, "angles_rad");
  const py::ssize_t frames = angles.shape(0);
  CheckShape(t, {frames, 3}, "root_translation_mm");
  CheckShape(q, {frames, 4}, "root_rotation_wxyz");
  std::vector<Pose> poses(frames);
  for (py::ssize_t f = 0; f < frames; ++f) {
    Pose& pose = poses[f];
    pose.world_t_root = Eigen::Vector3d(t.at(f, 0), t.at(f, 1), t.at(f, 2));
    pose.world_R_root = QuaternionWxyz(q.data(f, 0));
    pose.angles.assign(angles.data(f, 0), angles.data(f, 0) + n);
    if (!pose.IsValidFor(skeleton)) {
      throw py::value_error("pose " + std::to_string(f) +
                            ": not finite, or a zero quaternion");
    }
    pose.world_R_root.normalize();
  }
  return poses;
}

void PosesToArrays(const std::vector<Pose>& poses, int num_dofs, Array* t,
                   Array* q, Array* angles) {
  const py::ssize_t frames = poses.size();
  *t = Matrix(frames, 3);
  *q = Matrix(frames, 4);
  *angles = Matrix(frames, num_dofs);
  auto tt = t->mutable_unchecked<2>();
  auto qq = q->mutable_unchecked<2>();
  auto aa = angles->mutable_unchecked<2>();
  for (py::ssize_t f = 0; f < frames; ++f) {
    const Pose& p = poses[f];
    if (static_cast<int>(p.angles.size()) != num_dofs) {  // No pose.
      for (int k = 0; k < 3; ++k) tt(f, k) = kNaN;
      for (int k = 0; k < 4; ++k) qq(f, k) = kNaN;
      for (int i = 0; i < num_dofs; ++i) aa(f, i) = kNaN;
      continue;
    }
    for (int k = 0; k < 3; ++k) tt(f, k) = p.world_t_root[k];
    qq(f, 0) = p.world_R_root.w();
    qq(f, 1) = p.world_R_root.x();
    qq(f, 2) = p.world_R_root.y();
    qq(f, 3) = p.world_R_root.z();
    for (int i = 0; i < num_dofs; ++i) aa(f, i) = p.angles[i];
  }
}

// (T, J, 3) FK positions of poses (NaN rows for poses that are not valid,
// e.g. a failed frame).
Array JointPositionsArray(const Skeleton& skeleton,
                          const std::vector<Pose>& poses) {
  const py::ssize_t joints = skeleton.num_joints();
  Array out({static_cast<py::ssize_t>(poses.size()), joints,
             static_cast<py::ssize_t>(3)});
  auto o = out.mutable_unchecked<3>();
  for (size_t f = 0; f < poses.size(); ++f) {
    const bool valid = poses[f].IsValidFor(skeleton);
    std::vector<Eigen::Vector3d> x;
    if (valid) x = JointPositions(skeleton, poses[f]);
    for (py::ssize_t j = 0; j < joints; ++j) {
      for (int k = 0; k < 3; ++k) o(f, j, k) = valid ? x[j][k] : kNaN;
    }
  }
  return out;
}

// ---- Motion ----------------------------------------------------------------

// A recorded or fitted motion: one pose per frame.
struct Motion {
  std::vector<Pose> poses;
  std::vector<int> frame_numbers;  // The file's frame numbers (AMC), else 0..
  double frame_time_s = 1.0 / 30.0;
  int num_dofs = 0;
};

Motion MakeMotion(std::vector<Pose> poses, int num_dofs, double frame_time_s,
                  std::vector<int> frame_numbers) {
  Motion m;
  m.poses = std::move(poses);
  m.num_dofs = num_dofs;
  m.frame_time_s = frame_time_s;
  if (frame_numbers.empty()) {
    for (size_t f = 0; f < m.poses.size(); ++f) {
      frame_numbers.push_back(static_cast<int>(f));
    }
  }
  m.frame_numbers = std::move(frame_numbers);
  return m;
}

// ---- Observations -----------------------------------------------------------

// One frame: (J, 3) positions with NaN rows unobserved, optional (J,)
// weights (ignored on NaN rows).
Observations ObservationsFromRows(const Skeleton& skeleton, const double* rows,
                                  const double* weights,
                                  const std::string& where) {
  Observations observations;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    const double* p = rows + 3 * j;
    const int nans = std::isnan(p[0]) + std::isnan(p[1]) + std::isnan(p[2]);
    if (nans == 3) continue;
    if (nans != 0) {
      throw py::value_error(where + "joint " + std::to_string(j) + " ('" +
                            skeleton.joint(j).name +
                            "') has NaN and non-NaN coordinates (a NaN row "
                            "means unobserved)");
    }
    JointObservation o;
    o.joint = j;
    o.position = Eigen::Vector3d(p[0], p[1], p[2]);
    o.weight = weights == nullptr ? 1.0 : weights[j];
    observations.joints.push_back(o);
  }
  return observations;
}

// Frames from a (T, J, 3) array and weights None, (J,) or (T, J).
std::vector<Observations> FramesFromArrays(const Skeleton& skeleton,
                                           const py::object& positions_object,
                                           const py::object& weights_object) {
  const Array positions = Array::ensure(positions_object);
  if (!positions) throw py::value_error("positions must be a float array");
  const py::ssize_t joints = skeleton.num_joints();
  CheckShape(positions, {-1, joints, 3}, "frames");
  const py::ssize_t frames = positions.shape(0);
  Array weights;
  const bool has_weights = !weights_object.is_none();
  if (has_weights) {
    weights = Array::ensure(weights_object);
    if (!weights) throw py::value_error("weights must be a float array");
    if (weights.ndim() == 1) {
      CheckShape(weights, {joints}, "weights");
    } else {
      CheckShape(weights, {frames, joints}, "weights");
    }
  }
  std::vector<Observations> out(frames);
  for (py::ssize_t f = 0; f < frames; ++f) {
    const double* w = nullptr;
    if (has_weights) {
      w = weights.ndim() == 1 ? weights.data(0) : weights.data(f, 0);
    }
    out[f] = ObservationsFromRows(skeleton, positions.data(f, 0, 0), w,
                                  "frame " + std::to_string(f) + ": ");
  }
  return out;
}

Array ObservationsToArray(const Skeleton& skeleton,
                          const std::vector<Observations>& frames,
                          Array* weights) {
  const py::ssize_t joints = skeleton.num_joints();
  Array out({static_cast<py::ssize_t>(frames.size()), joints,
             static_cast<py::ssize_t>(3)});
  *weights = Matrix(frames.size(), joints);
  auto o = out.mutable_unchecked<3>();
  auto w = weights->mutable_unchecked<2>();
  for (size_t f = 0; f < frames.size(); ++f) {
    for (py::ssize_t j = 0; j < joints; ++j) {
      for (int k = 0; k < 3; ++k) o(f, j, k) = kNaN;
      w(f, j) = kNaN;
    }
    for (const JointObservation& obs : frames[f].joints) {
      for (int k = 0; k < 3; ++k) o(f, obs.joint, k) = obs.position[k];
      w(f, obs.joint) = obs.weight;
    }
  }
  return out;
}

// Joint indices of an observed set: "all", "end" or a list of names /
// indices.
std::vector<int> ObservedJoints(const Skeleton& skeleton,
                                const py::object& observe) {
  if (py::isinstance<py::str>(observe)) {
    ObservedSet set;
    const std::string text = observe.cast<std::string>();
    if (!ObservedSetFromString(text, &set)) {
      throw py::value_error(
          "observe must be 'all', 'end' or a list of "
          "joints (got '" +
          text + "')");
    }
    return SelectObservedJoints(skeleton, set);
  }
  std::vector<int> joints;
  for (py::handle item : observe) {
    int j = -1;
    if (py::isinstance<py::str>(item)) {
      j = skeleton.FindJoint(item.cast<std::string>());
      if (j < 0) {
        throw py::value_error("observe: unknown joint '" +
                              item.cast<std::string>() + "'");
      }
    } else {
      j = item.cast<int>();
      if (j < 0 || j >= skeleton.num_joints()) {
        throw py::value_error("observe: joint index " + std::to_string(j) +
                              " out of range");
      }
    }
    joints.push_back(j);
  }
  return joints;
}

// ---- Single-frame solves ----------------------------------------------------

// One solved frame: ik_tool's FrameResult plus the summary's text.
struct SolveResult {
  std::shared_ptr<const Skeleton> skeleton;
  std::string method;
  FrameResult frame;
  bool certified = false;
  double lower_bound_mm2 = kNaN;
  std::string message;
  // The summary, formatted on demand (FullReport costs ~5% of a fast
  // solve): one of the two is set.
  std::shared_ptr<const SdpIkProblem::Summary> sdp_summary;
  std::shared_ptr<const LocalIkSolver::Summary> local_summary;
  std::string BriefReport() const {
    return sdp_summary     ? sdp_summary->BriefReport()
           : local_summary ? local_summary->BriefReport()
                           : "";
  }
  std::string FullReport() const {
    return sdp_summary     ? sdp_summary->FullReport()
           : local_summary ? local_summary->FullReport()
                           : "";
  }
};

// The returned pose judged on its own, as ik_tool.cc does after every
// solve (pose_evaluation.h): cost, f, largest error, limit violation and,
// given SDP-IK's summary, the certificate. Left at FrameResult's defaults
// (and not certified) when there is no valid pose.
void FillEvaluation(const Skeleton& skeleton,
                    const SdpIkProblem::Summary* sdp_summary,
                    FrameResult* result) {
  PoseEvaluation evaluation;
  if (!EvaluatePose(skeleton, result->observations, result->pose, sdp_summary,
                    &evaluation, nullptr)) {
    return;
  }
  result->cost_mm = evaluation.cost_mm;
  result->objective_f_mm2 = evaluation.objective_f_mm2;
  result->max_error_mm = evaluation.max_error_mm;
  result->max_limit_violation_deg =
      evaluation.max_limit_violation_rad * 180.0 / M_PI;
  result->certified = evaluation.certified;
}

// ik_tool.cc's record of an SDP-IK frame, field for field (`ok`: Solve
// returned a pose).
void FillSdpResult(const Skeleton& skeleton,
                   const SdpIkProblem::Summary& summary, bool ok,
                   SolveResult* r) {
  FrameResult& result = r->frame;
  result.status = SdpIkProblem::StatusToString(summary.status);
  result.numbers = {
      Real("sdp_objective", summary.sdp_objective),
      Real("length_scale_mm", summary.length_scale_mm),
      Real("lower_bound_mm2", summary.lower_bound_mm2),
      Real("gap_mm2", summary.gap_mm2),
      Real("gap_tolerance_mm2", summary.gap_tolerance_mm2),
      Integer("sdp_early_stop_iterations", summary.sdp_early_stop_iterations)};
  result.flags = {{"sdp_converged", summary.sdp_summary.termination_type ==
                                        sdp::TerminationType::kConvergence}};
  result.timings_ms = {{"relaxation", summary.relaxation_ms},
                       {"sdp", summary.sdp_ms},
                       {"rounding", summary.rounding_ms},
                       {"refinement", summary.refinement_ms},
                       {"total", summary.total_ms}};
  if (ok) {
    FillEvaluation(skeleton, &summary, &result);
  } else {
    result.pose = Pose();
    result.cost_mm = summary.cost_mm;
    result.objective_f_mm2 = summary.objective_f_mm2;
  }
  r->certified = result.certified;
  r->lower_bound_mm2 = summary.lower_bound_mm2;
  r->message = summary.message;
  r->sdp_summary = std::make_shared<const SdpIkProblem::Summary>(summary);
}

// ik_tool.cc's LocalStatus.
const char* LocalStatus(const LocalIkSolver::Summary& summary) {
  if (!summary.IsSolutionUsable()) return "failure";
  switch (summary.termination_type) {
    case ceres::CONVERGENCE:
    case ceres::USER_SUCCESS:
      return "converged";
    case ceres::NO_CONVERGENCE:
      return "no_convergence";
    default:
      return "failure";
  }
}

Observations CheckedObservations(const Skeleton& skeleton,
                                 const py::object& positions_object,
                                 const py::object& weights_object) {
  const Array positions = Array::ensure(positions_object);
  if (!positions) throw py::value_error("positions must be a float array");
  CheckShape(positions, {skeleton.num_joints(), 3}, "positions");
  Array weights;
  const bool has_weights = !weights_object.is_none();
  if (has_weights) {
    weights = Array::ensure(weights_object);
    if (!weights) throw py::value_error("weights must be a float array");
    CheckShape(weights, {skeleton.num_joints()}, "weights");
  }
  Observations observations =
      ObservationsFromRows(skeleton, positions.data(0, 0),
                           has_weights ? weights.data(0) : nullptr, "");
  std::string error;
  if (!ValidateObservations(skeleton, observations, &error)) {
    throw py::value_error("invalid observations: " + error);
  }
  return observations;
}

SdpIkProblem::Options SdpOptions(const py::dict& kwargs) {
  SdpIkProblem::Options options;
  if (!kwargs.empty()) {
    ApplyOptions(
        *SdpIkOptionTable(&options), kwargs,
        [&options](std::string* e) { return options.IsValid(e); },
        "method 'sdp_ik'");
  }
  return options;
}

SolveResult SolveSdp(const SkeletonHandle& skeleton, SdpIkProblem* problem,
                     const Observations& observations) {
  SolveResult r;
  r.skeleton = skeleton.skeleton;
  r.method = "sdp_ik";
  r.frame.observations = observations;
  SdpIkProblem::Summary summary;
  bool ok = false;
  {
    SolveScope scope;
    ok = problem->Solve(observations, &r.frame.pose, &summary);
  }
  FillSdpResult(skeleton.get(), summary, ok, &r);
  return r;
}

SolveResult SolveLocal(const SkeletonHandle& skeleton,
                       const Observations& observations,
                       const py::dict& kwargs) {
  LocalIkSolver::Options options;
  if (!kwargs.empty()) {
    ApplyOptions(
        *LocalOptionTable(&options), kwargs,
        [&options](std::string* e) { return options.IsValid(e); },
        "method 'local'");
  }
  SolveResult r;
  r.skeleton = skeleton.skeleton;
  r.method = "local";
  r.frame.observations = observations;
  LocalIkSolver::Summary summary;
  const auto start = std::chrono::steady_clock::now();
  {
    SolveScope scope;
    LocalIkSolver::SolveFromRandomStarts(options, skeleton.get(), observations,
                                         &r.frame.pose, &summary);
  }
  FrameResult& result = r.frame;
  result.status = LocalStatus(summary);
  result.numbers = {Integer("num_starts", summary.num_starts),
                    Integer("num_exact_starts", summary.num_exact_starts),
                    Integer("best_start", summary.best_start)};
  result.flags = {{"hard_limits", summary.hard_limits}};
  result.timings_ms = {{"local", summary.time_ms},
                       {"total", std::chrono::duration<double, std::milli>(
                                     std::chrono::steady_clock::now() - start)
                                     .count()}};
  if (summary.IsSolutionUsable()) {
    FillEvaluation(skeleton.get(), nullptr, &result);
  } else {
    result.pose = Pose();
    result.cost_mm = summary.cost_mm;
    result.objective_f_mm2 = summary.objective_f_mm2;
  }
  r.message = summary.message;
  r.local_summary = std::make_shared<const LocalIkSolver::Summary>(summary);
  return r;
}

// solve()'s SdpIkProblem, kept per thread for the next call with the same
// skeleton and options: a fresh one rebuilds the relaxation's constraints
// and the SDP's compiled form on every call (~20% of a noise-free hand
// solve, measured in docs/python.md), as ik_bench's reused one does not. Its
// SDP warm start is reset before every solve, so a call's result does not
// depend on the calls before it (tested: equal to a fresh SdpIkProblem's,
// bit for bit).
struct CachedSdpIkProblem {
  std::shared_ptr<const Skeleton> skeleton;
  // repr() of the keyword options: no Python object may live in a
  // thread_local (destroyed at thread exit, without the GIL).
  std::string kwargs;
  std::unique_ptr<SdpIkProblem> problem;
};

SdpIkProblem* ThreadSdpIkProblem(const SkeletonHandle& skeleton,
                                 const py::kwargs& kwargs) {
  thread_local CachedSdpIkProblem cache;
  const std::string key =
      kwargs.empty() ? std::string() : std::string(py::repr(kwargs));
  if (cache.problem && cache.skeleton == skeleton.skeleton &&
      cache.kwargs == key) {
    cache.problem->ResetWarmStart();
    return cache.problem.get();
  }
  const SdpIkProblem::Options options = SdpOptions(kwargs);
  cache.problem.reset();
  cache.skeleton = skeleton.skeleton;
  cache.kwargs = key;
  cache.problem = std::make_unique<SdpIkProblem>(cache.skeleton.get(), options);
  return cache.problem.get();
}

SolveResult Solve(const SkeletonHandle& skeleton, const py::object& positions,
                  const py::object& weights, const std::string& method,
                  const py::kwargs& kwargs) {
  if (method != "sdp_ik" && method != "local") {
    throw py::value_error("method must be 'sdp_ik' or 'local' (got '" + method +
                          "')");
  }
  const Observations observations =
      CheckedObservations(skeleton.get(), positions, weights);
  if (method == "local") return SolveLocal(skeleton, observations, kwargs);
  return SolveSdp(skeleton, ThreadSdpIkProblem(skeleton, kwargs), observations);
}

// SdpIkProblem with its skeleton kept alive.
class PySdpIkProblem {
 public:
  PySdpIkProblem(const SkeletonHandle& skeleton, const py::kwargs& kwargs)
      : skeleton_(skeleton),
        problem_(std::make_unique<SdpIkProblem>(skeleton.skeleton.get(),
                                                SdpOptions(kwargs))) {}
  SolveResult Solve(const py::object& positions, const py::object& weights) {
    return SolveSdp(skeleton_, problem_.get(),
                    CheckedObservations(skeleton_.get(), positions, weights));
  }
  void ResetWarmStart() { problem_->ResetWarmStart(); }
  py::dict Options() {
    SdpIkProblem::Options copy = problem_->options();
    return SdpIkOptionTable(&copy)->ToDict();
  }

 private:
  SkeletonHandle skeleton_;
  std::unique_ptr<SdpIkProblem> problem_;
};

py::dict ToDict(const std::vector<std::pair<std::string, double>>& items) {
  py::dict d;
  for (const auto& i : items) d[py::str(i.first)] = i.second;
  return d;
}

// ik_output's numbers, integers as Python ints (as the JSON writes them).
py::dict ToDict(const std::vector<JsonNumber>& items) {
  py::dict d;
  for (const JsonNumber& i : items) {
    if (i.is_integer) {
      d[py::str(i.name)] = static_cast<long long>(i.value);
    } else {
      d[py::str(i.name)] = i.value;
    }
  }
  return d;
}

std::string ResultsJson(const SkeletonHandle& skeleton,
                        const std::vector<SolveResult>& results,
                        const py::object& frame_numbers) {
  if (results.empty()) throw py::value_error("results is empty");
  std::vector<int> numbers;
  if (!frame_numbers.is_none()) {
    numbers = frame_numbers.cast<std::vector<int>>();
    if (numbers.size() != results.size()) {
      throw py::value_error("frame_numbers must have one entry per result");
    }
  }
  std::vector<FrameResult> frames;
  for (size_t k = 0; k < results.size(); ++k) {
    const SolveResult& r = results[k];
    if (r.method != results[0].method) {
      throw py::value_error("results mix methods '" + results[0].method +
                            "' and '" + r.method + "'");
    }
    frames.push_back(r.frame);
    frames.back().frame = numbers.empty() ? static_cast<int>(k) : numbers[k];
  }
  return ResultsToJson(skeleton.get(), results[0].method, frames);
}

// The options of solve(method=...) or track() after `kwargs`, as a dict.
py::dict ResolvedOptions(const std::string& method, const py::kwargs& kwargs) {
  if (method == "sdp_ik") {
    SdpIkProblem::Options o = SdpOptions(kwargs);
    return SdpIkOptionTable(&o)->ToDict();
  }
  if (method == "local") {
    LocalIkSolver::Options o;
    ApplyOptions(
        *LocalOptionTable(&o), kwargs,
        [&o](std::string* e) { return o.IsValid(e); }, "method 'local'");
    return LocalOptionTable(&o)->ToDict();
  }
  if (method == "track") {
    SequenceSolver::Options o;
    ApplyOptions(
        *SequenceOptionTable(&o), kwargs,
        [&o](std::string* e) { return o.IsValid(e); }, "track()");
    return SequenceOptionTable(&o)->ToDict();
  }
  throw py::value_error("method must be 'sdp_ik', 'local' or 'track' (got '" +
                        method + "')");
}

// ---- Sequences
// ---------------------------------------------------------------

struct TrackResult {
  std::shared_ptr<const Skeleton> skeleton;
  std::vector<SequenceSolver::FrameReport> frames;
  std::vector<Observations> observations;
  SequenceSolver::Summary summary;
};

// A failed frame has no pose: empty angles, which read back as NaN.
std::vector<Pose> TrackPoses(const TrackResult& r) {
  std::vector<Pose> poses;
  for (const auto& f : r.frames) {
    poses.push_back(f.status == FrameStatus::kFailure ? Pose() : f.pose);
  }
  return poses;
}

std::vector<int> FrameNumbersOrDefault(const TrackResult& r,
                                       const py::object& frame_numbers) {
  std::vector<int> numbers;
  if (frame_numbers.is_none()) {
    for (const auto& f : r.frames) numbers.push_back(f.frame);
  } else {
    numbers = frame_numbers.cast<std::vector<int>>();
    if (numbers.size() != r.frames.size()) {
      throw py::value_error("frame_numbers must have one entry per frame");
    }
  }
  return numbers;
}

// tools/ik_sequence.cc's result file of a sequence (method "sequence").
std::string TrackJson(const TrackResult& r, const py::object& frame_numbers) {
  const std::vector<int> numbers = FrameNumbersOrDefault(r, frame_numbers);
  std::vector<FrameResult> results;
  for (const SequenceSolver::FrameReport& f : r.frames) {
    FrameResult out;
    out.frame = numbers[f.frame];
    out.pose = f.pose;
    out.observations = r.observations[f.frame];
    out.cost_mm = f.cost_mm;
    out.status = FrameStatusToString(f.status);
    out.certified = f.status == FrameStatus::kCertified;
    // tools/ik_sequence.cc: every frame but a failed one re-checked on its
    // own (no certificate: `certified` is the solver's status).
    PoseEvaluation evaluation;
    if (f.status != FrameStatus::kFailure &&
        EvaluatePose(*r.skeleton, r.observations[f.frame], f.pose, nullptr,
                     &evaluation, nullptr)) {
      out.objective_f_mm2 = evaluation.objective_f_mm2;
      out.max_error_mm = evaluation.max_error_mm;
      out.max_limit_violation_deg =
          evaluation.max_limit_violation_rad * 180.0 / M_PI;
    }
    out.numbers = {Real("tracking_cost_mm", f.tracking_cost_mm),
                   Real("gap_mm2", f.gap_mm2), Integer("chunk", f.chunk)};
    out.flags = {{"sdp_ik", f.method_used == SequenceMethod::kSdpIk},
                 {"reseeded", f.method == SequenceMethod::kReseeded}};
    out.timings_ms = {{"total", f.time_ms}};
    results.push_back(out);
  }
  return ResultsToJson(*r.skeleton, "sequence", results);
}

TrackResult Track(const SkeletonHandle& skeleton, const py::object& frames,
                  const py::object& weights, const py::object& progress,
                  const py::kwargs& kwargs) {
  SequenceSolver::Options options;
  if (!kwargs.empty()) {
    ApplyOptions(
        *SequenceOptionTable(&options), kwargs,
        [&options](std::string* e) { return options.IsValid(e); }, "track()");
  }
  TrackResult r;
  r.skeleton = skeleton.skeleton;
  r.observations = FramesFromArrays(skeleton.get(), frames, weights);
  if (r.observations.empty()) throw py::value_error("frames is empty");
  // The callback runs on the solver's threads: it takes the GIL, and an
  // exception it raises stops further calls and is re-raised at the end.
  std::unique_ptr<py::error_already_set> callback_error;
  SequenceSolver::ProgressCallback callback;
  if (!progress.is_none()) {
    callback = [&progress, &callback_error](const SequenceSolver::Progress& p) {
      py::gil_scoped_acquire gil;
      if (callback_error) return;
      try {
        progress(p.frames_done, p.num_frames, p.elapsed_s);
      } catch (py::error_already_set& e) {
        callback_error = std::make_unique<py::error_already_set>(std::move(e));
      }
    };
  }
  {
    SolveScope scope;
    SequenceSolver::Solve(options, skeleton.get(), r.observations, &r.frames,
                          &r.summary, callback);
  }
  if (callback_error) throw std::move(*callback_error);
  if (r.frames.empty()) throw py::value_error(r.summary.message);
  return r;
}

py::dict FrameReportDict(const SequenceSolver::FrameReport& f) {
  py::dict d;
  d["frame"] = f.frame;
  d["status"] = FrameStatusToString(f.status);
  d["method"] = SequenceMethodToString(f.method);
  d["method_used"] = SequenceMethodToString(f.method_used);
  d["cost_mm"] = f.cost_mm;
  d["tracking_cost_mm"] = f.tracking_cost_mm;
  d["reseed_threshold_mm"] = f.reseed_threshold_mm;
  d["gap_mm2"] = f.gap_mm2;
  d["chunk"] = f.chunk;
  d["time_ms"] = f.time_ms;
  d["message"] = f.message;
  return d;
}

py::dict SummaryDict(const SequenceSolver::Summary& s) {
  py::dict d;
  d["num_frames"] = s.num_frames;
  d["num_failed"] = s.num_failed;
  d["num_sdp_ik"] = s.num_sdp_ik;
  d["num_tracking"] = s.num_tracking;
  d["num_reseeded"] = s.num_reseeded;
  d["num_reseeds_improved"] = s.num_reseeds_improved;
  d["num_certified"] = s.num_certified;
  d["num_chunks"] = s.num_chunks;
  d["num_threads"] = s.num_threads;
  d["cost_mean_mm"] = s.cost_mean_mm;
  d["cost_median_mm"] = s.cost_median_mm;
  d["cost_p90_mm"] = s.cost_p90_mm;
  d["cost_p99_mm"] = s.cost_p99_mm;
  d["cost_max_mm"] = s.cost_max_mm;
  d["exact_fit_tolerance_mm"] = s.exact_fit_tolerance_mm;
  d["num_exact"] = s.num_exact;
  d["fraction_exact"] = s.fraction_exact;
  d["frame_time_median_ms"] = s.frame_time_median_ms;
  d["frame_time_max_ms"] = s.frame_time_max_ms;
  d["tracking_time_median_ms"] = s.tracking_time_median_ms;
  d["tracking_frames_per_second"] = s.tracking_frames_per_second;
  d["total_time_s"] = s.total_time_s;
  d["frames_per_second"] = s.frames_per_second;
  d["message"] = s.message;
  return d;
}

py::dict ClampReportDict(const LimitClampReport& r) {
  py::dict d;
  d["num_values"] = r.num_values;
  d["num_outside"] = r.num_outside;
  d["num_wrapped"] = r.num_wrapped;
  d["num_clamped"] = r.num_clamped;
  d["max_violation_rad"] = r.max_violation_rad;
  d["outside_per_dof"] = r.outside_per_dof;
  return d;
}

// The C++ side of python/bench/binding_overhead.py, in the same process as
// the Python calls it is compared with: ik_bench's pattern (one SdpIkProblem
// without warm start, observations already in C++), wall-timed around
// Solve only.
class CppSolveBench {
 public:
  explicit CppSolveBench(const SkeletonHandle& skeleton)
      : skeleton_(skeleton), problem_(skeleton.skeleton.get(), Options()) {}
  double SolveMs(const py::object& positions) {
    const Observations observations =
        CheckedObservations(skeleton_.get(), positions, py::none());
    Pose pose;
    SdpIkProblem::Summary summary;
    SolveScope scope;
    const auto start = std::chrono::steady_clock::now();
    problem_.Solve(observations, &pose, &summary);
    return std::chrono::duration<double, std::milli>(
               std::chrono::steady_clock::now() - start)
        .count();
  }

 private:
  static SdpIkProblem::Options Options() {
    SdpIkProblem::Options options;
    options.warm_start = false;
    return options;
  }
  SkeletonHandle skeleton_;
  SdpIkProblem problem_;
};

// Wall seconds of SequenceSolver::Solve alone on `frames` (converted
// before the clock starts).
double CppTrackSeconds(const SkeletonHandle& skeleton, const py::object& frames,
                       const py::kwargs& kwargs) {
  SequenceSolver::Options options;
  ApplyOptions(
      *SequenceOptionTable(&options), kwargs,
      [&options](std::string* e) { return options.IsValid(e); }, "track()");
  const std::vector<Observations> observations =
      FramesFromArrays(skeleton.get(), frames, py::none());
  std::vector<SequenceSolver::FrameReport> reports;
  SequenceSolver::Summary summary;
  SolveScope scope;
  const auto start = std::chrono::steady_clock::now();
  SequenceSolver::Solve(options, skeleton.get(), observations, &reports,
                        &summary);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace

void DefineModule(py::module_& m) {
  m.doc() =
      "Globally optimal inverse kinematics of tree skeletons (SDP-IK) on "
      "Ceres; docs/python.md. Lengths mm, angles rad, quaternions (w, x, y, "
      "z).";

  py::class_<SkeletonHandle>(m, "Skeleton",
                             "An immutable kinematic skeleton "
                             "(ceres_ik/skeleton.h).")
      .def_property_readonly(
          "name", [](const SkeletonHandle& s) { return s.get().name(); })
      .def_property_readonly(
          "num_joints",
          [](const SkeletonHandle& s) { return s.get().num_joints(); })
      .def_property_readonly(
          "num_dofs",
          [](const SkeletonHandle& s) { return s.get().num_dofs(); })
      .def_property_readonly("joint_names",
                             [](const SkeletonHandle& s) {
                               std::vector<std::string> names;
                               for (const JointSpec& j : s.get().joints()) {
                                 names.push_back(j.name);
                               }
                               return names;
                             })
      .def_property_readonly("dof_names",
                             [](const SkeletonHandle& s) {
                               std::vector<std::string> names;
                               for (int i = 0; i < s.get().num_dofs(); ++i) {
                                 names.push_back(s.get().DofName(i));
                               }
                               return names;
                             })
      .def_property_readonly(
          "dof_limits_rad",
          [](const SkeletonHandle& s) {
            Array out = Matrix(s.get().num_dofs(), 2);
            auto o = out.mutable_unchecked<2>();
            for (int i = 0; i < s.get().num_dofs(); ++i) {
              o(i, 0) = s.get().dof(i).lower;
              o(i, 1) = s.get().dof(i).upper;
            }
            return out;
          },
          "(n_dofs, 2) array of [lower, upper] per DOF (rad).")
      .def_property_readonly(
          "dof_joints",
          [](const SkeletonHandle& s) {
            std::vector<int> joints;
            for (int i = 0; i < s.get().num_dofs(); ++i) {
              joints.push_back(s.get().dof(i).joint);
            }
            return joints;
          },
          "The joint index of each DOF.")
      .def_property_readonly(
          "parents",
          [](const SkeletonHandle& s) {
            std::vector<int> parents;
            for (int j = 0; j < s.get().num_joints(); ++j) {
              parents.push_back(s.get().parent(j));
            }
            return parents;
          },
          "Parent joint index of each joint (-1 for the root).")
      .def_property_readonly("end_effectors",
                             [](const SkeletonHandle& s) {
                               std::vector<int> ends;
                               for (int j = 0; j < s.get().num_joints(); ++j) {
                                 if (s.get().IsEndEffector(j))
                                   ends.push_back(j);
                               }
                               return ends;
                             })
      .def_property_readonly(
          "warnings", [](const SkeletonHandle& s) { return s.warnings; },
          "Import warnings (skipped URDF joints).")
      .def("joint_index",
           [](const SkeletonHandle& s, const std::string& name) {
             const int j = s.get().FindJoint(name);
             if (j < 0) throw py::value_error("unknown joint '" + name + "'");
             return j;
           })
      .def(
          "forward_kinematics",
          [](const SkeletonHandle& s, const py::object& t_object,
             const py::object& q_object, const py::object& a_object) {
            const Array t = Array::ensure(t_object);
            const Array q = Array::ensure(q_object);
            const Array a = Array::ensure(a_object);
            if (!t || !q || !a)
              throw py::value_error("arrays of floats expected");
            if (a.ndim() == 1) {
              CheckShape(t, {3}, "root_translation_mm");
              CheckShape(q, {4}, "root_rotation_wxyz");
              CheckShape(a, {s.get().num_dofs()}, "angles_rad");
              Array t2 = Matrix(1, 3), q2 = Matrix(1, 4),
                    a2 = Matrix(1, s.get().num_dofs());
              std::copy(t.data(), t.data() + 3, t2.mutable_data());
              std::copy(q.data(), q.data() + 4, q2.mutable_data());
              std::copy(a.data(), a.data() + a.size(), a2.mutable_data());
              Array out = JointPositionsArray(
                  s.get(), PosesFromArrays(s.get(), t2, q2, a2));
              return Array(out.reshape({s.get().num_joints(), 3}));
            }
            return JointPositionsArray(s.get(),
                                       PosesFromArrays(s.get(), t, q, a));
          },
          py::arg("root_translation_mm"), py::arg("root_rotation_wxyz"),
          py::arg("angles_rad"),
          "Joint positions (J, 3) in mm of one pose, or (T, J, 3) of T "
          "poses given as (T, 3), (T, 4), (T, n_dofs) arrays.")
      .def(
          "to_json",
          [](const SkeletonHandle& s) { return SkeletonToJson(s.get()); },
          "The skeleton in the project's JSON format "
          "(docs/skeleton_format.md).")
      .def("__repr__", [](const SkeletonHandle& s) {
        return "<ceres_ik.Skeleton '" + s.get().name() +
               "': " + std::to_string(s.get().num_joints()) + " joints, " +
               std::to_string(s.get().num_dofs()) + " DOF>";
      });

  m.def("load_skeleton", &LoadSkeleton, py::arg("path"),
        py::arg("bvh_mm_per_unit") = 1.0,
        py::arg("skip_unsupported_joints") = false, py::arg("limits") = "",
        "Skeleton from .json, .bvh, .asf or .urdf (by extension); `limits` "
        "an optional limits file (docs/formats.md).");
  m.def("have_urdf_support", &HaveUrdfSupport);

  py::class_<Motion>(m, "Motion", "One pose per frame (a recorded motion).")
      .def(py::init([](const SkeletonHandle& s, const py::object& t,
                       const py::object& q, const py::object& a,
                       double frame_time_s) {
             const std::vector<Pose> poses = PosesFromArrays(
                 s.get(), Array::ensure(t), Array::ensure(q), Array::ensure(a));
             return MakeMotion(poses, s.get().num_dofs(), frame_time_s, {});
           }),
           py::arg("skeleton"), py::arg("root_translation_mm"),
           py::arg("root_rotation_wxyz"), py::arg("angles_rad"),
           py::arg("frame_time_s") = 1.0 / 30.0)
      .def_property_readonly("num_frames",
                             [](const Motion& m) { return m.poses.size(); })
      .def_readonly("frame_time_s", &Motion::frame_time_s)
      .def_readonly("frame_numbers", &Motion::frame_numbers)
      .def_property_readonly("angles_rad",
                             [](const Motion& m) {
                               Array t, q, a;
                               PosesToArrays(m.poses, m.num_dofs, &t, &q, &a);
                               return a;
                             })
      .def_property_readonly("root_translation_mm",
                             [](const Motion& m) {
                               Array t, q, a;
                               PosesToArrays(m.poses, m.num_dofs, &t, &q, &a);
                               return t;
                             })
      .def_property_readonly("root_rotation_wxyz", [](const Motion& m) {
        Array t, q, a;
        PosesToArrays(m.poses, m.num_dofs, &t, &q, &a);
        return q;
      });

  m.def(
      "load_bvh",
      [](const std::string& path, double mm_per_unit,
         const std::string& limits) {
        RequireFile(path);
        BvhImportOptions options;
        options.mm_per_unit = mm_per_unit;
        options.limits_path = limits;
        Skeleton skeleton;
        BvhMotion motion;
        std::string error;
        if (!LoadBvh(path, options, &skeleton, &motion, &error)) {
          throw py::value_error(error);
        }
        SkeletonHandle handle;
        handle.skeleton = std::make_shared<const Skeleton>(skeleton);
        const double frame_time =
            motion.frame_time_s > 0.0 ? motion.frame_time_s : 1.0 / 30.0;
        return py::make_tuple(
            handle,
            MakeMotion(motion.poses, skeleton.num_dofs(), frame_time, {}));
      },
      py::arg("path"), py::arg("mm_per_unit") = 1.0, py::arg("limits") = "",
      "(Skeleton, Motion) of a BVH file (docs/formats.md).");
  m.def(
      "load_amc",
      [](const std::string& path, const SkeletonHandle& skeleton) {
        if (!skeleton.asf) {
          throw py::value_error(
              "load_amc needs the skeleton loaded from its .asf file (without "
              "a limits file)");
        }
        RequireFile(path);
        AmcMotion motion;
        std::string error;
        if (!LoadAmc(path, *skeleton.asf, &motion, &error)) {
          throw py::value_error(error);
        }
        // CMU's capture rate.
        return MakeMotion(motion.poses, skeleton.get().num_dofs(), 1.0 / 120.0,
                          motion.frame_numbers);
      },
      py::arg("path"), py::arg("skeleton"),
      "Motion of an AMC file for the skeleton of load_skeleton('S.asf').");
  m.def(
      "clamp_to_limits",
      [](const SkeletonHandle& s, const Motion& motion) {
        Motion out = motion;
        LimitClampReport report;
        ClampPosesToLimits(s.get(), &out.poses, &report);
        return py::make_tuple(out, ClampReportDict(report));
      },
      py::arg("skeleton"), py::arg("motion"),
      "(Motion, report): every angle moved into its limits (by 2 pi where "
      "that fits, else to the nearer limit; limits_file.h).");
  m.def(
      "format_bvh",
      [](const SkeletonHandle& s, const Motion& motion, double mm_per_unit) {
        BvhExportOptions options;
        options.mm_per_unit = mm_per_unit;
        std::string text, error;
        if (!FormatBvh(s.get(), motion.poses, motion.frame_time_s, options,
                       &text, &error)) {
          throw py::value_error(error);
        }
        return text;
      },
      py::arg("skeleton"), py::arg("motion"), py::arg("mm_per_unit") = 1.0);
  m.def(
      "write_bvh",
      [](const std::string& path, const SkeletonHandle& s, const Motion& motion,
         double mm_per_unit) {
        BvhExportOptions options;
        options.mm_per_unit = mm_per_unit;
        std::string error;
        if (!WriteBvh(s.get(), motion.poses, motion.frame_time_s, options, path,
                      &error)) {
          throw py::value_error(error);
        }
      },
      py::arg("path"), py::arg("skeleton"), py::arg("motion"),
      py::arg("mm_per_unit") = 1.0,
      "Writes the motion as BVH (docs/formats.md, export).");
  m.def(
      "motion_observations",
      [](const SkeletonHandle& s, const Motion& motion,
         const py::object& observe, double noise_mm, uint64_t seed) {
        if (!(noise_mm >= 0.0) || !std::isfinite(noise_mm)) {
          throw py::value_error("noise_mm must be finite and >= 0");
        }
        const std::vector<Observations> frames = ObservationsFromMotion(
            s.get(), motion.poses, ObservedJoints(s.get(), observe), noise_mm,
            seed);
        Array weights;
        return ObservationsToArray(s.get(), frames, &weights);
      },
      py::arg("skeleton"), py::arg("motion"), py::arg("observe") = "all",
      py::arg("noise_mm") = 0.0, py::arg("seed") = 0,
      "(T, J, 3) observations of a motion's FK positions (NaN rows "
      "unobserved), as ik_tool --motion: ObservationsFromMotion.");
  m.def(
      "synthetic_observations",
      [](const SkeletonHandle& s, uint64_t seed, const py::object& observe,
         double noise_mm) {
        Random random(seed);
        const Pose truth = RandomPose(s.get(), RandomPoseOptions(), &random);
        const Observations observations = SyntheticObservations(
            s.get(), truth, ObservedJoints(s.get(), observe), noise_mm,
            &random);
        Array weights;
        Array positions =
            ObservationsToArray(s.get(), {observations}, &weights);
        return py::make_tuple(
            Array(positions.reshape({s.get().num_joints(), 3})),
            MakeMotion({truth}, s.get().num_dofs(), 1.0 / 30.0, {}));
      },
      py::arg("skeleton"), py::arg("seed"), py::arg("observe") = "all",
      py::arg("noise_mm") = 0.0,
      "(positions (J, 3), truth Motion of one frame): the pose and "
      "observations of ik_tool --synthetic_seed=SEED --observe --noise_mm.");
  m.def(
      "smooth_random_motion",
      [](const SkeletonHandle& s, int num_keys, int frames_per_key,
         uint64_t seed) {
        if (num_keys < 2 || frames_per_key < 1) {
          throw py::value_error("num_keys must be >= 2, frames_per_key >= 1");
        }
        Random random(seed);
        return MakeMotion(SmoothRandomMotion(s.get(), RandomPoseOptions(),
                                             num_keys, frames_per_key, &random),
                          s.get().num_dofs(), 1.0 / 30.0, {});
      },
      py::arg("skeleton"), py::arg("num_keys"), py::arg("frames_per_key"),
      py::arg("seed"),
      "SmoothRandomMotion (synthetic.h) with Random(seed): ik_bench "
      "--tracking_frames uses seed = 7919 * --seed + 17, 21 keys.");
  m.def(
      "load_observations",
      [](const std::string& path, const SkeletonHandle& s) {
        RequireFile(path);
        std::vector<ObservationFrame> frames;
        std::string error;
        if (!LoadObservationsJson(path, s.get(), &frames, &error)) {
          throw py::value_error(error);
        }
        std::vector<Observations> observations;
        std::vector<int> numbers;
        for (const ObservationFrame& f : frames) {
          observations.push_back(f.observations);
          numbers.push_back(f.frame);
        }
        Array weights;
        Array positions = ObservationsToArray(s.get(), observations, &weights);
        return py::make_tuple(positions, weights, numbers);
      },
      py::arg("path"), py::arg("skeleton"),
      "(positions (T, J, 3), weights (T, J), frame_numbers) of an "
      "observation file; NaN where a joint is not observed.");
  m.def(
      "save_observations",
      [](const std::string& path, const SkeletonHandle& s,
         const py::object& positions, const py::object& weights,
         const py::object& frame_numbers) {
        const std::vector<Observations> observations =
            FramesFromArrays(s.get(), positions, weights);
        std::vector<ObservationFrame> frames(observations.size());
        std::vector<int> numbers;
        if (!frame_numbers.is_none()) {
          numbers = frame_numbers.cast<std::vector<int>>();
          if (numbers.size() != frames.size()) {
            throw py::value_error(
                "frame_numbers must have one entry per frame");
          }
        }
        for (size_t f = 0; f < frames.size(); ++f) {
          frames[f].frame = numbers.empty() ? static_cast<int>(f) : numbers[f];
          frames[f].observations = observations[f];
        }
        std::string error;
        if (!SaveObservationsJson(s.get(), frames, path, &error)) {
          throw py::value_error(error);
        }
      },
      py::arg("path"), py::arg("skeleton"), py::arg("positions"),
      py::arg("weights") = py::none(), py::arg("frame_numbers") = py::none(),
      "Writes (T, J, 3) positions (NaN rows unobserved) as an observation "
      "file (docs/observations_format.md).");

  py::class_<SolveResult>(m, "SolveResult", "One solved frame.")
      .def_readonly("method", &SolveResult::method)
      .def_property_readonly(
          "angles_rad",
          [](const SolveResult& r) {
            Array t, q, a;
            PosesToArrays({r.frame.pose}, r.skeleton->num_dofs(), &t, &q, &a);
            return Array(a.reshape({r.skeleton->num_dofs()}));
          })
      .def_property_readonly(
          "root_translation_mm",
          [](const SolveResult& r) {
            Array t, q, a;
            PosesToArrays({r.frame.pose}, r.skeleton->num_dofs(), &t, &q, &a);
            return Array(t.reshape({3}));
          })
      .def_property_readonly(
          "root_rotation_wxyz",
          [](const SolveResult& r) {
            Array t, q, a;
            PosesToArrays({r.frame.pose}, r.skeleton->num_dofs(), &t, &q, &a);
            return Array(q.reshape({4}));
          })
      .def_property_readonly(
          "joint_positions_mm",
          [](const SolveResult& r) {
            Array x = JointPositionsArray(*r.skeleton, {r.frame.pose});
            return Array(x.reshape({r.skeleton->num_joints(), 3}));
          },
          "FK positions (J, 3) of the solved pose (NaN if none).")
      .def_property_readonly(
          "cost_mm", [](const SolveResult& r) { return r.frame.cost_mm; })
      .def_property_readonly(
          "objective_f_mm2",
          [](const SolveResult& r) { return r.frame.objective_f_mm2; })
      .def_property_readonly(
          "max_error_mm",
          [](const SolveResult& r) { return r.frame.max_error_mm; },
          "Largest ||x_j - y_j|| over the observed joints (mm; -1 without "
          "a pose), as ik_tool's output.")
      .def_property_readonly(
          "max_limit_violation_deg",
          [](const SolveResult& r) { return r.frame.max_limit_violation_deg; },
          "Largest joint-limit violation of the pose (deg), as ik_tool's "
          "output.")
      .def_readonly("lower_bound_mm2", &SolveResult::lower_bound_mm2,
                    "SDP-IK's certified lower bound d on min f (mm^2); NaN for "
                    "the local solver.")
      .def_readonly("certified", &SolveResult::certified,
                    "Whether SDP-IK's lower bound certifies the returned pose "
                    "(EvaluatePose, as ik_tool's output); False for local.")
      .def_property_readonly(
          "status", [](const SolveResult& r) { return r.frame.status; },
          "As ik_tool's output: certified_global_optimum, not_certified, "
          "failure (sdp_ik); converged, no_convergence, failure (local).")
      .def_readonly("message", &SolveResult::message)
      .def_property_readonly(
          "timings_ms",
          [](const SolveResult& r) { return ToDict(r.frame.timings_ms); })
      .def_property_readonly(
          "details",
          [](const SolveResult& r) {
            py::dict d = ToDict(r.frame.numbers);
            for (const auto& f : r.frame.flags) d[py::str(f.first)] = f.second;
            return d;
          },
          "The method's other numbers of ik_tool's output (gap_mm2, "
          "num_starts, ...).")
      .def_property_readonly("brief_report", &SolveResult::BriefReport)
      .def_property_readonly("full_report", &SolveResult::FullReport)
      .def(
          "to_json",
          [](const SolveResult& r) {
            return ResultsToJson(*r.skeleton, r.method, {r.frame});
          },
          "ik_tool's result file (docs/ik_tool.md) of this frame.")
      .def("__repr__", [](const SolveResult& r) {
        return "<ceres_ik.SolveResult " + r.frame.status + ": " +
               r.BriefReport() + ">";
      });

  m.def("solve", &Solve, py::arg("skeleton"), py::arg("positions"),
        py::arg("weights") = py::none(), py::arg("method") = "sdp_ik",
        "Fits one frame: positions (J, 3) in joint order, NaN rows "
        "unobserved; weights (J,) or None. method 'sdp_ik' (SdpIkProblem, "
        "options SdpIkProblem::Options by name) or 'local' "
        "(LocalIkSolver::SolveFromRandomStarts; its `method` is "
        "`local_method`). Runs without the GIL.");

  py::class_<PySdpIkProblem>(
      m, "SdpIkProblem",
      "SdpIkProblem for several frames: keeps the SDP's warm start from "
      "frame to frame as ik_tool does (one instance per thread).")
      .def(py::init<const SkeletonHandle&, const py::kwargs&>(),
           py::arg("skeleton"))
      .def("solve", &PySdpIkProblem::Solve, py::arg("positions"),
           py::arg("weights") = py::none())
      .def("reset_warm_start", &PySdpIkProblem::ResetWarmStart)
      .def_property_readonly("options", &PySdpIkProblem::Options);

  m.def("results_to_json", &ResultsJson, py::arg("skeleton"),
        py::arg("results"), py::arg("frame_numbers") = py::none(),
        "ik_tool's result file of several SolveResults (a 'frames' array).");

  py::class_<TrackResult>(m, "TrackResult", "A solved sequence.")
      .def_property_readonly(
          "angles_rad",
          [](const TrackResult& r) {
            Array t, q, a;
            PosesToArrays(TrackPoses(r), r.skeleton->num_dofs(), &t, &q, &a);
            return a;
          })
      .def_property_readonly(
          "root_translation_mm",
          [](const TrackResult& r) {
            Array t, q, a;
            PosesToArrays(TrackPoses(r), r.skeleton->num_dofs(), &t, &q, &a);
            return t;
          })
      .def_property_readonly(
          "root_rotation_wxyz",
          [](const TrackResult& r) {
            Array t, q, a;
            PosesToArrays(TrackPoses(r), r.skeleton->num_dofs(), &t, &q, &a);
            return q;
          })
      .def_property_readonly("joint_positions_mm",
                             [](const TrackResult& r) {
                               return JointPositionsArray(*r.skeleton,
                                                          TrackPoses(r));
                             })
      .def_property_readonly("cost_mm",
                             [](const TrackResult& r) {
                               std::vector<double> c;
                               for (const auto& f : r.frames) {
                                 c.push_back(f.cost_mm);
                               }
                               return py::array(py::cast(c));
                             })
      .def_property_readonly("status",
                             [](const TrackResult& r) {
                               std::vector<std::string> s;
                               for (const auto& f : r.frames) {
                                 s.push_back(FrameStatusToString(f.status));
                               }
                               return s;
                             })
      .def_property_readonly(
          "reports",
          [](const TrackResult& r) {
            py::list list;
            for (const auto& f : r.frames) {
              list.append(FrameReportDict(f));
            }
            return list;
          },
          "One dict per frame (SequenceSolver::FrameReport).")
      .def_property_readonly(
          "summary",
          [](const TrackResult& r) { return SummaryDict(r.summary); })
      .def_property_readonly(
          "brief_report",
          [](const TrackResult& r) { return r.summary.BriefReport(); })
      .def_property_readonly(
          "full_report",
          [](const TrackResult& r) { return r.summary.FullReport(); })
      .def(
          "to_motion",
          [](const TrackResult& r, double frame_time_s) {
            return MakeMotion(TrackPoses(r), r.skeleton->num_dofs(),
                              frame_time_s, {});
          },
          py::arg("frame_time_s") = 1.0 / 30.0)
      .def("to_json", &TrackJson, py::arg("frame_numbers") = py::none(),
           "ik_tool's sequence result file (method 'sequence').")
      .def(
          "to_csv",
          [](const TrackResult& r, const py::object& frame_numbers) {
            SequenceOutputOptions options;
            options.frame_numbers = FrameNumbersOrDefault(r, frame_numbers);
            return SequenceToCsv(*r.skeleton, r.frames, options);
          },
          py::arg("frame_numbers") = py::none(),
          "ik_tool --output_csv's per-frame CSV.");

  m.def("track", &Track, py::arg("skeleton"), py::arg("frames"),
        py::arg("weights") = py::none(), py::arg("progress") = py::none(),
        "Solves a (T, J, 3) sequence (NaN rows unobserved) with "
        "SequenceSolver; options SequenceSolver::Options by name (local={...}, "
        "sdp={...}). progress(frames_done, num_frames, elapsed_s) is called "
        "after each frame. Runs without the GIL.");

  m.def("options", &ResolvedOptions, py::arg("method") = "sdp_ik",
        "The options of solve(method=...) or of 'track' with the keyword "
        "overrides applied, as a dict of the keyword names (the library's "
        "defaults without overrides); raises ValueError as solve() does.");
  py::class_<CppSolveBench>(m, "_CppSolveBench",
                            "For python/bench/binding_overhead.py.")
      .def(py::init<const SkeletonHandle&>())
      .def("solve_ms", &CppSolveBench::SolveMs);
  m.def("_cpp_track_seconds", &CppTrackSeconds,
        "For python/bench/binding_overhead.py.");
  m.def(
      "_active_solves", []() { return g_active_solves.load(); },
      "Solves running without the GIL (for tests).");
}

}  // namespace python
}  // namespace ceres_ik

PYBIND11_MODULE(_ceres_ik, m) { ceres_ik::python::DefineModule(m); }
