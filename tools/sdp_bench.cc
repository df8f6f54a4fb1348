// sdp_bench: runs sdp/ and csdp on the same SDPA files in one run, repeated,
// and prints the median times, their ratio and both objectives.
//
//   sdp_bench [--dir=../shared/sdplib] [--instances=mcp100,theta1]
//             [--repeats=5] [--csdp=csdp]
//   sdp_bench --files='/tmp/ik/*.dat-s' [--repeats=5]
//
// --files (a comma-separated list of glob patterns, expanded here, so quote
// it) prints one line per file and then one line per setting: files named
// SETTING_SEED.dat-s (e.g. hand_all_n10_3.dat-s, as ik_tool --export_sdpa
// writes them in docs/sdp_solver.md Sec. 7) are grouped by SETTING, with the
// median over the setting's files of the per-file median times, csdp / ours,
// the largest |f - f_csdp| / max(1, |f_csdp|), the largest rank of block 0,
// how many files converged and how many got a finite bound.
//
// Our time is the in-process solve (file already parsed; parse time in its
// own column). csdp's time is the wall time of the whole process (spawn,
// parse, solve, output to /dev/null); "csdp net" subtracts the median wall
// time of csdp on a trivial 1 x 1 problem, i.e. process start-up. Peak RSS:
// ours is this process's maximum resident set after the instance, csdp's is
// the child's (getrusage / wait4). The child's counts the pages it inherited
// at fork from this process (Linux), so it is at least this process's RSS at
// the spawn: an upper bound for csdp, exact only where it exceeds ours.
#include <dirent.h>
#include <fcntl.h>
#include <gflags/gflags.h>
#include <glob.h>
#include <glog/logging.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "sdp/csdp.h"
#include "sdp/sdpa_io.h"
#include "sdp/solver.h"
#include "tools/sdp_solver_flags.h"

DEFINE_string(dir, CERES_IK_SHARED_SDPLIB, "Folder with .dat-s files.");
DEFINE_string(instances, "", "Comma-separated names (default: all in --dir).");
DEFINE_int32(repeats, 5, "Runs per instance and solver; medians are printed.");
DEFINE_string(csdp, "csdp", "csdp executable (empty: skip csdp).");
DEFINE_string(files, "",
              "Comma-separated glob patterns of .dat-s files (quote them); "
              "replaces --dir/--instances and prints per-setting medians.");
