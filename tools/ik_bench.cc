// ik_bench: the paper's experiments (Sec. 5) and the issue-4 comparisons in
// one run. For every setting (skeleton x observed set x noise) it draws N
// seeded poses, solves each with SDP-IK and with K random local starts per
// Ceres method, and prints a summary table; optionally a per-run CSV, box
// plots like Fig. 3-5 (SVG), and csdp on the same exported SDPs for timing.
//
//   ik_bench                                  # hand+body, all+end, 0+noise
//   ik_bench --poses=20 --skeletons=hand --noise=0 --local_methods=lm,lbfgs
//   ik_bench --csv=runs.csv --svg_prefix=plots/ --csdp_poses=10
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "ceres_ik/internal/stopwatch.h"
#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/local_ik.h"
#include "ceres_ik/sdp_ik_problem.h"
#include "ceres_ik/sequence_solver.h"
#include "ceres_ik/synthetic.h"
#include "gflags/gflags.h"
#include "glog/logging.h"
#include "sdp/csdp.h"
#include "sdp/sdpa_io.h"
#include "tools/sdp_ik_flags.h"
#include "tools/svg.h"

DEFINE_string(skeletons, "hand,body",
              "Comma list of skeletons: hand, body, or paths to JSON files.");
DEFINE_string(data_dir, "data", "Folder of hand.json and body.json.");
DEFINE_string(observe, "all,end", "Comma list of observed sets: all, end.");
DEFINE_string(noise, "0,paper",
              "Comma list of noise levels r_max: 0, paper (10 mm hand, 100 mm "
              "body as Sec. 5.3) or a number in mm.");
DEFINE_int32(poses, 100, "Poses per setting.");
DEFINE_int32(starts, 20, "Random local starts per pose and method.");
DEFINE_string(local_methods, "lm",
              "Comma list of Ceres methods for the local runs: lm, dogleg, "
              "steepest_descent, ncg, lbfgs, bfgs.");
DEFINE_string(methods, "sdp_ik,local", "Comma list: sdp_ik, local.");
DEFINE_int64(seed, 1, "Seed of every pose and start.");
DEFINE_double(exact_hand_mm, 0.01, "Exact-fit threshold, hand (mm).");
DEFINE_double(exact_body_mm, 0.1, "Exact-fit threshold, body and others.");
DEFINE_string(csv, "", "Write every run (pose, method, start) to this CSV.");
DEFINE_string(svg_prefix, "",
              "Write one box plot per setting to <prefix><setting>.svg.");
DEFINE_int32(csdp_poses, 0,
             "Also run csdp on the exported SDP of the first N poses of "
             "each setting and report both times (needs csdp on PATH).");
DEFINE_string(limits, "constraint",
              "Joint limits of the local runs and of tracking: constraint "
              "(angles bounded, lm/dogleg only: every cost is a valid "
              "pose's, the fair reference for SDP-IK and its certificate) "
              "or penalty (the paper's baseline, eq. (16), whose penalty "
              "lets noisy fits leave the limits, by up to ~250 degrees on "
              "the body, so its costs are not costs of valid poses).");
DEFINE_int32(tracking_frames, 0,
             "Also track a smooth noise-free motion of about this many frames "
             "per skeleton and observed set (SequenceSolver, one chunk: "
             "SDP-IK on frame 0, warm starts after) and print the tracked "
             "frames/s (median of --tracking_runs) and the exact-fit rate.");
DEFINE_int32(tracking_runs, 5, "Runs per tracking measurement.");
DEFINE_int32(report_pose, -1,
             "Print SDP-IK's FullReport of this pose (0-based) to stderr.");

namespace ceres_ik {
namespace {

using internal::MillisecondsSince;

using Clock = std::chrono::steady_clock;

std::vector<std::string> Split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double index = p * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(index));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (index - lo) * (v[hi] - v[lo]);
}
double Median(const std::vector<double>& v) { return Percentile(v, 0.5); }

