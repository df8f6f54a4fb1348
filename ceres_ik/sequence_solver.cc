#include "ceres_ik/sequence_solver.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <thread>

#include "ceres_ik/forward_kinematics.h"
#include "ceres_ik/internal/enum_names.h"
#include "ceres_ik/internal/multi_frame_inputs.h"
#include "ceres_ik/internal/stopwatch.h"
#include "ceres_ik/statistics.h"
#include "ceres_ik/synthetic.h"
#include "sdp/internal/logging.h"

namespace ceres_ik {
namespace {

using internal::MillisecondsSince;

using Clock = std::chrono::steady_clock;

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return Quantile(values, 0.5);
}

// Runs SDP-IK on one frame and fills the SDP fields of `report`. False if
// SDP-IK returned no pose.
bool SolveBySdp(const Observations& observations, SdpIkProblem* sdp_ik,
                Pose* pose, SequenceSolver::FrameReport* report) {
  SdpIkProblem::Summary summary;
  if (!sdp_ik->Solve(observations, pose, &summary)) {
    report->message = "SDP-IK: " + summary.message;
    return false;
  }
  report->gap_mm2 = summary.gap_mm2;
  report->cost_mm = summary.cost_mm;
  report->status =
      summary.certified ? FrameStatus::kCertified : FrameStatus::kNotCertified;
  report->message = summary.certified ? "" : summary.message;
  return true;
}

// The warm-started solve of one frame from `pose` (in/out). With
// local.hard_limits the result satisfies the limits exactly, by the
// mechanism SDP-IK's refinement uses: Levenberg-Marquardt on the eq. (16)
// penalty first, and only if that ends outside the limits, the pose moved
// into them and polished with the angles bounded. Inside the limits the
// penalty is 0, so a penalty answer inside them is the bounded problem's
// answer too. Bounds from the start made LM stall where a limit is active
// (ik_bench --tracking_frames=2000, hand, end effectors observed: 628
// reseeds and 1799/2000 exact fits; penalty first: 8 reseeds, 1999/2000,
// as the penalty alone's 5 and 1999/2000, which left 2 frames outside the
// limits). Rates in one run at load ~7 on 2 cores, penalty first against
// the penalty alone: hand all / end 4035 / 4677 against 4004 / 5308, body
// all / end 2105 / 1937 against 1888 / 2140 tracked frames/s.
void TrackFrame(const SequenceSolver::Options& options,
                const Skeleton& skeleton, const Observations& observations,
                Pose* pose, LocalIkSolver::Summary* summary) {
  LocalIkSolver::Options penalty = options.local;
  penalty.hard_limits = false;
  LocalIkSolver::Solve(penalty, skeleton, observations, pose, summary);
  if (!options.local.hard_limits || !summary->IsSolutionUsable()) return;
  // Converged outside by round-off only (1e-9 rad moves a 1 m lever by
  // 1e-6 mm): clamped, no second solve.
  constexpr double kRoundOffRad = 1e-9;
  if (summary->max_limit_violation_rad <= kRoundOffRad) {
    if (summary->max_limit_violation_rad > 0.0) {
      ProjectAnglesIntoLimits(skeleton, pose);
      summary->cost_mm = Cost15(skeleton, observations, *pose);
      summary->max_error_mm = MaxJointError(skeleton, observations, *pose);
      summary->max_limit_violation_rad = 0.0;
    }
    summary->hard_limits = true;
    return;
  }
  const double penalty_ms = summary->time_ms;
  LocalIkSolver::Solve(options.local, skeleton, observations, pose, summary);
  summary->time_ms += penalty_ms;
}

// The frames [begin, end) of one chunk, in order (file comment of the
// header). Writes only (*frames)[begin .. end - 1].
void SolveChunk(const SequenceSolver::Options& options,
                const Skeleton& skeleton,
                const std::vector<Observations>& observations, int chunk,
                int begin, int end,
                std::vector<SequenceSolver::FrameReport>* frames,
                const std::function<void()>& frame_done) {
  SdpIkProblem sdp_ik(&skeleton, options.sdp);
  Pose previous;
  bool have_previous = false;
  std::vector<double> recent_costs;  // Ring of the last window costs.
  int next_slot = 0;
  for (int f = begin; f < end; ++f) {
    const Clock::time_point start = Clock::now();
    SequenceSolver::FrameReport& report = (*frames)[f];
    report = SequenceSolver::FrameReport();
    report.frame = f;
    report.chunk = chunk;
    const Observations& frame_observations = observations[f];
    std::string error;
    if (!ValidateObservations(skeleton, frame_observations, &error)) {
      report.status = FrameStatus::kFailure;
      report.message = "invalid observations: " + error;
      report.pose = Pose::Zero(skeleton);
      have_previous = false;
      report.time_ms = MillisecondsSince(start);
      frame_done();
      continue;
    }

    bool solved = false;
    if (have_previous && !options.sdp_every_frame) {
      Pose tracked = previous;
      LocalIkSolver::Summary local_summary;
      TrackFrame(options, skeleton, frame_observations, &tracked,
                 &local_summary);
      if (local_summary.IsSolutionUsable()) {
        report.tracking_cost_mm = local_summary.cost_mm;
        const double threshold =
            SequenceSolver::ReseedThreshold(options, recent_costs);
        report.reseed_threshold_mm = threshold;
        report.pose = tracked;
        report.cost_mm = local_summary.cost_mm;
        report.status = FrameStatus::kWarmStarted;
        report.method = SequenceMethod::kTracking;
        report.method_used = SequenceMethod::kTracking;
        solved = true;
        if (local_summary.cost_mm > threshold) {
          report.method = SequenceMethod::kReseeded;
          SequenceSolver::FrameReport sdp_report = report;
          Pose sdp_pose;
          if (SolveBySdp(frame_observations, &sdp_ik, &sdp_pose, &sdp_report)) {
            report.gap_mm2 = sdp_report.gap_mm2;
            if (sdp_report.cost_mm < local_summary.cost_mm) {
              report.pose = sdp_pose;
              report.cost_mm = sdp_report.cost_mm;
              report.status = sdp_report.status;
              report.message = sdp_report.message;
              report.method_used = SequenceMethod::kSdpIk;
            } else if (sdp_report.status == FrameStatus::kCertified) {
              // f(tracked) <= f(SDP-IK) <= d + tol: the tracked pose is
              // certified by the same lower bound.
              report.status = FrameStatus::kCertified;
            }
          }
        }
      } else {
        report.message =
            "tracking failed (" + local_summary.message + "); solved by SDP-IK";
      }
    }
    if (!solved) {
      report.method = SequenceMethod::kSdpIk;
      report.method_used = SequenceMethod::kSdpIk;
      Pose pose;
      const std::string tracking_message = report.message;
      if (SolveBySdp(frame_observations, &sdp_ik, &pose, &report)) {
        report.pose = pose;
        solved = true;
        if (!tracking_message.empty()) {
          report.message = tracking_message + "; " + report.message;
        }
      } else {
        report.status = FrameStatus::kFailure;
        report.cost_mm = -1.0;
        report.pose = Pose::Zero(skeleton);
      }
    }
    if (solved) {
      report.max_error_mm =
          MaxJointError(skeleton, frame_observations, report.pose);
      previous = report.pose;
      have_previous = true;
      if (static_cast<int>(recent_costs.size()) <
          options.reseed_median_window) {
        recent_costs.push_back(report.cost_mm);
      } else {
        recent_costs[next_slot] = report.cost_mm;
        next_slot = (next_slot + 1) % options.reseed_median_window;
      }
    } else {
      have_previous = false;
    }
    report.time_ms = MillisecondsSince(start);
    frame_done();
  }
}

constexpr internal::EnumName<SequenceMethod> kMethodNames[] = {
    {SequenceMethod::kSdpIk, "sdp_ik"},
    {SequenceMethod::kTracking, "tracking"},
    {SequenceMethod::kReseeded, "reseeded"},
};
constexpr internal::EnumName<FrameStatus> kStatusNames[] = {
    {FrameStatus::kCertified, "certified"},
    {FrameStatus::kNotCertified, "not_certified"},
    {FrameStatus::kWarmStarted, "warm_started"},
    {FrameStatus::kFailure, "failure"},
};

void Summarise(const SequenceSolver::Options& options,
               const std::vector<SequenceSolver::FrameReport>& frames,
               double total_s, SequenceSolver::Summary* summary) {
  std::vector<double> costs;
  std::vector<double> times;
  std::vector<double> tracking_times;
  summary->num_frames = static_cast<int>(frames.size());
  summary->exact_fit_tolerance_mm = options.exact_fit_tolerance_mm;
  for (const SequenceSolver::FrameReport& r : frames) {
    times.push_back(r.time_ms);
    if (r.status == FrameStatus::kFailure) {
      ++summary->num_failed;
      continue;
    }
    costs.push_back(r.cost_mm);
    summary->max_error_mm = std::max(summary->max_error_mm, r.max_error_mm);
    if (r.max_error_mm <= options.exact_fit_tolerance_mm) ++summary->num_exact;
    if (r.status == FrameStatus::kCertified) ++summary->num_certified;
    switch (r.method) {
      case SequenceMethod::kSdpIk:
        ++summary->num_sdp_ik;
        break;
      case SequenceMethod::kTracking:
        ++summary->num_tracking;
        tracking_times.push_back(r.time_ms);
        break;
      case SequenceMethod::kReseeded:
        ++summary->num_reseeded;
        if (r.method_used == SequenceMethod::kSdpIk) {
          ++summary->num_reseeds_improved;
        }
        break;
    }
  }
  if (!costs.empty()) {
    std::sort(costs.begin(), costs.end());
    double sum = 0.0;
    for (double c : costs) sum += c;
    summary->cost_mean_mm = sum / costs.size();
    summary->cost_median_mm = Quantile(costs, 0.5);
    summary->cost_p90_mm = Quantile(costs, 0.9);
    summary->cost_p99_mm = Quantile(costs, 0.99);
    summary->cost_max_mm = costs.back();
  }
  if (summary->num_frames > 0) {
    summary->fraction_exact =
        static_cast<double>(summary->num_exact) / summary->num_frames;
    summary->frame_time_median_ms = Median(times);
    std::vector<double> sorted_times = times;
    std::sort(sorted_times.begin(), sorted_times.end());
    summary->frame_time_p90_ms = Quantile(sorted_times, 0.9);
    summary->frame_time_max_ms = *std::max_element(times.begin(), times.end());
  }
  summary->tracking_time_median_ms = Median(tracking_times);
  double tracking_ms = 0.0;
  for (double t : tracking_times) tracking_ms += t;
  summary->tracking_frames_per_second =
      tracking_ms > 0.0 ? 1000.0 * tracking_times.size() / tracking_ms : 0.0;
  summary->total_time_s = total_s;
  summary->frames_per_second =
      total_s > 0.0 ? summary->num_frames / total_s : 0.0;
  summary->message = summary->num_failed == 0
                         ? "every frame solved"
                         : std::to_string(summary->num_failed) +
                               " frame(s) failed (see FrameReport::message)";
}

}  // namespace

