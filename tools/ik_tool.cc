// ik_tool: fits a skeleton to observed 3D joint positions.
//
//   ik_tool --flagfile=data/hand.flags
//   ik_tool --skeleton=data/hand.json --observations=obs.json --output=fit.json
//   ik_tool --skeleton=data/hand.json --synthetic_seed=3 --observe=end \
//           --noise_mm=5 --method=local --num_starts=20
//
// Prints a summary on stdout; exits non-zero with a one-line reason on bad
// input. Flags and the output file are documented in docs/ik_tool.md.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "ceres_ik/internal/stopwatch.h"
#include "ceres_ik/io/observations_json.h"
#include "ceres_ik/io/skeleton_file.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/local_ik.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/pose_evaluation.h"
#include "ceres_ik/sdp_ik_problem.h"
#include "ceres_ik/synthetic.h"
#include "gflags/gflags.h"
#include "glog/logging.h"
#include "sdp/sdpa_io.h"
#include "tools/cli_flags.h"
#include "tools/ik_output.h"
#include "tools/ik_run_summary.h"
#include "tools/ik_sequence.h"
#include "tools/pose_file.h"
#include "tools/sdp_ik_flags.h"
#include "tools/svg.h"

DECLARE_bool(helpshort);
DECLARE_double(bvh_mm_per_unit);
// Outputs of the sequence mode (tools/ik_sequence.cc), checked up front too.
DECLARE_string(output_csv);
DECLARE_string(output_bvh);
DECLARE_string(calibrated_skeleton);

DEFINE_string(skeleton, "",
              "Skeleton file: .json (docs/skeleton_format.md), .urdf, .bvh or "
              ".asf (docs/formats.md).");
DEFINE_bool(skip_unsupported_joints, false,
            "URDF: fix prismatic/mimic/... joints at 0 with a warning instead "
            "of rejecting the file.");
DEFINE_string(observations, "",
              "Observation file (JSON). Without it, --synthetic_seed makes a "
              "random pose and observes it.");
DEFINE_int64(synthetic_seed, -1,
             "Seed of a synthetic pose drawn uniformly within the limits "
             "(>= 0; used when --observations is empty).");
DEFINE_double(noise_mm, 0.0,
              "Synthetic noise r_max (mm): each observation moves by r*d, d "
              "uniform on the sphere, r uniform in [0, r_max] (paper 5.3).");
DEFINE_string(observe, "all",
              "Synthetic observed set: all (every joint) or end (root and "
              "end-effectors).");
DEFINE_string(method, "sdp_ik",
              "Solver: sdp_ik (SDP relaxation + rounding + Ceres refinement, "
              "with a certificate) or local (Ceres from random starts).");
DEFINE_string(export_sdpa, "",
              "sdp_ik: write the SDP that is solved (first frame) to this "
              "SDPA sparse file (.dat-s); csdp FILE reaches the same optimum.");
DEFINE_string(local_method, "lm",
              "Ceres minimiser of the local solver: lm, dogleg, "
              "steepest_descent, ncg, lbfgs, bfgs.");
DEFINE_int32(num_starts, 20,
             "Random starts of the local solver (>= 1; --method=local).");
DEFINE_int64(seed, 0, "Seed of the random starts.");
DEFINE_string(limits, "constraint",
              "Joint limits: constraint (every angle bounded to its "
              "interval; answers satisfy the limits exactly) or penalty (the "
              "paper's eq. (16) baseline for --method=local and tracking: "
              "answers may violate the limits, so their costs are not "
              "valid poses'). SDP-IK always bounds the angles.");
DEFINE_double(lambda, 100.0,
              "--limits=penalty: the penalty weight of eq. (16), "
              "mm^2/rad^2 (>= 0).");
DEFINE_int32(max_iterations, 200, "Ceres iterations per start (> 0).");
DEFINE_double(exact_mm, 0.01,
              "A fit whose largest per-joint error is <= this counts as "
              "exact (mm): every target, not the RMS cost (15).");