struct Setting {
  std::string skeleton_name;
  const Skeleton* skeleton = nullptr;
  ObservedSet set = ObservedSet::kAll;
  double noise_mm = 0.0;
  double exact_mm = 0.01;
  std::string Name() const {
    char buffer[128];
    std::snprintf(buffer, sizeof(buffer), "%s_%s_noise%g",
                  skeleton_name.c_str(), ObservedSetToString(set), noise_mm);
    return buffer;
  }
};

struct LocalRun {
  LocalMethod method;
  std::vector<LocalIkSolver::StartReport> starts;
};

struct PoseResult {
  bool has_sdp = false;
  double total_weight = 0.0;  // Of the observations: f = W cost^2.
  SdpIkProblem::Summary sdp;
  std::vector<LocalRun> local;
  // csdp on the exported SDP (when run).
  double csdp_ms = -1.0;
  double csdp_value = std::numeric_limits<double>::quiet_NaN();
};

// Runs csdp on the exported `file`; `ms` is its wall time and `value` the
// optimum of our minimisation (WriteSdpa negates the objective, so csdp
// prints the negated value, docs/sdp_solver.md).
bool RunCsdp(const std::string& file, double* ms, double* value) {
  const sdp::CsdpRun run = sdp::RunCsdp(file);
  *ms = run.wall_ms;
  *value = -run.primal_objective;
  return run.ok;
}

// The best cost over the first k starts, and their total time.
void BestOfK(const std::vector<LocalIkSolver::StartReport>& starts, int k,
             double* best, double* time_ms) {
  *best = std::numeric_limits<double>::infinity();
  *time_ms = 0.0;
  for (int s = 0; s < k && s < static_cast<int>(starts.size()); ++s) {
    *best = std::min(*best, starts[s].cost_mm);
    *time_ms += starts[s].time_ms;
  }
}

// Issue 5's tracking rate on synthetic data: a smooth motion through 21
// random keys (RandomPose, within the limits), observed exactly.
void RunTracking(const Setting& setting) {
  const Skeleton& skeleton = *setting.skeleton;
  Random random(static_cast<uint64_t>(FLAGS_seed) * 7919ULL + 17ULL);
  const int keys = 21;
  const int per_key = std::max(1, FLAGS_tracking_frames / (keys - 1));
  const std::vector<Pose> motion =
      SmoothRandomMotion(skeleton, RandomPoseOptions(), keys, per_key, &random);
  const std::vector<Observations> observations = ObservationsFromMotion(
      skeleton, motion, SelectObservedJoints(skeleton, setting.set), 0.0,
      static_cast<uint64_t>(FLAGS_seed));
  SequenceSolver::Options options;
  options.chunk_size = 0;  // One chunk: SDP-IK on frame 0 only.
  options.exact_fit_tolerance_mm = setting.exact_mm;
  // Reseed (SDP-IK) where tracking misses the setting's exact fit, not only
  // above the default 0.1 mm floor (the hand's exact fit is 0.01 mm).
  options.reseed_absolute_mm = setting.exact_mm;
  options.local.hard_limits = FLAGS_limits == "constraint";
  std::vector<double> rates;
  SequenceSolver::Summary summary;
  int outside = 0;
  double max_violation_rad = 0.0;
  for (int run = 0; run < FLAGS_tracking_runs; ++run) {
    std::vector<SequenceSolver::FrameReport> frames;
    SequenceSolver::Solve(options, skeleton, observations, &frames, &summary);
    rates.push_back(summary.tracking_frames_per_second);
    outside = 0;
    for (const SequenceSolver::FrameReport& f : frames) {
      const double v = MaxLimitViolation(skeleton, f.pose);
      max_violation_rad = std::max(max_violation_rad, v);
      // 1e-6 deg: far below a joint's accuracy, far above round-off.
      if (v * 180.0 / M_PI > 1e-6) ++outside;
    }
  }
  std::sort(rates.begin(), rates.end());
  std::printf(
      "Tracking %s: %d frames, %.0f tracked frames/s of solve time (median "
      "of %d runs, range %.0f-%.0f), %d/%d frames <= %g mm (%d SDP-IK, %d "
      "reseeded), cost median %.3g max %.3g mm, %d frames outside the "
      "limits (max %.3g deg), limits %s\n",
      setting.Name().c_str(), summary.num_frames, Median(rates),
      static_cast<int>(rates.size()), rates.front(), rates.back(),
      summary.num_exact, summary.num_frames, setting.exact_mm,
      summary.num_sdp_ik, summary.num_reseeded, summary.cost_median_mm,
      summary.cost_max_mm, outside, max_violation_rad * 180.0 / M_PI,
      FLAGS_limits == "constraint" ? "as bounds" : "as the eq. (16) penalty");
}