const char* SequenceMethodToString(SequenceMethod method) {
  return internal::EnumToString(kMethodNames, method);
}

bool SequenceMethodFromString(const std::string& text, SequenceMethod* method) {
  return internal::EnumFromString(kMethodNames, text, method);
}

const char* FrameStatusToString(FrameStatus status) {
  return internal::EnumToString(kStatusNames, status);
}

bool FrameStatusFromString(const std::string& text, FrameStatus* status) {
  return internal::EnumFromString(kStatusNames, text, status);
}

SequenceSolver::Options::Options() {
  // The limits stay constraints (LocalIkSolver's default, hard_limits):
  // tracked poses are valid poses, as SDP-IK's are.
  local.max_iterations = 50;
  local.num_starts = 1;
}

bool SequenceSolver::Options::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  std::string inner;
  if (!local.IsValid(&inner)) return fail("local: " + inner);
  if (!sdp.IsValid(&inner)) return fail("sdp: " + inner);
  if (!(reseed_absolute_mm >= 0.0)) {
    return fail("reseed_absolute_mm must be >= 0");
  }
  if (!(reseed_median_factor >= 1.0) || !std::isfinite(reseed_median_factor)) {
    return fail("reseed_median_factor must be finite and >= 1");
  }
  if (reseed_median_window < 1) {
    return fail("reseed_median_window must be >= 1");
  }
  if (chunk_size < 0) return fail("chunk_size must be >= 0");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (!(exact_fit_tolerance_mm >= 0.0)) {
    return fail("exact_fit_tolerance_mm must be >= 0");
  }
  return true;
}