DEFINE_string(output, "", "Write the result as JSON to this file.");
DEFINE_bool(full_report, false, "Print the full report of every frame.");
DEFINE_string(evaluate_pose, "",
              "Judge the pose(s) of this ik_tool result file (root and dofs; "
              "one per frame) against the observations and limits instead "
              "of solving: f, cost, per-joint errors, limit violation, and "
              "with --method=sdp_ik whether SDP-IK's lower bound certifies "
              "it (status 'evaluated').");
DEFINE_bool(quiet, false,
            "No per-frame lines: only the header, the summary and errors.");
DEFINE_string(svg, "",
              "Draw the first frame's fit to this SVG file (paper Fig. 6: "
              "observed red, fitted blue, front/side/top views).");

namespace ceres_ik {
namespace {

using internal::MillisecondsSince;

// Prints "ik_tool: <reason>" and returns the exit code for bad input.
int Fail(const std::string& reason) {
  std::cerr << "ik_tool: " << reason << std::endl;
  return 1;
}

const char* LocalStatus(const LocalIkSolver::Summary& summary) {
  if (!summary.IsSolutionUsable()) return "failure";
  switch (summary.termination_type) {
    case ceres::CONVERGENCE:
      return "converged";
    case ceres::NO_CONVERGENCE:
      return "no_convergence";
    case ceres::USER_SUCCESS:
      return "converged";
    default:
      return "failure";
  }
}

// The flags that name input files, resolved to the installed data folder
// when the repository's data/ is not there (cli_flags.h).
void ResolveDataFlags() {
  for (std::string* path : {&FLAGS_skeleton, &FLAGS_observations}) {
    if (!path->empty()) *path = ResolveDataPath(*path);
  }
}

// The flags read by the single-frame solvers, checked with their CLI names.
bool CheckSolverFlags(std::string* error) {
  if (FLAGS_limits != "constraint" && FLAGS_limits != "penalty") {
    *error = "--limits must be constraint or penalty (got '" + FLAGS_limits +
             "'; a limits file is --limits_file)";
    return false;
  }
  if (!(FLAGS_lambda >= 0.0) || !std::isfinite(FLAGS_lambda)) {
    *error = "--lambda must be finite and >= 0";
    return false;
  }
  if (!(FLAGS_exact_mm >= 0.0)) {
    *error = "--exact_mm must be >= 0";
    return false;
  }
  if (FLAGS_max_iterations <= 0) {
    *error = "--max_iterations must be > 0";
    return false;
  }
  if (FLAGS_num_starts < 1) {
    *error = "--num_starts must be >= 1";
    return false;
  }
  return true;
}

int Run() {
  const auto start = std::chrono::steady_clock::now();
  ResolveDataFlags();
  {
    std::string flag_error;
    if (!ValidateSequenceFlags(&flag_error)) return Fail(flag_error);
    if (!CheckSolverFlags(&flag_error)) return Fail(flag_error);
    if (!CheckFlagsApply(&flag_error)) return Fail(flag_error);
    // Every output path before any solve: a missing directory used to fail
    // only after the solve, with no reason.
    const std::pair<const char*, const std::string*> outputs[] = {
        {"--output", &FLAGS_output},
        {"--svg", &FLAGS_svg},
        {"--export_sdpa", &FLAGS_export_sdpa},
        {"--output_csv", &FLAGS_output_csv},
        {"--output_bvh", &FLAGS_output_bvh},
        {"--calibrated_skeleton", &FLAGS_calibrated_skeleton}};
    for (const auto& [flag, path] : outputs) {
      if (!path->empty() && !CheckOutputPath(flag, *path, &flag_error)) {
        return Fail(flag_error);
      }
    }
  }
  // --motion, --sequence, --calibrate_bones: tools/ik_sequence.cc.
  if (SequenceModeRequested()) return RunSequenceMode();
  if (FLAGS_skeleton.empty()) return Fail("--skeleton is required");
  Skeleton skeleton;
  std::string error;
  SkeletonFileOptions skeleton_options;
  skeleton_options.skip_unsupported_urdf_joints = FLAGS_skip_unsupported_joints;
  skeleton_options.bvh_mm_per_unit = FLAGS_bvh_mm_per_unit;
  std::vector<std::string> warnings;
  if (!LoadSkeletonFile(FLAGS_skeleton, skeleton_options, &skeleton, &warnings,
                        &error)) {
    return Fail(CliMessage(error));
  }
  for (const std::string& w : warnings) {
    std::fprintf(stderr, "ik_tool: warning: %s\n", w.c_str());
  }

  if (!std::isfinite(FLAGS_noise_mm) || FLAGS_noise_mm < 0.0) {
    return Fail("--noise_mm must be finite and >= 0");
  }
  if (FLAGS_method != "local" && FLAGS_method != "sdp_ik") {
    return Fail("--method must be 'sdp_ik' or 'local' (got '" + FLAGS_method +
                "')");
  }
  const bool local = FLAGS_method == "local";
  SdpIkProblem::Options sdp_options;
  if (!gflags::GetCommandLineFlagInfoOrDie("seed").is_default) {
    sdp_options.seed = static_cast<uint64_t>(FLAGS_seed);
  }
  if (!ApplySdpIkFlags(&sdp_options, &error)) {
    return Fail("bad flag value: " + error);
  }
  SdpIkProblem sdp_ik(&skeleton, sdp_options);
  LocalIkSolver::Options options;
  if (!LocalMethodFromString(FLAGS_local_method, &options.method)) {
    return Fail("--local_method: unknown minimiser '" + FLAGS_local_method +
                "' (lm, dogleg, steepest_descent, ncg, lbfgs, bfgs)");
  }
  options.hard_limits = FLAGS_limits == "constraint";
  if (options.hard_limits &&
      options.method != LocalMethod::kLevenbergMarquardt &&
      options.method != LocalMethod::kDogleg) {
    return Fail("--local_method=" + FLAGS_local_method +
                " cannot bound the angles (Ceres' line search takes no "
                "bounds): use lm or dogleg, or --limits=penalty for the "
                "paper's eq. (16) baseline");
  }
  options.limit_weight = FLAGS_lambda;
  options.num_starts = FLAGS_num_starts;
  options.seed = static_cast<uint64_t>(FLAGS_seed);
  options.max_iterations = FLAGS_max_iterations;
  options.exact_fit_tolerance_mm = FLAGS_exact_mm;
  if (!options.IsValid(&error)) {
    return Fail("bad flag value: " + CliMessage(error));
  }

  std::vector<ObservationFrame> frames;
  std::string source;
  if (!FLAGS_observations.empty()) {
    std::vector<ObservationFrame> file_frames;
    if (!LoadObservationsJson(FLAGS_observations, skeleton, &file_frames,
                              &error)) {
      return Fail(error);
    }
    std::vector<int> selected;
    if (!SelectFramesByFlag(static_cast<int>(file_frames.size()), &selected,
                            &error)) {
      return Fail(error);
    }
    for (int f : selected) frames.push_back(file_frames[f]);
    source = "file " + FLAGS_observations;
  } else if (FLAGS_synthetic_seed >= 0) {
    ObservedSet set;
    if (!ObservedSetFromString(FLAGS_observe, &set)) {
      return Fail("--observe must be 'all' or 'end' (got '" + FLAGS_observe +
                  "')");
    }
    Random random(static_cast<uint64_t>(FLAGS_synthetic_seed));
    const Pose truth = RandomPose(skeleton, RandomPoseOptions(), &random);
    ObservationFrame frame;
    frame.observations = SyntheticObservations(
        skeleton, truth, SelectObservedJoints(skeleton, set), FLAGS_noise_mm,
        &random);
    frames.push_back(frame);
    char text[160];
    std::snprintf(text, sizeof(text),
                  "synthetic pose (seed %lld, observe=%s, noise r_max %g mm)",
                  static_cast<long long>(FLAGS_synthetic_seed),
                  FLAGS_observe.c_str(), FLAGS_noise_mm);
    source = text;
  } else {
    return Fail("give --observations=FILE or --synthetic_seed=N");
  }
  // --evaluate_pose: one given pose per frame to be judged.
  std::vector<Pose> given_poses;
  if (!FLAGS_evaluate_pose.empty()) {
    if (!LoadPosesFromResultFile(ResolveDataPath(FLAGS_evaluate_pose), skeleton,
                                 &given_poses, &error)) {
      return Fail(error);
    }
    if (given_poses.size() != frames.size()) {
      return Fail("--evaluate_pose=" + FLAGS_evaluate_pose + " has " +
                  std::to_string(given_poses.size()) + " pose(s) for " +
                  std::to_string(frames.size()) + " frame(s)");
    }
  }
  const bool evaluate = !given_poses.empty();
  const double setup_ms = MillisecondsSince(start);

  std::printf(
      "ik_tool: skeleton '%s': %d joints, %d DOF + 6 root DOF (%d "
      "one-DOF frames)\n",
      skeleton.name().c_str(), skeleton.num_joints(), skeleton.num_dofs(),
      skeleton.num_frames());
  std::printf("ik_tool: %zu frame(s) from %s\n", frames.size(), source.c_str());
  if (local) {
    std::printf("ik_tool: joint limits %s\n",
                options.hard_limits
                    ? "as constraints (angles bounded)"
                    : "as the eq. (16) penalty, lambda = --lambda "
                      "(--limits=penalty: answers may violate them)");
  }

  std::vector<FrameResult> results;
  std::vector<FrameStats> stats;
  for (const ObservationFrame& frame : frames) {
    const auto frame_start = std::chrono::steady_clock::now();
    FrameResult result;
    result.frame = frame.frame;
    result.observations = frame.observations;
    SdpIkProblem::Summary sdp_summary;
    if (!local) {
      SdpIkProblem::Summary& summary = sdp_summary;
      if (!sdp_ik.Solve(frame.observations, &result.pose, &summary)) {
        return Fail("frame " + std::to_string(frame.frame) + ": " +
                    summary.message);
      }
      if (!FLAGS_export_sdpa.empty() && results.empty() &&
          !sdp::WriteSdpa(sdp_ik.relaxation().problem(), FLAGS_export_sdpa,
                          &error)) {
        return Fail(error);
      }
      result.status = SdpIkProblem::StatusToString(summary.status);
      result.numbers = {Real("sdp_objective", summary.sdp_objective),
                        Real("length_scale_mm", summary.length_scale_mm),
                        Real("lower_bound_mm2", summary.lower_bound_mm2),
                        Real("gap_mm2", summary.gap_mm2),
                        Real("gap_tolerance_mm2", summary.gap_tolerance_mm2),
                        Integer("sdp_early_stop_iterations",
                                summary.sdp_early_stop_iterations)};
      // After an early stop sdp_objective is that iterate's, not the
      // relaxation's optimum (--sdp_early_stop=none for that).
      result.flags = {
          {"sdp_converged", summary.sdp_summary.termination_type ==
                                sdp::TerminationType::kConvergence}};
      result.timings_ms = {{"relaxation", summary.relaxation_ms},
                           {"sdp", summary.sdp_ms},
                           {"rounding", summary.rounding_ms},
                           {"refinement", summary.refinement_ms},
                           {"total", summary.total_ms}};
      if (!FLAGS_quiet) {
        std::printf("frame %d: %s\n", frame.frame,
                    summary.BriefReport().c_str());
        if (!summary.certified) {
          std::printf("frame %d: not certified: %s\n", frame.frame,
                      summary.message.c_str());
        }
      }
      if (FLAGS_full_report) std::printf("%s", summary.FullReport().c_str());
    } else if (!evaluate) {
      LocalIkSolver::Summary summary;
      LocalIkSolver::SolveFromRandomStarts(
          options, skeleton, frame.observations, &result.pose, &summary);
      if (!summary.IsSolutionUsable()) {
        return Fail("frame " + std::to_string(frame.frame) + ": " +
                    summary.message);
      }
      result.status = LocalStatus(summary);
      result.numbers = {Integer("num_starts", summary.num_starts),
                        Integer("num_exact_starts", summary.num_exact_starts),
                        Integer("best_start", summary.best_start)};
      result.flags = {{"hard_limits", summary.hard_limits}};
      result.timings_ms = {{"local", summary.time_ms},
                           {"total", MillisecondsSince(frame_start)}};
      if (!FLAGS_quiet) {
        std::printf("frame %d: %s (%d observed joints)\n", frame.frame,
                    summary.BriefReport().c_str(),
                    static_cast<int>(frame.observations.joints.size()));
      }
      if (FLAGS_full_report) std::printf("%s", summary.FullReport().c_str());
    }
    if (evaluate) {
      // The given pose replaces the solver's; SDP-IK's run only gave the
      // bound it is judged by.
      result.pose = given_poses[results.size()];
      result.status = "evaluated";
    }
    // The returned pose judged on its own (pose_evaluation.h): the same
    // numbers whichever solver produced it.
    PoseEvaluation evaluation;
    if (!EvaluatePose(skeleton, frame.observations, result.pose,
                      local ? nullptr : &sdp_summary, &evaluation, &error)) {
      return Fail("frame " + std::to_string(frame.frame) + ": " + error);
    }
    result.cost_mm = evaluation.cost_mm;
    result.objective_f_mm2 = evaluation.objective_f_mm2;
    result.max_error_mm = evaluation.max_error_mm;
    result.max_limit_violation_deg =
        evaluation.max_limit_violation_rad * 180.0 / M_PI;
    result.certified = evaluation.certified;
    if (!FLAGS_quiet) {
      std::printf("frame %d: check: %s\n", frame.frame,
                  evaluation.BriefReport().c_str());
    }
    if (frames.size() == 1) {
      result.timings_ms.insert(result.timings_ms.begin(), {"setup", setup_ms});
    }
    FrameStats stat;
    stat.certified = result.certified;
    stat.cost_mm = evaluation.cost_mm;
    stat.max_error_mm = evaluation.max_error_mm;
    stat.max_limit_violation_rad = evaluation.max_limit_violation_rad;
    stat.time_ms = MillisecondsSince(frame_start);
    stats.push_back(stat);
    results.push_back(result);
  }
  {
    RunSummaryOptions summary_options;
    summary_options.exact_mm = FLAGS_exact_mm;
    // Synthetic observations without noise can be fitted exactly; a file's
    // may be real keypoints, so the count is printed there too but only
    // means something for synthetic data.
    summary_options.report_exact = true;
    std::printf("%s\n", RunSummaryLine(stats, summary_options).c_str());
  }
  if (!FLAGS_svg.empty() && !results.empty()) {
    const FrameResult& first = results.front();
    char title[256];
    std::snprintf(title, sizeof(title), "%s, frame %d, %s: cost %.4g mm",
                  skeleton.name().c_str(), first.frame, FLAGS_method.c_str(),
                  first.cost_mm);
    if (!WriteTextFile(
            FLAGS_svg,
            SkeletonFitSvg(skeleton, first.pose, first.observations, title),
            &error)) {
      return Fail(error);
    }
    std::printf("ik_tool: wrote %s\n", FLAGS_svg.c_str());
  }
  if (!FLAGS_output.empty()) {
    const std::string json = ResultsToJson(skeleton, FLAGS_method, results);
    if (!WriteTextFile(FLAGS_output, json, nullptr)) {
      return Fail(FLAGS_output + ": cannot write the output file");
    }
    std::printf("ik_tool: wrote %s\n", FLAGS_output.c_str());
  }
  std::printf("ik_tool: total %.3f ms\n", MillisecondsSince(start));
  return 0;
}

}  // namespace
}  // namespace ceres_ik

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "fits a skeleton to observed 3D joint positions; see docs/ik_tool.md");
  // --flagfile=data/... also from an installed ik_tool (cli_flags.h).
  std::vector<std::string> arguments =
      ceres_ik::ResolveFlagfileArguments(argc, argv);
  std::vector<char*> pointers;
  for (std::string& a : arguments) pointers.push_back(&a[0]);
  pointers.push_back(nullptr);
  argc = static_cast<int>(arguments.size());
  argv = pointers.data();
  gflags::ParseCommandLineNonHelpFlags(&argc, &argv, true);
  // gflags' own --helpshort lists ik_tool.cc's flags only.
  if (FLAGS_helpshort) {
    ceres_ik::ShowIkToolFlags(argv[0]);
    return 1;
  }
  gflags::HandleCommandLineHelpFlags();
  google::InitGoogleLogging(argv[0]);
  if (argc > 1) {
    std::cerr << "ik_tool: unexpected argument '" << argv[1] << "'"
              << std::endl;
    return 1;
  }
  return ceres_ik::Run();
}