namespace {

namespace sdp = ceres_ik::sdp;
using Clock = std::chrono::steady_clock;

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Runs `csdp file` (sdp/csdp.h); returns false if it could not run, else
// sets wall seconds, the printed primal objective and the child's peak RSS.
bool RunCsdp(const std::string& file, double* seconds, double* objective,
             long* rss_kb) {
  const sdp::CsdpRun run = sdp::RunCsdp(file, FLAGS_csdp);
  if (run.exit_code < 0) return false;
  *seconds = run.wall_ms * 1e-3;
  *objective = run.ok ? run.primal_objective : NAN;
  *rss_kb = run.peak_rss_kb;
  return true;
}

std::vector<std::string> ListInstances() {
  std::vector<std::string> names;
  if (!FLAGS_instances.empty()) {
    std::stringstream ss(FLAGS_instances);
    std::string s;
    while (std::getline(ss, s, ',')) names.push_back(s);
    return names;
  }
  if (DIR* d = opendir(FLAGS_dir.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string f = e->d_name;
      const std::string ext = ".dat-s";
      if (f.size() > ext.size() &&
          f.compare(f.size() - ext.size(), ext.size(), ext) == 0)
        names.push_back(f.substr(0, f.size() - ext.size()));
    }
    closedir(d);
  }
  std::sort(names.begin(), names.end());
  return names;
}

// The solver options of every solve: the flags, validated once in main.
sdp::Solver::Options& BenchOptions() {
  static sdp::Solver::Options options;
  return options;
}

// RunCsdp --repeats times (none without --csdp), appending the wall
// seconds to `seconds`; `objective` and `rss_kb` are the last run's (NaN and
// 0 without runs). False if csdp could not run.
bool RepeatCsdp(const std::string& file, std::vector<double>* seconds,
                double* objective, long* rss_kb) {
  *objective = NAN;
  *rss_kb = 0;
  for (int r = 0; !FLAGS_csdp.empty() && r < FLAGS_repeats; ++r) {
    double s;
    if (!RunCsdp(file, &s, objective, rss_kb)) return false;
    seconds->push_back(s);
  }
  return true;
}

// One cold-started solve with BenchOptions(); returns its total seconds.
double SolveColdSeconds(const sdp::Problem& problem,
                        sdp::Solver::Summary* summary) {
  sdp::Solution solution;
  sdp::Solver::Solve(BenchOptions(), problem, &solution, summary);
  return summary->total_time_seconds;
}

std::vector<std::string> ExpandFiles() {
  std::vector<std::string> files;
  std::stringstream ss(FLAGS_files);
  std::string pattern;
  while (std::getline(ss, pattern, ',')) {
    glob_t g;
    if (glob(pattern.c_str(), 0, nullptr, &g) == 0) {
      for (size_t i = 0; i < g.gl_pathc; ++i) files.push_back(g.gl_pathv[i]);
    }
    globfree(&g);
  }
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  return files;
}

// hand_all_n10_3.dat-s -> hand_all_n10.
std::string SettingOf(const std::string& path) {
  std::string base = path.substr(path.find_last_of('/') + 1);
  const size_t dot = base.find(".dat-s");
  if (dot != std::string::npos) base = base.substr(0, dot);
  const size_t us = base.find_last_of('_');
  if (us != std::string::npos && us + 1 < base.size() &&
      base.find_first_not_of("0123456789", us + 1) == std::string::npos) {
    base = base.substr(0, us);
  }
  return base;
}

struct FileResult {
  double ours_ms = 0.0, csdp_ms = 0.0, agreement = 0.0;
  int rank = 0;
  bool converged = false, bound_finite = false;
};

int RunFiles() {
  const std::vector<std::string> files = ExpandFiles();
  if (files.empty()) {
    std::cerr << "error: --files matched nothing\n";
    return 1;
  }
  std::map<std::string, std::vector<FileResult>> settings;
  std::cout << "repeats " << FLAGS_repeats << " (medians); agreement = |f - "
            << "f_csdp| / max(1, |f_csdp|)\n";
  std::cout << std::left << std::setw(28) << "file" << std::right
            << std::setw(16) << "sdp objective" << std::setw(16)
            << "csdp objective" << std::setw(11) << "agreement" << std::setw(8)
            << "ranks" << std::setw(16) << "termination" << std::setw(8)
            << "bound" << std::setw(10) << "sdp ms" << std::setw(10)
            << "csdp ms" << std::setw(9) << "ratio"
            << "\n";
  for (const std::string& file : files) {
    sdp::Problem problem;
    std::string error;
    if (!sdp::ReadSdpa(file, &problem, &error)) {
      std::cerr << "error: " << error << "\n";
      return 1;
    }
    std::vector<double> ours_t, csdp_t;
    sdp::Solver::Summary summary;
    for (int r = 0; r < FLAGS_repeats; ++r) {
      ours_t.push_back(SolveColdSeconds(problem, &summary));
    }
    double csdp_obj;
    long csdp_rss;
    if (!RepeatCsdp(file, &csdp_t, &csdp_obj, &csdp_rss)) return 1;
    FileResult res;
    res.ours_ms = Median(ours_t) * 1e3;
    res.csdp_ms = Median(csdp_t) * 1e3;
    res.agreement = std::fabs(summary.primal_objective - csdp_obj) /
                    std::max(1.0, std::fabs(csdp_obj));
    res.rank = summary.final_ranks.empty() ? 0 : summary.final_ranks[0];
    res.converged =
        summary.termination_type == sdp::TerminationType::kConvergence;
    res.bound_finite = std::isfinite(summary.dual_bound);
    settings[SettingOf(file)].push_back(res);
    std::ostringstream ranks;
    for (size_t k = 0; k < summary.final_ranks.size(); ++k)
      ranks << (k ? "," : "") << summary.final_ranks[k];
    const std::string base = file.substr(file.find_last_of('/') + 1);
    std::cout << std::left << std::setw(28) << base << std::right
              << std::setprecision(9) << std::setw(16)
              << summary.primal_objective << std::setw(16) << csdp_obj
              << std::scientific << std::setprecision(1) << std::setw(11)
              << res.agreement << std::fixed << std::setw(8) << ranks.str()
              << std::setw(16)
              << sdp::TerminationTypeToString(summary.termination_type)
              << std::setw(8) << (res.bound_finite ? "finite" : "inf")
              << std::setprecision(2) << std::setw(10) << res.ours_ms
              << std::setw(10) << res.csdp_ms << std::setw(9)
              << res.csdp_ms / res.ours_ms << std::endl;
  }
  std::cout << "\n"
            << std::left << std::setw(16) << "setting" << std::right
            << std::setw(6) << "files" << std::setw(10) << "sdp ms"
            << std::setw(10) << "csdp ms" << std::setw(9) << "ratio"
            << std::setw(14) << "max agreement" << std::setw(9) << "max rank"
            << std::setw(11) << "converged" << std::setw(14) << "finite bound"
            << "\n";
  for (const auto& kv : settings) {
    std::vector<double> o, c;
    double agree = 0.0;
    int rank = 0, conv = 0, fin = 0;
    for (const FileResult& r : kv.second) {
      o.push_back(r.ours_ms);
      c.push_back(r.csdp_ms);
      agree = std::max(agree, r.agreement);
      rank = std::max(rank, r.rank);
      conv += r.converged;
      fin += r.bound_finite;
    }
    const int n = static_cast<int>(kv.second.size());
    std::cout << std::left << std::setw(16) << kv.first << std::right
              << std::setw(6) << n << std::fixed << std::setprecision(2)
              << std::setw(10) << Median(o) << std::setw(10) << Median(c)
              << std::setw(9) << Median(c) / Median(o) << std::scientific
              << std::setprecision(1) << std::setw(14) << agree << std::fixed
              << std::setw(9) << rank << std::setw(11)
              << (std::to_string(conv) + "/" + std::to_string(n))
              << std::setw(14)
              << (std::to_string(fin) + "/" + std::to_string(n)) << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  {
    std::string error;
    if (!ceres_ik::ApplySdpSolverFlags(&BenchOptions(), &error)) {
      std::cerr << "error: " << error << "\n";
      return 1;
    }
  }
  // --repeats=0 printed medians of nothing (nan) and exited 0.
  if (FLAGS_repeats < 1) {
    std::cerr << "error: --repeats must be >= 1 (got " << FLAGS_repeats
              << ")\n";
    return 1;
  }
  if (!FLAGS_files.empty()) return RunFiles();
  const std::vector<std::string> names = ListInstances();
  if (names.empty()) {
    std::cerr << "error: no .dat-s files in " << FLAGS_dir << "\n";
    return 1;
  }
  // csdp start-up: a trivial problem.
  double csdp_startup = 0.0;
  const bool use_csdp = !FLAGS_csdp.empty();
  if (use_csdp) {
    const std::string tiny = "/tmp/sdp_bench_tiny.dat-s";
    std::ofstream(tiny) << "1\n1\n1\n1.0\n0 1 1 1 1.0\n1 1 1 1 1.0\n";
    std::vector<double> t;
    for (int r = 0; r < std::max(3, FLAGS_repeats); ++r) {
      double s, obj;
      long rss;
      if (!RunCsdp(tiny, &s, &obj, &rss)) {
        std::cerr << "error: cannot run " << FLAGS_csdp << "\n";
        return 1;
      }
      t.push_back(s);
    }
    csdp_startup = Median(t);
    std::remove(tiny.c_str());
  }
  std::cout << "repeats " << FLAGS_repeats << "; csdp start-up (median) "
            << std::fixed << std::setprecision(2) << csdp_startup * 1e3
            << " ms\n";
  std::cout << std::left << std::setw(10) << "instance" << std::right
            << std::setw(18) << "sdp objective" << std::setw(18)
            << "csdp objective" << std::setw(10) << "rel diff" << std::setw(8)
            << "ranks" << std::setw(16) << "termination" << std::setw(10)
            << "parse ms" << std::setw(10) << "sdp ms" << std::setw(10)
            << "csdp ms" << std::setw(11) << "csdp net" << std::setw(9)
            << "ratio" << std::setw(10) << "ratio net" << std::setw(11)
            << "sdp RSS MB" << std::setw(12) << "csdp RSS MB"
            << "\n";
  for (const std::string& name : names) {
    const std::string file = FLAGS_dir + "/" + name + ".dat-s";
    sdp::Problem problem;
    std::string error;
    std::vector<double> parse_t, ours_t, csdp_t;
    sdp::Solver::Summary summary;
    for (int r = 0; r < FLAGS_repeats; ++r) {
      const Clock::time_point t0 = Clock::now();
      if (!sdp::ReadSdpa(file, &problem, &error)) {
        std::cerr << "error: " << error << "\n";
        return 1;
      }
      parse_t.push_back(
          std::chrono::duration<double>(Clock::now() - t0).count());
      ours_t.push_back(SolveColdSeconds(problem, &summary));
    }
    struct rusage self;
    getrusage(RUSAGE_SELF, &self);
    double csdp_obj;
    long csdp_rss;
    if (!RepeatCsdp(file, &csdp_t, &csdp_obj, &csdp_rss)) return 1;
    std::ostringstream ranks;
    for (size_t k = 0; k < summary.final_ranks.size() && k < 2; ++k)
      ranks << (k ? "," : "") << summary.final_ranks[k];
    if (summary.final_ranks.size() > 2) ranks << ",..";
    const double ours = Median(ours_t), theirs = Median(csdp_t);
    std::cout << std::left << std::setw(10) << name << std::right
              << std::setprecision(8) << std::setw(18)
              << summary.primal_objective << std::setw(18) << csdp_obj
              << std::setprecision(1) << std::scientific << std::setw(10)
              << std::fabs(summary.primal_objective - csdp_obj) /
                     std::fabs(csdp_obj)
              << std::fixed << std::setw(8) << ranks.str() << std::setw(16)
              << sdp::TerminationTypeToString(summary.termination_type)
              << std::setprecision(2) << std::setw(10) << Median(parse_t) * 1e3
              << std::setw(10) << ours * 1e3 << std::setw(10) << theirs * 1e3
              << std::setw(11) << (theirs - csdp_startup) * 1e3 << std::setw(9)
              << theirs / ours << std::setw(10)
              << (theirs - csdp_startup) / (ours + Median(parse_t))
              << std::setw(11) << self.ru_maxrss / 1024.0 << std::setw(12)
              << csdp_rss / 1024.0 << std::endl;
  }
  return 0;
}