double SequenceSolver::ReseedThreshold(
    const Options& options, const std::vector<double>& recent_costs_mm) {
  if (recent_costs_mm.empty()) return options.reseed_absolute_mm;
  const double m = Median(recent_costs_mm);
  return m <= options.reseed_absolute_mm ? options.reseed_absolute_mm
                                         : options.reseed_median_factor * m;
}

void SequenceSolver::Solve(const Options& options, const Skeleton& skeleton,
                           const std::vector<Observations>& observations,
                           std::vector<FrameReport>* frames, Summary* summary,
                           const ProgressCallback& progress) {
  CHECK(frames != nullptr);
  CHECK(summary != nullptr);
  const Clock::time_point start = Clock::now();
  frames->clear();
  if (!internal::CheckMultiFrameInputs(options, observations.size(), summary)) {
    return;
  }
  const int num_frames = static_cast<int>(observations.size());
  const int chunk_size =
      options.chunk_size == 0 ? num_frames : options.chunk_size;
  const int num_chunks = (num_frames + chunk_size - 1) / chunk_size;
  const int num_threads = std::min(options.num_threads, num_chunks);
  frames->resize(num_frames);

  std::mutex progress_mutex;
  int frames_done = 0;
  const std::function<void()> frame_done = [&]() {
    if (!progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    Progress p;
    p.frames_done = ++frames_done;
    p.num_frames = num_frames;
    p.elapsed_s = MillisecondsSince(start) / 1000.0;
    progress(p);
  };
  std::atomic<int> next_chunk(0);
  const auto worker = [&]() {
    for (int c = next_chunk++; c < num_chunks; c = next_chunk++) {
      const int begin = c * chunk_size;
      const int end = std::min(num_frames, begin + chunk_size);
      SolveChunk(options, skeleton, observations, c, begin, end, frames,
                 frame_done);
    }
  };
  if (num_threads == 1) {
    worker();
  } else {
    std::vector<std::thread> threads;
    for (int t = 0; t < num_threads; ++t) threads.emplace_back(worker);
    for (std::thread& t : threads) t.join();
  }
  summary->num_chunks = num_chunks;
  summary->num_threads = num_threads;
  Summarise(options, *frames, MillisecondsSince(start) / 1000.0, summary);
}

std::string SequenceSolver::Summary::BriefReport() const {
  char buffer[768];
  std::snprintf(buffer, sizeof(buffer),
                "Sequence: %d frames (%d SDP-IK, %d tracked, %d reseeded, %d "
                "failed), %d certified, cost median %.3g p90 %.3g p99 %.3g "
                "max %.3g mm, max per-joint error %.3g mm, %d exact (max "
                "error <= %g mm), frame time median %.3g p90 %.3g ms, %.1f "
                "frames/s on %d thread(s)",
                num_frames, num_sdp_ik, num_tracking, num_reseeded, num_failed,
                num_certified, cost_median_mm, cost_p90_mm, cost_p99_mm,
                cost_max_mm, max_error_mm, num_exact, exact_fit_tolerance_mm,
                frame_time_median_ms, frame_time_p90_ms, frames_per_second,
                num_threads);
  return buffer;
}

std::string SequenceSolver::Summary::FullReport() const {
  char buffer[2048];
  std::snprintf(
      buffer, sizeof(buffer),
      "SequenceSolver summary\n"
      "  frames               %d (%d chunks, %d threads)\n"
      "  by method            SDP-IK %d, tracking %d, reseeded %d (SDP-IK "
      "kept %d)\n"
      "  certified            %d\n"
      "  failed               %d\n"
      "  cost (15), mm        mean %.6g, median %.6g, p90 %.6g, p99 %.6g, "
      "max %.6g\n"
      "  max per-joint error  %.6g mm\n"
      "  exact fits           %d (%.2f%%) with max error <= %g mm\n"
      "  frame time, ms       median %.4g (tracked frames %.4g), p90 %.4g, "
      "max %.4g\n"
      "  tracking             %.2f tracked frames/s of solve time\n"
      "  total                %.4g s, %.2f frames/s\n"
      "  message              %s\n",
      num_frames, num_chunks, num_threads, num_sdp_ik, num_tracking,
      num_reseeded, num_reseeds_improved, num_certified, num_failed,
      cost_mean_mm, cost_median_mm, cost_p90_mm, cost_p99_mm, cost_max_mm,
      max_error_mm, num_exact, 100.0 * fraction_exact, exact_fit_tolerance_mm,
      frame_time_median_ms, tracking_time_median_ms, frame_time_p90_ms,
      frame_time_max_ms, tracking_frames_per_second, total_time_s,
      frames_per_second, message.c_str());
  return buffer;
}

std::vector<Observations> ObservationsFromMotion(
    const Skeleton& skeleton, const std::vector<Pose>& motion,
    const std::vector<int>& joints, double noise_r_max_mm, uint64_t seed) {
  Random random(seed);
  std::vector<Observations> observations;
  observations.reserve(motion.size());
  for (const Pose& pose : motion) {
    CHECK(pose.IsValidFor(skeleton));
    observations.push_back(
        SyntheticObservations(skeleton, pose, joints, noise_r_max_mm, &random));
  }
  return observations;
}

namespace {

// Per-joint and per-frame means of joint errors (mm) over frames.
class JointErrorAccumulator {
 public:
  explicit JointErrorAccumulator(int num_joints)
      : joint_sum_(num_joints, 0.0), joint_count_(num_joints, 0) {}

  void Add(int joint, double error_mm) {
    frame_errors_.push_back(error_mm);
    joint_sum_[joint] += error_mm;
    ++joint_count_[joint];
    report_.max_mm = std::max(report_.max_mm, error_mm);
  }

  void EndFrame() {
    double frame_sum = 0.0;
    for (double e : frame_errors_) frame_sum += e;
    total_sum_ += frame_sum;
    total_count_ += static_cast<int>(frame_errors_.size());
    report_.frame_mean_mm.push_back(
        frame_errors_.empty() ? 0.0 : frame_sum / frame_errors_.size());
    frame_errors_.clear();
  }

  JointErrorReport Finish() {
    report_.num_frames = static_cast<int>(report_.frame_mean_mm.size());
    report_.mean_mm = total_count_ > 0 ? total_sum_ / total_count_ : 0.0;
    report_.joint_mean_mm.assign(joint_sum_.size(), 0.0);
    for (size_t j = 0; j < joint_sum_.size(); ++j) {
      if (joint_count_[j] > 0) {
        report_.joint_mean_mm[j] = joint_sum_[j] / joint_count_[j];
      }
    }
    report_.median_frame_mean_mm = Median(report_.frame_mean_mm);
    return report_;
  }

 private:
  std::vector<double> joint_sum_;
  std::vector<int> joint_count_;
  std::vector<double> frame_errors_;  // Of the current frame.
  double total_sum_ = 0.0;
  int total_count_ = 0;
  JointErrorReport report_;
};

}  // namespace

JointErrorReport CompareJointPositions(const Skeleton& skeleton,
                                       const std::vector<Pose>& solved,
                                       const std::vector<Pose>& recorded) {
  CHECK_EQ(solved.size(), recorded.size());
  JointErrorAccumulator errors(skeleton.num_joints());
  for (size_t f = 0; f < solved.size(); ++f) {
    CHECK(solved[f].IsValidFor(skeleton));
    CHECK(recorded[f].IsValidFor(skeleton));
    const std::vector<Eigen::Vector3d> x = JointPositions(skeleton, solved[f]);
    const std::vector<Eigen::Vector3d> y =
        JointPositions(skeleton, recorded[f]);
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      errors.Add(j, (x[j] - y[j]).norm());
    }
    errors.EndFrame();
  }
  return errors.Finish();
}

JointErrorReport CompareToObservations(
    const Skeleton& skeleton, const std::vector<Pose>& solved,
    const std::vector<Observations>& observations) {
  CHECK_EQ(solved.size(), observations.size());
  JointErrorAccumulator errors(skeleton.num_joints());
  for (size_t f = 0; f < solved.size(); ++f) {
    CHECK(solved[f].IsValidFor(skeleton));
    const std::vector<Eigen::Vector3d> x = JointPositions(skeleton, solved[f]);
    for (const JointObservation& o : observations[f].joints) {
      errors.Add(o.joint, (x[o.joint] - o.position).norm());
    }
    errors.EndFrame();
  }
  return errors.Finish();
}

}  // namespace ceres_ik
