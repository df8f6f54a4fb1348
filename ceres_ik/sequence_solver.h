// Sequences of observations: tracking with warm starts, SDP-IK where the
// warm start is not trusted, and motion-capture data turned into
// observations (issue 5, items 3 and 4; docs/sequences.md).
//
//   ceres_ik::SequenceSolver::Options options;
//   options.num_threads = 2;
//   std::vector<ceres_ik::SequenceSolver::FrameReport> frames;
//   ceres_ik::SequenceSolver::Summary summary;
//   ceres_ik::SequenceSolver::Solve(options, skeleton, observations, &frames,
//                                   &summary);
//   std::cout << summary.BriefReport() << "\n";
//
// The schedule. The frames are split into chunks of `chunk_size`
// consecutive frames (0: one chunk). Within a chunk frames are solved in
// order:
//
//   * the chunk's first frame by SDP-IK (SdpIkProblem, sdp_ik_problem.h):
//     initialisation-free, certified when the relaxation is tight;
//   * every other frame by the local solver warm-started from the previous
//     frame's pose (LocalIkSolver::Solve). By default (local.hard_limits)
//     the pose satisfies the limits exactly: LM on eq. (16)'s penalty
//     first, and where that ends outside the limits, a polish with the
//     angles bounded from the pose moved into them (as SDP-IK refines);
//     with local.hard_limits = false only the penalty, the paper's local
//     IK, and tracked poses may leave the limits;
//   * a warm-started frame whose cost (15) exceeds the reseed threshold
//
//       tau = reseed_absolute_mm                   if m <= reseed_absolute_mm
//       tau = reseed_median_factor * m             otherwise
//
//     with m the median cost (15) of the last `reseed_median_window` frames
//     of the chunk, is solved again by SDP-IK and the lower-cost pose kept
//     (so a reseed never makes a frame worse). Exact data (m within the
//     floor) reseeds every frame above the floor, so a track that drifts
//     slowly out of the exact fit cannot lift the median term over it;
//     noisy data reseeds on jumps relative to its median;
//   * with sdp_every_frame, every frame is solved by SDP-IK (its SDP warm
//     start still carries from frame to frame within the chunk).
//
// Chunks share nothing (each has its own SdpIkProblem), so `num_threads`
// threads solve chunks in parallel. The result depends on `chunk_size` but
// not on `num_threads`: the same options give the same poses, bit for bit,
// on 1 or N threads (tested). A chunk costs one extra SDP-IK solve, so
// short chunks trade SDP time for parallelism; with SDP-IK at a few ms the
// default of 256 frames costs < 1% of a tracking run.
#ifndef CERES_IK_SEQUENCE_SOLVER_H_
#define CERES_IK_SEQUENCE_SOLVER_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ceres_ik/local_ik.h"
#include "ceres_ik/observations.h"
#include "ceres_ik/pose.h"
#include "ceres_ik/sdp_ik_problem.h"
#include "ceres_ik/skeleton.h"

namespace ceres_ik {

// Which solver produced a frame's pose.
enum class SequenceMethod {
  kSdpIk,     // SdpIkProblem (first frame of a chunk, or sdp_every_frame).
  kTracking,  // Local solver warm-started from the previous frame.
  kReseeded,  // Tracking cost above the threshold; SDP-IK ran as well and
              // the lower-cost pose was kept (see FrameReport::method_used).
};
const char* SequenceMethodToString(SequenceMethod method);
// Accepts "sdp_ik", "tracking", "reseeded".
bool SequenceMethodFromString(const std::string& text, SequenceMethod* method);

// What can be said of a frame's pose.
enum class FrameStatus {
  kCertified,     // SDP-IK certified it globally optimal (gap within tol.).
  kNotCertified,  // SDP-IK ran but could not certify it.
  kWarmStarted,   // The warm-started local solve: a local minimum only.
  kFailure,       // No usable pose (invalid observations); see message.
};
const char* FrameStatusToString(FrameStatus status);
// Accepts "certified", "not_certified", "warm_started", "failure".
bool FrameStatusFromString(const std::string& text, FrameStatus* status);

class SequenceSolver {
 public:
  struct Options {
    Options();
    // The warm-started tracking solve. The constructor sets max_iterations
    // = 50 and keeps hard_limits = true (see the file comment); num_starts
    // is unused (only Solve runs).
    LocalIkSolver::Options local;
    // SDP-IK (first frame of every chunk, reseeds, sdp_every_frame).
    SdpIkProblem::Options sdp;
    // Solve every frame with SDP-IK instead of tracking.
    bool sdp_every_frame = false;
    // Reseed threshold tau (see the file comment and ReseedThreshold):
    // absolute floor (mm, >= 0), factor on the running median (>= 1) and
    // the median's window (frames, >= 1). tau = +inf (never reseed) if
    // reseed_absolute_mm is infinite.
    double reseed_absolute_mm = 0.1;
    double reseed_median_factor = 3.0;
    int reseed_median_window = 32;
    // Frames per independent chunk (>= 0; 0: the whole sequence is one
    // chunk). The results depend on it, not on num_threads.
    int chunk_size = 256;
    // Threads solving chunks in parallel (>= 1). Each solve inside uses one.
    int num_threads = 1;
    // A frame whose largest per-joint error is <= this counts as an exact
    // fit in the summary (mm, >= 0): every target within it, not the RMS.
    double exact_fit_tolerance_mm = 0.1;

    bool IsValid(std::string* error) const;
  };

