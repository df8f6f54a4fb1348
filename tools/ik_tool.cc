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
#include "ceres_ik/sdp_ik_problem.h"
#include "ceres_ik/synthetic.h"
#include "gflags/gflags.h"
#include "glog/logging.h"
#include "sdp/sdpa_io.h"
#include "tools/ik_output.h"
#include "tools/ik_sequence.h"
#include "tools/sdp_ik_flags.h"
#include "tools/svg.h"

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
DEFINE_double(lambda, 100.0,
              "Joint-limit penalty weight of eq. (16), mm^2/rad^2 (>= 0).");
DEFINE_int32(max_iterations, 200, "Ceres iterations per start (> 0).");
DEFINE_bool(hard_limits, false,
            "--method=local: also bound the angles to their limits (lm and "
            "dogleg only). Off by default: the paper's baseline is the "
            "penalty of eq. (16), which a weak --lambda lets the fit trade "
            "for limit violations.");
DEFINE_double(exact_mm, 0.01,
              "A fit with cost (15) <= this counts as exact (mm).");
DEFINE_string(output, "", "Write the result as JSON to this file.");
DEFINE_bool(full_report, false, "Print the full report of every frame.");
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

int Run() {
  const auto start = std::chrono::steady_clock::now();
  {
    std::string flag_error;
    if (!ValidateSequenceFlags(&flag_error)) return Fail(flag_error);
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
  std::vector<std::string> warnings;
  if (!LoadSkeletonFile(FLAGS_skeleton, skeleton_options, &skeleton, &warnings,
                        &error)) {
    return Fail(error);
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
  SdpIkProblem::Options sdp_options;
  sdp_options.limit_weight = FLAGS_lambda;
  if (!ApplySdpIkFlags(&sdp_options, &error)) {
    return Fail("bad flag value: " + error);
  }
  SdpIkProblem sdp_ik(&skeleton, sdp_options);
  LocalIkSolver::Options options;
  if (!LocalMethodFromString(FLAGS_local_method, &options.method)) {
    return Fail("--local_method: unknown minimiser '" + FLAGS_local_method +
                "' (lm, dogleg, steepest_descent, ncg, lbfgs, bfgs)");
  }
  options.limit_weight = FLAGS_lambda;
  options.num_starts = FLAGS_num_starts;
  options.seed = static_cast<uint64_t>(FLAGS_seed);
  options.max_iterations = FLAGS_max_iterations;
  options.hard_limits = FLAGS_hard_limits;
  options.exact_fit_tolerance_mm = FLAGS_exact_mm;
  if (!options.IsValid(&error)) return Fail("bad flag value: " + error);

  std::vector<ObservationFrame> frames;
  std::string source;
  if (!FLAGS_observations.empty()) {
    if (!LoadObservationsJson(FLAGS_observations, skeleton, &frames, &error)) {
      return Fail(error);
    }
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
  const double setup_ms = MillisecondsSince(start);

  std::printf(
      "ik_tool: skeleton '%s': %d joints, %d DOF + 6 root DOF (%d "
      "one-DOF frames)\n",
      skeleton.name().c_str(), skeleton.num_joints(), skeleton.num_dofs(),
      skeleton.num_frames());
  std::printf("ik_tool: %zu frame(s) from %s\n", frames.size(), source.c_str());

  std::vector<FrameResult> results;
  int num_exact = 0;
  for (const ObservationFrame& frame : frames) {
    const auto frame_start = std::chrono::steady_clock::now();
    FrameResult result;
    result.frame = frame.frame;
    result.observations = frame.observations;
    double cost_mm = -1.0;
    if (FLAGS_method == "sdp_ik") {
      SdpIkProblem::Summary summary;
      if (!sdp_ik.Solve(frame.observations, &result.pose, &summary)) {
        return Fail("frame " + std::to_string(frame.frame) + ": " +
                    summary.message);
      }
      if (!FLAGS_export_sdpa.empty() && results.empty() &&
          !sdp::WriteSdpa(sdp_ik.relaxation().problem(), FLAGS_export_sdpa,
                          &error)) {
        return Fail(error);
      }
      cost_mm = summary.cost_mm;
      result.cost_mm = summary.cost_mm;
      result.objective_f_mm2 = summary.objective_f_mm2;
      result.status = SdpIkProblem::StatusToString(summary.status);
      result.numbers = {
          {"sdp_objective", summary.sdp_objective},
          {"length_scale_mm", summary.length_scale_mm},
          {"lower_bound_mm2", summary.lower_bound_mm2},
          {"gap_mm2", summary.gap_mm2},
          {"gap_tolerance_mm2", summary.gap_tolerance_mm2},
          {"sdp_early_stop_iterations", summary.sdp_early_stop_iterations}};
      // After an early stop sdp_objective is that iterate's, not the
      // relaxation's optimum (--sdp_early_stop=none for that).
      result.flags = {
          {"certified", summary.certified},
          {"sdp_converged", summary.sdp_summary.termination_type ==
                                sdp::TerminationType::kConvergence}};
      result.timings_ms = {{"relaxation", summary.relaxation_ms},
                           {"sdp", summary.sdp_ms},
                           {"rounding", summary.rounding_ms},
                           {"refinement", summary.refinement_ms},
                           {"total", summary.total_ms}};
      std::printf("frame %d: %s\n", frame.frame, summary.BriefReport().c_str());
      if (!summary.certified) {
        std::printf("frame %d: not certified: %s\n", frame.frame,
                    summary.message.c_str());
      }
      if (FLAGS_full_report) std::printf("%s", summary.FullReport().c_str());
    } else {
      LocalIkSolver::Summary summary;
      LocalIkSolver::SolveFromRandomStarts(
          options, skeleton, frame.observations, &result.pose, &summary);
      if (!summary.IsSolutionUsable()) {
        return Fail("frame " + std::to_string(frame.frame) + ": " +
                    summary.message);
      }
      cost_mm = summary.cost_mm;
      result.cost_mm = summary.cost_mm;
      result.objective_f_mm2 = summary.objective_f_mm2;
      result.status = LocalStatus(summary);
      result.numbers = {{"num_starts", summary.num_starts},
                        {"num_exact_starts", summary.num_exact_starts},
                        {"best_start", summary.best_start},
                        {"max_limit_violation_deg",
                         summary.max_limit_violation_rad * 180.0 / M_PI}};
      result.timings_ms = {{"local", summary.time_ms},
                           {"total", MillisecondsSince(frame_start)}};
      std::printf("frame %d: %s (%d observed joints)\n", frame.frame,
                  summary.BriefReport().c_str(),
                  static_cast<int>(frame.observations.joints.size()));
      if (FLAGS_full_report) std::printf("%s", summary.FullReport().c_str());
    }
    if (frames.size() == 1) {
      result.timings_ms.insert(result.timings_ms.begin(), {"setup", setup_ms});
    }
    if (cost_mm <= FLAGS_exact_mm) ++num_exact;
    results.push_back(result);
  }
  if (frames.size() > 1) {
    std::printf("ik_tool: %d of %zu frames fitted exactly (<= %g mm)\n",
                num_exact, frames.size(), FLAGS_exact_mm);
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
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);
  if (argc > 1) {
    std::cerr << "ik_tool: unexpected argument '" << argv[1] << "'"
              << std::endl;
    return 1;
  }
  return ceres_ik::Run();
}