// How many poses fit exactly (<= exact_mm) with the best of the first k
// starts of the first local method; `times` gets each pose's total time of
// those k starts.
int CountExactBestOfK(const std::vector<PoseResult>& results, int k,
                      double exact_mm, std::vector<double>* times) {
  int exact = 0;
  times->clear();
  for (const PoseResult& r : results) {
    double best = 0.0, time = 0.0;
    BestOfK(r.local[0].starts, k, &best, &time);
    if (best <= exact_mm) ++exact;
    times->push_back(time);
  }
  return exact;
}

// The local runs' treatment of the joint limits, as the report names it.
const char* LocalBaseline() {
  return FLAGS_limits == "constraint"
             ? "with the limits as bounds"
             : "with the eq. (16) penalty (--limits=penalty: limits may be "
               "violated)";
}

int Run() {
  // ---- Settings. ---------------------------------------------------------
  std::vector<std::unique_ptr<Skeleton>> skeletons;
  std::vector<std::string> skeleton_names;
  for (const std::string& name : Split(FLAGS_skeletons)) {
    const bool is_path = name.find('/') != std::string::npos ||
                         name.find(".json") != std::string::npos;
    const std::string path =
        is_path ? name : FLAGS_data_dir + "/" + name + ".json";
    auto skeleton = std::make_unique<Skeleton>();
    std::string error;
    if (!LoadSkeletonJson(path, skeleton.get(), &error)) {
      std::fprintf(stderr, "ik_bench: %s\n", error.c_str());
      return 1;
    }
    skeleton_names.push_back(is_path ? skeleton->name() : name);
    skeletons.push_back(std::move(skeleton));
  }
  std::vector<LocalMethod> local_methods;
  for (const std::string& m : Split(FLAGS_local_methods)) {
    LocalMethod method;
    if (!LocalMethodFromString(m, &method)) {
      std::fprintf(stderr, "ik_bench: --local_methods: unknown method '%s'\n",
                   m.c_str());
      return 1;
    }
    if (FLAGS_limits == "constraint" &&
        method != LocalMethod::kLevenbergMarquardt &&
        method != LocalMethod::kDogleg) {
      std::fprintf(stderr,
                   "ik_bench: --local_methods=%s cannot bound the angles "
                   "(Ceres' line search takes no bounds): add "
                   "--limits=penalty for the paper's eq. (16) baseline\n",
                   m.c_str());
      return 1;
    }
    local_methods.push_back(method);
  }
  bool run_sdp = false, run_local = false;
  for (const std::string& m : Split(FLAGS_methods)) {
    if (m == "sdp_ik") {
      run_sdp = true;
    } else if (m == "local") {
      run_local = true;
    } else {
      std::fprintf(stderr, "ik_bench: --methods: unknown method '%s'\n",
                   m.c_str());
      return 1;
    }
  }
  if (FLAGS_poses < 1 || FLAGS_starts < 1) {
    std::fprintf(stderr, "ik_bench: --poses and --starts must be >= 1\n");
    return 1;
  }
  // A NaN threshold would count no fit as exact (every comparison fails)
  // and a negative count would silently skip a measurement.
  for (const auto& [name, value] :
       {std::pair<const char*, double>{"exact_hand_mm", FLAGS_exact_hand_mm},
        {"exact_body_mm", FLAGS_exact_body_mm}}) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      std::fprintf(stderr, "ik_bench: --%s must be finite and > 0 (got %g)\n",
                   name, value);
      return 1;
    }
  }
  if (FLAGS_limits != "constraint" && FLAGS_limits != "penalty") {
    std::fprintf(stderr,
                 "ik_bench: --limits must be constraint or penalty (got "
                 "'%s')\n",
                 FLAGS_limits.c_str());
    return 1;
  }
  if (FLAGS_csdp_poses < 0 || FLAGS_tracking_frames < 0 ||
      FLAGS_tracking_runs < 1 || FLAGS_report_pose < -1) {
    std::fprintf(stderr,
                 "ik_bench: --csdp_poses and --tracking_frames must be >= 0, "
                 "--tracking_runs >= 1, --report_pose >= -1\n");
    return 1;
  }
  SdpIkProblem::Options flag_options;
  std::string flag_error;
  if (!ApplySdpIkFlags(&flag_options, &flag_error)) {
    std::fprintf(stderr, "ik_bench: %s\n", flag_error.c_str());
    return 1;
  }
  std::vector<Setting> settings;
  for (size_t k = 0; k < skeletons.size(); ++k) {
    const bool is_hand = skeleton_names[k] == "hand";
    for (const std::string& o : Split(FLAGS_observe)) {
      ObservedSet set;
      if (!ObservedSetFromString(o, &set)) {
        std::fprintf(stderr, "ik_bench: --observe: unknown set '%s'\n",
                     o.c_str());
        return 1;
      }
      for (const std::string& n : Split(FLAGS_noise)) {
        Setting s;
        s.skeleton_name = skeleton_names[k];
        s.skeleton = skeletons[k].get();
        s.set = set;
        if (n == "paper") {
          s.noise_mm = is_hand ? 10.0 : 100.0;
        } else {
          char* end = nullptr;
          s.noise_mm = std::strtod(n.c_str(), &end);
          if (end == n.c_str() || *end != '\0' || !(s.noise_mm >= 0.0)) {
            std::fprintf(stderr, "ik_bench: --noise: bad value '%s'\n",
                         n.c_str());
            return 1;
          }
        }
        s.exact_mm = is_hand ? FLAGS_exact_hand_mm : FLAGS_exact_body_mm;
        settings.push_back(s);
      }
    }
  }

  std::ofstream csv;
  if (!FLAGS_csv.empty()) {
    csv.open(FLAGS_csv);
    if (!csv) {
      std::fprintf(stderr, "ik_bench: %s: cannot open for writing\n",
                   FLAGS_csv.c_str());
      return 1;
    }
    csv << "setting,skeleton,observe,noise_mm,pose,method,start,cost_mm,"
           "normalised_cost_mm,time_ms,certified,lower_bound_mm2,f_mm2\n";
  }
  const std::string tmp_sdpa =
      std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") +
      "/ik_bench_" + std::to_string(getpid()) + ".dat-s";

  for (size_t si = 0; si < settings.size(); ++si) {
    const Setting& setting = settings[si];
    const Skeleton& skeleton = *setting.skeleton;
    SdpIkProblem::Options sdp_options = flag_options;
    // Poses are independent: no warm start between them.
    sdp_options.warm_start = false;
    SdpIkProblem sdp_ik(&skeleton, sdp_options);
    std::vector<PoseResult> results(FLAGS_poses);
    const Clock::time_point setting_start = Clock::now();
    for (int p = 0; p < FLAGS_poses; ++p) {
      Random random(static_cast<uint64_t>(FLAGS_seed) * 1000003ULL +
                    si * 1009ULL + static_cast<uint64_t>(p));
      const Pose truth = RandomPose(skeleton, RandomPoseOptions(), &random);
      const Observations observations = SyntheticObservations(
          skeleton, truth, SelectObservedJoints(skeleton, setting.set),
          setting.noise_mm, &random);
      PoseResult& r = results[p];
      r.total_weight = observations.total_weight();
      if (run_sdp) {
        Pose pose;
        r.has_sdp = sdp_ik.Solve(observations, &pose, &r.sdp);
        if (p == FLAGS_report_pose) {
          std::fprintf(stderr, "%s pose %d\n%s", setting.Name().c_str(), p,
                       r.sdp.FullReport().c_str());
        }
        if (r.has_sdp && p < FLAGS_csdp_poses) {
          std::string error;
          if (sdp::WriteSdpa(sdp_ik.relaxation().problem(), tmp_sdpa, &error)) {
            RunCsdp(tmp_sdpa, &r.csdp_ms, &r.csdp_value);
          }
        }
      }
      if (run_local) {
        for (LocalMethod method : local_methods) {
          LocalIkSolver::Options options;
          options.method = method;
          options.num_starts = FLAGS_starts;
          options.seed = random.Next();
          options.exact_fit_tolerance_mm = setting.exact_mm;
          options.hard_limits = FLAGS_limits == "constraint";
          LocalIkSolver::Summary summary;
          Pose pose;
          LocalIkSolver::SolveFromRandomStarts(options, skeleton, observations,
                                               &pose, &summary);
          r.local.push_back({method, summary.starts});
        }
      }
      if ((p + 1) % 10 == 0 || p + 1 == FLAGS_poses) {
        std::fprintf(stderr, "ik_bench: %s: %d/%d poses, %.1f s\n",
                     setting.Name().c_str(), p + 1, FLAGS_poses,
                     MillisecondsSince(setting_start) / 1000.0);
      }
    }
    std::remove(tmp_sdpa.c_str());

    // ---- Reference for normalised costs (Sec. 5.3): best local start. --
    std::vector<double> reference(FLAGS_poses,
                                  std::numeric_limits<double>::infinity());
    for (int p = 0; p < FLAGS_poses; ++p) {
      for (const LocalRun& run : results[p].local) {
        for (const auto& s : run.starts) {
          reference[p] = std::min(reference[p], s.cost_mm);
        }
      }
    }
    const bool noisy = setting.noise_mm > 0.0;
    auto normalised = [&](int p, double cost) {
      return std::isfinite(reference[p])
                 ? cost - reference[p]
                 : std::numeric_limits<double>::quiet_NaN();
    };

    // ---- CSV. --------------------------------------------------------------
    if (csv) {
      for (int p = 0; p < FLAGS_poses; ++p) {
        const PoseResult& r = results[p];
        const std::string prefix =
            setting.Name() + "," + setting.skeleton_name + "," +
            ObservedSetToString(setting.set) + "," +
            std::to_string(setting.noise_mm) + "," + std::to_string(p) + ",";
        if (r.has_sdp) {
          csv << prefix << "sdp_ik,0," << r.sdp.cost_mm << ","
              << normalised(p, r.sdp.cost_mm) << "," << r.sdp.total_ms << ","
              << (r.sdp.certified ? 1 : 0) << "," << r.sdp.lower_bound_mm2
              << "," << r.sdp.objective_f_mm2 << "\n";
        }
        for (const LocalRun& run : r.local) {
          for (size_t s = 0; s < run.starts.size(); ++s) {
            csv << prefix << "local_" << LocalMethodToString(run.method) << ","
                << s << "," << run.starts[s].cost_mm << ","
                << normalised(p, run.starts[s].cost_mm) << ","
                << run.starts[s].time_ms << ",,,\n";
          }
        }
      }
    }

    // ---- Summary table. ------------------------------------------------
    std::printf("\n## %s (%d poses, %d starts, exact <= %g mm, local %s)\n\n",
                setting.Name().c_str(), FLAGS_poses, FLAGS_starts,
                setting.exact_mm, LocalBaseline());
    std::printf(
        "| method | median %s | p90 | max | exact fits | median ms | "
        "certified |\n|---|---|---|---|---|---|---|\n",
        noisy ? "normalised cost (mm)" : "cost (mm)");
    std::vector<BoxSeries> boxes;
    auto row = [&](const std::string& name, const std::vector<double>& cost,
                   const std::vector<double>& time, int exact, int runs,
                   const std::string& certified) {
      // Normalised costs need a local start per pose (the reference):
      // "n/a" rather than "nan" when --methods has none.
      const auto cell = [](double v) {
        char buf[32];
        if (!std::isfinite(v)) return std::string("n/a");
        std::snprintf(buf, sizeof(buf), "%.4g", v);
        return std::string(buf);
      };
      std::printf(
          "| %s | %s | %s | %s | %d/%d (%.1f%%) | %.3f | %s |\n", name.c_str(),
          cell(Median(cost)).c_str(), cell(Percentile(cost, 0.9)).c_str(),
          cell(cost.empty() ? NAN : *std::max_element(cost.begin(), cost.end()))
              .c_str(),
          exact, runs, runs > 0 ? 100.0 * exact / runs : 0.0, Median(time),
          certified.c_str());
      boxes.push_back({name, cost});
    };
    std::vector<double> sdp_total_ms, sdp_stage_ms;
    if (run_sdp) {
      std::vector<double> cost, time;
      int exact = 0, certified = 0, runs = 0;
      for (int p = 0; p < FLAGS_poses; ++p) {
        const PoseResult& r = results[p];
        if (!r.has_sdp) continue;
        ++runs;
        cost.push_back(noisy ? normalised(p, r.sdp.cost_mm) : r.sdp.cost_mm);
        time.push_back(r.sdp.total_ms);
        sdp_total_ms.push_back(r.sdp.total_ms);
        sdp_stage_ms.push_back(r.sdp.sdp_ms);
        if (r.sdp.cost_mm <= setting.exact_mm) ++exact;
        if (r.sdp.certified) ++certified;
      }
      row("sdp_ik", cost, time, exact, runs,
          std::to_string(certified) + "/" + std::to_string(runs));
    }
    for (size_t m = 0; m < local_methods.size() && run_local; ++m) {
      std::vector<double> cost, time;
      int exact = 0, runs = 0;
      for (int p = 0; p < FLAGS_poses; ++p) {
        for (const auto& s : results[p].local[m].starts) {
          ++runs;
          cost.push_back(noisy ? normalised(p, s.cost_mm) : s.cost_mm);
          time.push_back(s.time_ms);
          if (s.cost_mm <= setting.exact_mm) ++exact;
        }
      }
      row(std::string("local_") + LocalMethodToString(local_methods[m]) +
              " (every start)",
          cost, time, exact, runs, "-");
    }

    // ---- Best of K local starts vs SDP-IK. -----------------------------
    if (run_local) {
      std::printf(
          "\nBest of K %s starts %s per pose (the practical "
          "alternative):\n\n| K | exact-fit poses | median total ms "
          "|\n|---|---|---|\n",
          LocalMethodToString(local_methods[0]), LocalBaseline());
      for (int k : {1, 5, 20}) {
        if (k > FLAGS_starts) continue;
        std::vector<double> times;
        const int exact =
            CountExactBestOfK(results, k, setting.exact_mm, &times);
        std::printf("| %d | %d/%d | %.3f |\n", k, exact, FLAGS_poses,
                    Median(times));
      }
    }
    if (run_sdp) {
      std::printf("\nSDP-IK: median total %.3f ms, SDP stage %.3f ms\n",
                  Median(sdp_total_ms), Median(sdp_stage_ms));
    }
    if (run_sdp && run_local && !noisy) {
      // Issue 4: the smallest K whose best-of-K exact-fit rate reaches
      // SDP-IK's, and the median time it needs, against SDP-IK's time.
      int sdp_exact = 0;
      for (int p = 0; p < FLAGS_poses; ++p) {
        if (results[p].has_sdp && results[p].sdp.cost_mm <= setting.exact_mm) {
          ++sdp_exact;
        }
      }
      int needed = -1;
      std::vector<double> needed_times;
      for (int k = 1; k <= FLAGS_starts && needed < 0; ++k) {
        std::vector<double> times;
        if (CountExactBestOfK(results, k, setting.exact_mm, &times) >=
            sdp_exact) {
          needed = k;
          needed_times = times;
        }
      }
      if (needed > 0) {
        std::printf(
            "Multi-start needs K = %d %s starts %s to match SDP-IK's "
            "%d/%d exact fits: median %.3f ms vs SDP-IK %.3f ms "
            "(SDP-IK %s)\n",
            needed, LocalMethodToString(local_methods[0]), LocalBaseline(),
            sdp_exact, FLAGS_poses, Median(needed_times), Median(sdp_total_ms),
            Median(sdp_total_ms) < Median(needed_times) ? "faster" : "slower");
      } else {
        std::printf(
            "Multi-start: best of %d %s starts %s never reaches "
            "SDP-IK's %d/%d exact fits\n",
            FLAGS_starts, LocalMethodToString(local_methods[0]),
            LocalBaseline(), sdp_exact, FLAGS_poses);
      }
    }
    if (run_sdp && run_local) {
      // Noisy criterion (issue 4): within tol of the best of 20 starts.
      int within = 0, runs = 0, unsound = 0, certified = 0;
      for (int p = 0; p < FLAGS_poses; ++p) {
        const PoseResult& r = results[p];
        if (!r.has_sdp || !std::isfinite(reference[p])) continue;
        ++runs;
        if (r.sdp.cost_mm <= reference[p] + setting.exact_mm) ++within;
        if (r.sdp.certified) {
          ++certified;
          // A certificate is wrong if a local start found a lower f by
          // more than the tolerance the certificate claims.
          const double f_local = r.total_weight * reference[p] * reference[p];
          if (f_local < r.sdp.objective_f_mm2 - r.sdp.gap_tolerance_mm2) {
            ++unsound;
          }
        }
      }
      std::printf(
          "SDP-IK within %g mm of the best local start (%s) or better: "
          "%d/%d poses; certified %d, of which contradicted by a "
          "local start: %d\n",
          setting.exact_mm, LocalBaseline(), within, runs, certified, unsound);
    }
    if (run_sdp && FLAGS_csdp_poses > 0) {
      // Agreement only where the SDP ran to convergence: after an early stop
      // (docs/sdp_ik.md Sec. 3.1) or a limit its value is an iterate's, not
      // the relaxation's optimum.
      std::vector<double> ours, theirs;
      double worst = 0.0;
      int n = 0, converged = 0, early = 0;
      for (int p = 0; p < FLAGS_poses; ++p) {
        const PoseResult& r = results[p];
        if (r.csdp_ms < 0.0) continue;
        ++n;
        ours.push_back(r.sdp.sdp_ms);
        theirs.push_back(r.csdp_ms);
        if (r.sdp.sdp_early_stop_iterations >= 0) ++early;
        if (r.sdp.sdp_summary.termination_type !=
            sdp::TerminationType::kConvergence) {
          continue;
        }
        ++converged;
        worst = std::max(worst, std::fabs(r.sdp.sdp_objective - r.csdp_value) /
                                    std::max(1.0, std::fabs(r.csdp_value)));
      }
      if (n > 0) {
        std::printf(
            "csdp on the same %d exported SDPs: median %.3f ms "
            "(process included) vs sdp/ %.3f ms (SDP stage as run: %d "
            "stopped early on an exact fit): ratio %.2fx; sdp/ converged on "
            "%d, max |f_sdp - f_csdp| / max(1, |f_csdp|) over those = %.3g\n",
            n, Median(theirs), Median(ours), early,
            Median(theirs) / Median(ours), converged,
            converged > 0 ? worst : std::nan(""));
      } else {
        std::printf("csdp: not run (csdp missing or export failed)\n");
      }
    }
    if (!FLAGS_svg_prefix.empty()) {
      BoxPlotOptions options;
      options.title =
          setting.Name() + (noisy ? ": normalised cost (15)" : ": cost (15)");
      options.y_label = noisy ? "cost - best local cost (mm)" : "cost (mm)";
      options.log_scale = !noisy;
      std::string error;
      const std::string path = FLAGS_svg_prefix + setting.Name() + ".svg";
      if (!WriteTextFile(path, BoxPlotSvg(boxes, options), &error)) {
        std::fprintf(stderr, "ik_bench: %s\n", error.c_str());
        return 1;
      }
      std::printf("wrote %s\n", path.c_str());
    }
    if (FLAGS_tracking_frames > 0 && !noisy) RunTracking(setting);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace
}  // namespace ceres_ik

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "reproduces the paper's experiments; see docs/results.md");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);
  if (argc > 1) {
    std::fprintf(stderr, "ik_bench: unexpected argument '%s'\n", argv[1]);
    return 1;
  }
  return ceres_ik::Run();
}