  // One solved frame.
  struct FrameReport {
    int frame = 0;  // Index into the observation sequence.
    Pose pose;
    double cost_mm = -1.0;  // Eq. (15) of `pose`; -1 on failure.
    // Largest ||x_j - y_j|| over the frame's observed joints (mm); -1 on
    // failure.
    double max_error_mm = -1.0;
    FrameStatus status = FrameStatus::kFailure;
    SequenceMethod method = SequenceMethod::kSdpIk;
    // The solver whose pose was kept: kSdpIk or kTracking (differs from
    // `method` only for kReseeded frames).
    SequenceMethod method_used = SequenceMethod::kSdpIk;
    // Cost (15) of the warm-started solve (-1 if none ran) and the reseed
    // threshold it was compared with (mm; +inf if none).
    double tracking_cost_mm = -1.0;
    double reseed_threshold_mm = -1.0;
    // SDP-IK's gap f - d (mm^2) when it ran, else -1.
    double gap_mm2 = -1.0;
    int chunk = 0;
    double time_ms = 0.0;  // Wall time of this frame (all solves).
    std::string message;   // Why a frame failed or was not certified.
  };

  // Reported after each frame (from the worker that solved it, serialised
  // by a mutex, in completion order).
  struct Progress {
    int frames_done = 0;
    int num_frames = 0;
    double elapsed_s = 0.0;
  };
  using ProgressCallback = std::function<void(const Progress&)>;

  struct Summary {
    int num_frames = 0;
    int num_failed = 0;
    // Frames by method (sum = num_frames) and reseeds that kept SDP-IK.
    int num_sdp_ik = 0;
    int num_tracking = 0;
    int num_reseeded = 0;
    int num_reseeds_improved = 0;
    int num_certified = 0;
    int num_chunks = 0;
    int num_threads = 1;
    // Distribution of cost (15) over the solved frames (mm); -1 if none.
    double cost_mean_mm = -1.0;
    double cost_median_mm = -1.0;
    double cost_p90_mm = -1.0;
    double cost_p99_mm = -1.0;
    double cost_max_mm = -1.0;
    // Largest per-joint error over all solved frames (mm); -1 if none.
    double max_error_mm = -1.0;
    double exact_fit_tolerance_mm = 0.0;
    int num_exact = 0;  // max_error_mm of the frame <= exact_fit_tolerance_mm.
    double fraction_exact = 0.0;  // num_exact / num_frames.
    // Per-frame wall time (ms): median, p90 and max; and of tracked frames
    // only.
    double frame_time_median_ms = 0.0;
    double frame_time_p90_ms = 0.0;
    double frame_time_max_ms = 0.0;
    double tracking_time_median_ms = 0.0;
    // Tracked frames per second of solve time (num_tracking over the sum of
    // their frame times): the tracking rate without the SDP-IK frames.
    double tracking_frames_per_second = 0.0;
    // Whole run (wall) and the rate it gives.
    double total_time_s = 0.0;
    double frames_per_second = 0.0;
    std::string message = "not solved";

    std::string BriefReport() const;
    std::string FullReport() const;
    // Every frame has a pose.
    bool IsSolutionUsable() const { return num_frames > 0 && num_failed == 0; }
  };

  // tau of the file comment for the costs (15) of the chunk's recent frames
  // (at most reseed_median_window of them; none: the floor).
  static double ReseedThreshold(const Options& options,
                                const std::vector<double>& recent_costs_mm);

  // Solves every frame of `observations` (each valid for `skeleton`).
  // `frames` gets one report per frame, in order. Invalid options: no
  // frames, summary->message says why. A frame with invalid observations is
  // reported kFailure and the next frame of its chunk starts with SDP-IK.
  static void Solve(const Options& options, const Skeleton& skeleton,
                    const std::vector<Observations>& observations,
                    std::vector<FrameReport>* frames, Summary* summary,
                    const ProgressCallback& progress = ProgressCallback());
};

// ---- Motion capture data as observations ---------------------------------

// Observations of `joints` at the FK positions of every pose of `motion`,
// each displaced by the Sec. 5.3 noise (SyntheticObservations, synthetic.h)
// of radius noise_r_max_mm; one Random(seed) runs over the frames in order,
// so the result depends on the seed only.
std::vector<Observations> ObservationsFromMotion(
    const Skeleton& skeleton, const std::vector<Pose>& motion,
    const std::vector<int>& joints, double noise_r_max_mm, uint64_t seed);

// Recovered joint positions against recorded ones: per frame and joint,
// e = || x_j(solved) - x_j(recorded) || (mm), over every joint of the
// skeleton (observed or not).
struct JointErrorReport {
  int num_frames = 0;
  double mean_mm = 0.0;               // Mean of e over frames and joints.
  double max_mm = 0.0;                // Largest e.
  double median_frame_mean_mm = 0.0;  // Median over frames of the frame mean.
  std::vector<double> frame_mean_mm;  // Per frame: mean over joints.
  std::vector<double> joint_mean_mm;  // Per joint: mean over frames.
};
// `solved` and `recorded` have the same length; each pose valid (CHECK).
JointErrorReport CompareJointPositions(const Skeleton& skeleton,
                                       const std::vector<Pose>& solved,
                                       const std::vector<Pose>& recorded);
// The same against observed positions (e.g. real keypoints): per frame the
// mean over its observed joints of || x_j(solved) - y_j ||; joint_mean_mm
// averages each joint over the frames that observe it.
JointErrorReport CompareToObservations(
    const Skeleton& skeleton, const std::vector<Pose>& solved,
    const std::vector<Observations>& observations);

}  // namespace ceres_ik

#endif  // CERES_IK_SEQUENCE_SOLVER_H_
