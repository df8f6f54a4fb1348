// ik_tool sequence mode:
//
//   ik_tool --motion=walk.bvh --observe=end --threads=2 --output=fit.json
//   ik_tool --skeleton=12.asf --motion=02_01.amc --clamp_motion_to_limits \
//           --frames=0:343:1 --sdp_every_frame --output_csv=fit.csv
//   ik_tool --skeleton=data/hand.json --observations=seq.json --sequence \
//           --calibrate_bones --calibrated_skeleton=hand_calibrated.json
#include "tools/ik_sequence.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "ceres_ik/bone_calibration.h"
#include "ceres_ik/io/asf_amc.h"
#include "ceres_ik/io/bvh.h"
#include "ceres_ik/io/limits_file.h"
#include "ceres_ik/io/observations_json.h"
#include "ceres_ik/io/sequence_output.h"
#include "ceres_ik/io/skeleton_file.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/pose_evaluation.h"
#include "ceres_ik/relaxation.h"
#include "ceres_ik/sequence_solver.h"
#include "gflags/gflags.h"
#include "tools/cli_flags.h"
#include "tools/ik_output.h"
#include "tools/ik_run_summary.h"
#include "tools/sdp_ik_flags.h"
#include "tools/svg.h"

DECLARE_string(skeleton);
DECLARE_string(observations);
DECLARE_int64(synthetic_seed);
DECLARE_double(noise_mm);
DECLARE_string(observe);
DECLARE_double(lambda);
DECLARE_int32(max_iterations);
DECLARE_double(exact_mm);
DECLARE_string(output);
DECLARE_bool(full_report);
DECLARE_string(limits);
DECLARE_bool(quiet);
DECLARE_int64(seed);
DECLARE_bool(skip_unsupported_joints);

DEFINE_string(motion, "",
              "Recorded motion: .bvh (skeleton from the same file) or .amc "
              "(needs --skeleton=S.asf). Its FK positions become the "
              "observations (--observe, --noise_mm) and every frame is "
              "solved as a sequence (docs/sequences.md).");
DEFINE_string(frames, "",
              "START:END:STEP frame selection of --motion or --observations "
              "(END exclusive; empty parts: 0, all, 1).");
DEFINE_bool(clamp_motion_to_limits, false,
            "Clamp the recorded angles into the skeleton's limits before "
            "computing the observations; reports how many were clamped.");
DEFINE_bool(sequence, false,
            "Solve the --observations frames as a sequence (tracking).");
DEFINE_bool(sdp_every_frame, false,
            "Sequence: solve every frame with SDP-IK instead of tracking.");
DEFINE_int32(threads, 1,
             "Sequence: threads solving independent chunks (>= 1).");
DEFINE_int32(chunk_frames, 256,
             "Sequence: frames per independent chunk, each started by "
             "SDP-IK (0: one chunk). Results depend on it, not on --threads.");
DEFINE_double(reseed_mm, 0.1,
              "Sequence: a tracked frame is re-solved by SDP-IK when its cost "
              "exceeds max(reseed_mm, reseed_factor x running median) (mm).");
DEFINE_double(reseed_factor, 3.0, "Sequence: see --reseed_mm (>= 1).");
DEFINE_string(limits_file, "",
              "Limits file (docs/formats.md) applied to a .bvh skeleton or "
              "motion in sequence mode.");
DEFINE_double(bvh_mm_per_unit, 1.0,
              "Millimetres per length unit of a .bvh motion (and of "
              "--output_bvh).");
DEFINE_string(output_csv, "",
              "Sequence: write one CSV row per frame (angles, root, fitted "
              "positions, cost, status) to this file.");
DEFINE_string(output_bvh, "",
              "Sequence: write the fitted motion as BVH to this file.");
DEFINE_double(frame_time, 0.0,
              "Seconds per frame of --output_bvh (0: the motion's, times "
              "STEP; 1/120 s for AMC, 1/30 s otherwise).");
DEFINE_bool(calibrate_bones, false,
            "Sequence: estimate per-bone scale factors jointly with the "
            "poses (docs/sequences.md); outputs use the calibrated fit.");
