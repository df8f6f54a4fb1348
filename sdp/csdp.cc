#include "sdp/csdp.h"

#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <vector>

extern char** environ;

namespace ceres_ik {
namespace sdp {
namespace {

// The number after `key` on a line of csdp's output, if present.
bool ParseAfter(const std::string& line, const std::string& key,
                double* value) {
  const size_t at = line.find(key);
  if (at == std::string::npos) return false;
  char* end = nullptr;
  const char* begin = line.c_str() + at + key.size();
  const double v = std::strtod(begin, &end);
  if (end == begin) return false;
  *value = v;
  return true;
}

}  // namespace

CsdpRun RunCsdp(const std::string& file, const std::string& executable) {
  CsdpRun run;
  char out_path[] = "/tmp/ceres_ik_csdpXXXXXX";
  const int fd = mkstemp(out_path);
  if (fd < 0) {
    run.message = "cannot create a temporary file for csdp's output";
    return run;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fd, 1);
  posix_spawn_file_actions_adddup2(&actions, fd, 2);
  std::vector<char*> argv = {const_cast<char*>(executable.c_str()),
                             const_cast<char*>(file.c_str()), nullptr};
  pid_t pid;
  const auto start = std::chrono::steady_clock::now();
  const int rc = posix_spawnp(&pid, executable.c_str(), &actions, nullptr,
                              argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    close(fd);
    unlink(out_path);
    run.message = "cannot start " + executable;
    return run;
  }
  int status = 0;
  struct rusage usage;
  wait4(pid, &status, 0, &usage);
  run.wall_ms = std::chrono::duration<double, std::milli>(
                    std::chrono::steady_clock::now() - start)
                    .count();
  run.peak_rss_kb = usage.ru_maxrss;
  close(fd);
  if (WIFEXITED(status)) run.exit_code = WEXITSTATUS(status);
  std::ifstream in(out_path);
  std::string line;
  bool primal = false, dual = false;
  while (std::getline(in, line)) {
    primal |=
        ParseAfter(line, "Primal objective value:", &run.primal_objective);
    dual |= ParseAfter(line, "Dual objective value:", &run.dual_objective);
  }
  unlink(out_path);
  run.ok = primal && dual && std::isfinite(run.primal_objective) &&
           std::isfinite(run.dual_objective);
  if (!run.ok) {
    run.message = executable + " " + file +
                  " printed no objective values (exit code " +
                  std::to_string(run.exit_code) + ")";
  }
  return run;
}

bool CsdpAvailable(const std::string& executable) {
  const char* path = std::getenv("PATH");
  if (executable.find('/') != std::string::npos) {
    return access(executable.c_str(), X_OK) == 0;
  }
  if (path == nullptr) return false;
  const std::string dirs(path);
  size_t begin = 0;
  while (begin <= dirs.size()) {
    size_t end = dirs.find(':', begin);
    if (end == std::string::npos) end = dirs.size();
    const std::string dir = dirs.substr(begin, end - begin);
    const std::string candidate = (dir.empty() ? "." : dir) + "/" + executable;
    if (access(candidate.c_str(), X_OK) == 0) return true;
    begin = end + 1;
  }
  return false;
}

}  // namespace sdp
}  // namespace ceres_ik