DEFINE_string(calibrated_skeleton, "",
              "--calibrate_bones: write the calibrated skeleton (JSON).");
DEFINE_double(calibration_prior, 1.0,
              "--calibrate_bones: prior weight on (scale - 1)^2 (mm^2).");
DEFINE_bool(progress, true, "Sequence: progress bar on stderr.");

namespace ceres_ik {

bool ValidateSequenceFlags(std::string* error) {
  // Checked whether or not the input uses them: a NaN given on the command
  // line is a mistake even where the flag would not be read.
  const struct {
    const char* name;
    double value;
    double min;
    bool strict;
  } flags[] = {
      {"bvh_mm_per_unit", FLAGS_bvh_mm_per_unit, 0.0, true},
      {"frame_time", FLAGS_frame_time, 0.0, false},
      {"calibration_prior", FLAGS_calibration_prior, 0.0, false},
      {"reseed_mm", FLAGS_reseed_mm, 0.0, false},
      {"reseed_factor", FLAGS_reseed_factor, 1.0, false},
  };
  for (const auto& f : flags) {
    const bool ok = std::isfinite(f.value) &&
                    (f.strict ? f.value > f.min : f.value >= f.min);
    if (!ok) {
      std::ostringstream message;
      message << "--" << f.name << " must be finite and "
              << (f.strict ? "> " : ">= ") << f.min << " (got " << f.value
              << ")";
      *error = message.str();
      return false;
    }
  }
  return true;
}

namespace {

using Clock = std::chrono::steady_clock;

int Fail(const std::string& reason) {
  std::cerr << "ik_tool: " << reason << std::endl;
  return 1;
}

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

struct FrameRange {
  int start = 0;
  int end = -1;  // Exclusive; -1: to the last frame.
  int step = 1;
};

bool ParseFrameRange(const std::string& text, FrameRange* range,
                     std::string* error) {
  *range = FrameRange();
  if (text.empty()) return true;
  std::vector<std::string> parts(1);
  for (char c : text) {
    if (c == ':') {
      parts.emplace_back();
    } else {
      parts.back() += c;
    }
  }
  if (parts.size() > 3) {
    *error = "--frames must be START:END:STEP (got '" + text + "')";
    return false;
  }
  int* fields[3] = {&range->start, &range->end, &range->step};
  for (size_t k = 0; k < parts.size(); ++k) {
    if (parts[k].empty()) continue;
    char* end = nullptr;
    const long value = std::strtol(parts[k].c_str(), &end, 10);
    if (*end != '\0' || value < 0 || value > 100000000) {
      *error = "--frames: '" + parts[k] + "' is not a frame number >= 0";
      return false;
    }
    *fields[k] = static_cast<int>(value);
  }
  if (range->step < 1) {
    *error = "--frames: STEP must be >= 1";
    return false;
  }
  return true;
}

// The indices START, START + STEP, ... < END of n frames.
std::vector<int> SelectFrames(const FrameRange& range, int n) {
  std::vector<int> selected;
  const int end = range.end < 0 ? n : std::min(range.end, n);
  for (int f = range.start; f < end; f += range.step) selected.push_back(f);
  return selected;
}

// Progress bar on stderr, at most every 0.1 s and at the end.
class ProgressBar {
 public:
  void Update(const SequenceSolver::Progress& p) {
    const auto now = Clock::now();
    if (p.frames_done < p.num_frames &&
        std::chrono::duration<double>(now - last_).count() < 0.1) {
      return;
    }
    last_ = now;
    constexpr int kWidth = 30;
    const int filled =
        p.num_frames == 0 ? kWidth : kWidth * p.frames_done / p.num_frames;
    std::string bar(filled, '#');
    bar += std::string(kWidth - filled, '.');
    std::fprintf(stderr, "\r[%s] %d/%d frames, %.1f frames/s", bar.c_str(),
                 p.frames_done, p.num_frames,
                 p.elapsed_s > 0.0 ? p.frames_done / p.elapsed_s : 0.0);
    if (p.frames_done == p.num_frames) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  Clock::time_point last_ = Clock::now() - std::chrono::seconds(1);
};

}  // namespace

bool SelectFramesByFlag(int num_frames, std::vector<int>* selected,
                        std::string* error) {
  FrameRange range;
  if (!ParseFrameRange(FLAGS_frames, &range, error)) return false;
  *selected = SelectFrames(range, num_frames);
  if (selected->empty()) {
    *error = "--frames=" + FLAGS_frames + " selects no frame (of " +
             std::to_string(num_frames) + ")";
    return false;
  }
  return true;
}

bool SequenceModeRequested() {
  return !FLAGS_motion.empty() || FLAGS_sequence || FLAGS_calibrate_bones;
}

int RunSequenceMode() {
  const Clock::time_point start = Clock::now();
  std::string error;
  FrameRange range;
  if (!ParseFrameRange(FLAGS_frames, &range, &error)) return Fail(error);
  if (!std::isfinite(FLAGS_noise_mm) || FLAGS_noise_mm < 0.0) {
    return Fail("--noise_mm must be finite and >= 0");
  }
  if (!FLAGS_calibrated_skeleton.empty() && !FLAGS_calibrate_bones) {
    return Fail("--calibrated_skeleton needs --calibrate_bones");
  }

  // Skeleton and, for --motion, the recorded poses.
  Skeleton skeleton;
  std::vector<Pose> recorded;
  std::vector<int> file_frame_numbers;
  double frame_time_s = 1.0 / 30.0;
  std::string source;
  if (!FLAGS_motion.empty()) {
    if (!FLAGS_observations.empty()) {
      return Fail("give --motion or --observations, not both");
    }
    if (EndsWith(FLAGS_motion, ".bvh")) {
      if (!FLAGS_skeleton.empty()) {
        return Fail(
            "--skeleton is not used with a .bvh --motion (the "
            "skeleton comes from the file)");
      }
      BvhImportOptions options;
      options.mm_per_unit = FLAGS_bvh_mm_per_unit;
      options.limits_path = FLAGS_limits_file;
      BvhMotion motion;
      if (!LoadBvh(FLAGS_motion, options, &skeleton, &motion, &error)) {
        return Fail(error);
      }
      recorded = motion.poses;
      if (motion.frame_time_s > 0.0) frame_time_s = motion.frame_time_s;
    } else if (EndsWith(FLAGS_motion, ".amc")) {
      if (!EndsWith(FLAGS_skeleton, ".asf")) {
        return Fail("an .amc --motion needs --skeleton=S.asf");
      }
      AsfSkeleton asf;
      if (!LoadAsf(FLAGS_skeleton, AsfImportOptions(), &asf, &error)) {
        return Fail(error);
      }
      AmcMotion motion;
      if (!LoadAmc(FLAGS_motion, asf, &motion, &error)) return Fail(error);
      skeleton = asf.skeleton;
      recorded = motion.poses;
      file_frame_numbers = motion.frame_numbers;
      frame_time_s = 1.0 / 120.0;  // CMU's capture rate.
    } else {
      return Fail("--motion must be a .bvh or .amc file (got '" + FLAGS_motion +
                  "')");
    }
    if (recorded.empty()) return Fail(FLAGS_motion + ": no frames");
    source = "motion " + FLAGS_motion;
  } else {
    if (FLAGS_skeleton.empty()) return Fail("--skeleton is required");
    if (EndsWith(FLAGS_skeleton, ".asf")) {
      AsfSkeleton asf;
      if (!LoadAsf(FLAGS_skeleton, AsfImportOptions(), &asf, &error)) {
        return Fail(error);
      }
      skeleton = asf.skeleton;
    } else if (EndsWith(FLAGS_skeleton, ".bvh")) {
      BvhImportOptions options;
      options.mm_per_unit = FLAGS_bvh_mm_per_unit;
      options.limits_path = FLAGS_limits_file;
      if (!LoadBvh(FLAGS_skeleton, options, &skeleton, nullptr, &error)) {
        return Fail(error);
      }
    } else {
      // .json or .urdf.
      SkeletonFileOptions file_options;
      file_options.skip_unsupported_urdf_joints = FLAGS_skip_unsupported_joints;
      std::vector<std::string> warnings;
      if (!LoadSkeletonFile(FLAGS_skeleton, file_options, &skeleton, &warnings,
                            &error)) {
        return Fail(CliMessage(error));
      }
      for (const std::string& w : warnings) {
        std::fprintf(stderr, "ik_tool: warning: %s\n", w.c_str());
      }
    }
    if (FLAGS_observations.empty()) {
      return Fail("sequence mode needs --motion=FILE or --observations=FILE");
    }
    source = "file " + FLAGS_observations;
  }

  // Frames and observations.
  std::vector<Observations> observations;
  std::vector<int> frame_numbers;
  if (!recorded.empty()) {
    const std::vector<int> selected =
        SelectFrames(range, static_cast<int>(recorded.size()));
    if (selected.empty()) return Fail("--frames selects no frame");
    std::vector<Pose> poses;
    for (int f : selected) {
      poses.push_back(recorded[f]);
      frame_numbers.push_back(
          file_frame_numbers.empty() ? f : file_frame_numbers[f]);
    }
    recorded = poses;
    if (FLAGS_clamp_motion_to_limits) {
      LimitClampReport report;
      ClampPosesToLimits(skeleton, &recorded, &report);
      std::printf(
          "ik_tool: clamped the motion into the limits: %d of %d values "
          "outside (%.2f%%), %d wrapped by 2 pi, %d clamped (largest %.2f "
          "deg)\n",
          report.num_outside, report.num_values,
          100.0 * report.fraction_outside(), report.num_wrapped,
          report.num_clamped, report.max_violation_rad * 180.0 / M_PI);
    } else {
      LimitClampReport report;
      CountLimitViolations(skeleton, recorded, &report);
      if (report.num_outside > 0) {
        std::printf(
            "ik_tool: note: %d of %d recorded values (%.2f%%) are outside "
            "the limits (--clamp_motion_to_limits clamps them)\n",
            report.num_outside, report.num_values,
            100.0 * report.fraction_outside());
      }
    }
    ObservedSet set;
    if (!ObservedSetFromString(FLAGS_observe, &set)) {
      return Fail("--observe must be 'all' or 'end' (got '" + FLAGS_observe +
                  "')");
    }
    const uint64_t seed = FLAGS_synthetic_seed >= 0
                              ? static_cast<uint64_t>(FLAGS_synthetic_seed)
                              : 0;
    observations = ObservationsFromMotion(skeleton, recorded,
                                          SelectObservedJoints(skeleton, set),
                                          FLAGS_noise_mm, seed);
    if (range.step > 1) frame_time_s *= range.step;
  } else {
    std::vector<ObservationFrame> file_frames;
    if (!LoadObservationsJson(FLAGS_observations, skeleton, &file_frames,
                              &error)) {
      return Fail(error);
    }
    const std::vector<int> selected =
        SelectFrames(range, static_cast<int>(file_frames.size()));
    if (selected.empty()) return Fail("--frames selects no frame");
    for (int f : selected) {
      observations.push_back(file_frames[f].observations);
      frame_numbers.push_back(file_frames[f].frame);
    }
  }
  if (FLAGS_frame_time > 0.0) frame_time_s = FLAGS_frame_time;

  // Solver options.
  SequenceSolver::Options options;
  options.sdp_every_frame = FLAGS_sdp_every_frame;
  options.num_threads = FLAGS_threads;
  options.chunk_size = FLAGS_chunk_frames;
  options.reseed_absolute_mm = FLAGS_reseed_mm;
  options.reseed_median_factor = FLAGS_reseed_factor;
  options.exact_fit_tolerance_mm = FLAGS_exact_mm;
  // --limits=penalty: the paper's eq. (16) for the tracked frames and the
  // calibration; SDP-IK frames honour the limits either way.
  const bool hard_limits = FLAGS_limits == "constraint";
  options.local.hard_limits = hard_limits;
  options.local.limit_weight = FLAGS_lambda;
  options.local.max_iterations = FLAGS_max_iterations;
  if (!gflags::GetCommandLineFlagInfoOrDie("seed").is_default) {
    options.sdp.seed = static_cast<uint64_t>(FLAGS_seed);
  }
  if (!ApplySdpIkFlags(&options.sdp, &error)) {
    return Fail("bad flag value: " + error);
  }
  if (!options.IsValid(&error)) return Fail("bad flag value: " + error);
  BoneCalibration::Options calibration_options;
  calibration_options.prior_weight = FLAGS_calibration_prior;
  calibration_options.hard_limits = hard_limits;
  calibration_options.limit_weight = FLAGS_lambda;
  calibration_options.initialisation = options;
  if (FLAGS_calibrate_bones && !calibration_options.IsValid(&error)) {
    return Fail("bad flag value: " + error);
  }

  std::printf(
      "ik_tool: skeleton '%s': %d joints, %d DOF + 6 root DOF (%d "
      "one-DOF frames)\n",
      skeleton.name().c_str(), skeleton.num_joints(), skeleton.num_dofs(),
      skeleton.num_frames());
  if (recorded.empty()) {
    std::printf("ik_tool: %zu frame(s) from %s\n", observations.size(),
                source.c_str());
  } else {
    std::printf(
        "ik_tool: %zu frame(s) from %s (observe=%s, noise r_max %g "
        "mm)\n",
        observations.size(), source.c_str(), FLAGS_observe.c_str(),
        FLAGS_noise_mm);
  }
  std::printf("ik_tool: joint limits %s\n",
              hard_limits ? "as constraints (angles bounded)"
                          : "as the eq. (16) penalty on tracked frames "
                            "(--limits=penalty: poses may violate them)");

  std::vector<SequenceSolver::FrameReport> frames;
  SequenceSolver::Summary summary;
  ProgressBar bar;
  SequenceSolver::ProgressCallback progress;
  if (FLAGS_progress) {
    progress = [&bar](const SequenceSolver::Progress& p) { bar.Update(p); };
  }
  SequenceSolver::Solve(options, skeleton, observations, &frames, &summary,
                        progress);
  if (frames.empty()) return Fail(summary.message);
  if (FLAGS_full_report) std::printf("%s", summary.FullReport().c_str());
  for (const SequenceSolver::FrameReport& f : frames) {
    if (f.status == FrameStatus::kFailure) {
      std::printf("frame %d: failed: %s\n", frame_numbers[f.frame],
                  f.message.c_str());
    }
  }
  std::vector<Pose> solved;
  for (const SequenceSolver::FrameReport& f : frames) solved.push_back(f.pose);
  if (!recorded.empty()) {
    // Failed frames have no fitted pose to compare (their recorded pose may
    // be the reason they failed, e.g. a root at 1e300 mm).
    std::vector<Pose> fitted, truth;
    for (const SequenceSolver::FrameReport& f : frames) {
      if (f.status == FrameStatus::kFailure) continue;
      fitted.push_back(f.pose);
      truth.push_back(recorded[f.frame]);
    }
    if (!fitted.empty()) {
      const JointErrorReport errors =
          CompareJointPositions(skeleton, fitted, truth);
      std::printf(
          "ik_tool: recovered joints vs recorded: mean %.4g mm, max %.4g mm "
          "(per-frame mean: median %.4g mm)%s\n",
          errors.mean_mm, errors.max_mm, errors.median_frame_mean_mm,
          fitted.size() < frames.size() ? ", failed frames left out" : "");
    }
  }

  // Bone calibration: the outputs below then describe the calibrated fit.
  Skeleton calibrated;
  const Skeleton* output_skeleton = &skeleton;
  if (FLAGS_calibrate_bones) {
    BoneCalibration::Summary calibration;
    BoneCalibration::Calibrate(calibration_options, skeleton, observations,
                               &calibrated, &solved, &calibration);
    if (!calibration.IsSolutionUsable()) {
      return Fail("bone calibration failed: " + calibration.message);
    }
    std::printf("%s\n", calibration.BriefReport().c_str());
    if (FLAGS_full_report) std::printf("%s", calibration.FullReport().c_str());
    for (size_t f = 0; f < frames.size(); ++f) {
      frames[f].pose = solved[f];
      frames[f].cost_mm = Cost15(calibrated, observations[f], solved[f]);
      frames[f].max_error_mm =
          MaxJointError(calibrated, observations[f], solved[f]);
    }
    output_skeleton = &calibrated;
    if (!FLAGS_calibrated_skeleton.empty()) {
      if (!SaveSkeletonJson(calibrated, FLAGS_calibrated_skeleton, &error)) {
        return Fail(error);
      }
      std::printf("ik_tool: wrote %s\n", FLAGS_calibrated_skeleton.c_str());
    }
  }

  // Every frame re-checked on the skeleton of the outputs (calibrated or
  // not): the summary and the result file report the same numbers.
  std::vector<FrameResult> results;
  std::vector<FrameStats> stats;
  for (const SequenceSolver::FrameReport& f : frames) {
    FrameResult r;
    r.frame = frame_numbers[f.frame];
    r.pose = f.pose;
    r.observations = observations[f.frame];
    r.cost_mm = f.cost_mm;
    r.status = FrameStatusToString(f.status);
    r.certified = f.status == FrameStatus::kCertified;
    FrameStats stat;
    stat.failed = f.status == FrameStatus::kFailure;
    stat.certified = r.certified;
    stat.time_ms = f.time_ms;
    PoseEvaluation evaluation;
    if (!stat.failed && EvaluatePose(*output_skeleton, observations[f.frame],
                                     f.pose, nullptr, &evaluation, nullptr)) {
      r.objective_f_mm2 = evaluation.objective_f_mm2;
      r.max_error_mm = evaluation.max_error_mm;
      r.max_limit_violation_deg =
          evaluation.max_limit_violation_rad * 180.0 / M_PI;
      stat.cost_mm = evaluation.cost_mm;
      stat.max_error_mm = evaluation.max_error_mm;
      stat.max_limit_violation_rad = evaluation.max_limit_violation_rad;
    } else {
      stat.failed = true;
    }
    stats.push_back(stat);
    r.numbers = {Real("tracking_cost_mm", f.tracking_cost_mm),
                 Real("gap_mm2", f.gap_mm2), Integer("chunk", f.chunk)};
    r.flags = {{"sdp_ik", f.method_used == SequenceMethod::kSdpIk},
               {"reseeded", f.method == SequenceMethod::kReseeded}};
    r.timings_ms = {{"total", f.time_ms}};
    results.push_back(r);
  }
  RunSummaryOptions summary_options;
  summary_options.exact_mm = FLAGS_exact_mm;
  // Recorded motion is exact up to --noise_mm; real keypoints never are.
  summary_options.report_exact = !recorded.empty();
  char extra[256];
  std::snprintf(extra, sizeof(extra),
                "%d SDP-IK, %d tracked, %d reseeded; %.1f frames/s on %d "
                "thread(s)",
                summary.num_sdp_ik, summary.num_tracking, summary.num_reseeded,
                summary.frames_per_second, summary.num_threads);
  summary_options.extra = extra;
  std::printf("%s\n", RunSummaryLine(stats, summary_options).c_str());
  if (!FLAGS_output.empty()) {
    const std::string json =
        ResultsToJson(*output_skeleton, "sequence", results);
    if (!WriteTextFile(FLAGS_output, json, nullptr)) {
      return Fail(FLAGS_output + ": cannot write the output file");
    }
    std::printf("ik_tool: wrote %s\n", FLAGS_output.c_str());
  }
  if (!FLAGS_output_csv.empty()) {
    SequenceOutputOptions output_options;
    output_options.frame_numbers = frame_numbers;
    if (!WriteSequenceCsv(*output_skeleton, frames, output_options,
                          FLAGS_output_csv, &error)) {
      return Fail(error);
    }
    std::printf("ik_tool: wrote %s\n", FLAGS_output_csv.c_str());
  }
  if (!FLAGS_output_bvh.empty()) {
    BvhExportOptions bvh_options;
    bvh_options.mm_per_unit = FLAGS_bvh_mm_per_unit;
    if (!WriteBvh(*output_skeleton, solved, frame_time_s, bvh_options,
                  FLAGS_output_bvh, &error)) {
      return Fail(error);
    }
    std::printf("ik_tool: wrote %s\n", FLAGS_output_bvh.c_str());
  }
  std::printf(
      "ik_tool: total %.3f ms\n",
      std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  if (!summary.IsSolutionUsable()) return Fail(summary.message);
  return 0;
}

}  // namespace ceres_ik
