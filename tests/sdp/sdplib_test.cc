// External parity: every SDPLIB instance in ../shared/sdplib/ against the
// published optimum in its README.md (to every digit the table gives) and
// against csdp run on the same file now. Skips with a reason when the folder
// or csdp is absent.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "sdp/sdpa_io.h"
#include "sdp/solver.h"

namespace ceres_ik {
namespace sdp {
namespace {

const std::string kDir = std::string(CERES_IK_SHARED_DIR) + "/sdplib";

struct TableEntry {
  std::string name;
  std::string value_text;  // as printed in the table, e.g. 2.261574e+02
  double value = 0.0;
};

// Rows "| name | m | n | value |" of README.md.
std::vector<TableEntry> ReadTable() {
  std::vector<TableEntry> out;
  std::ifstream in(kDir + "/README.md");
  std::string line;
  while (std::getline(in, line)) {
    if (line.size() < 2 || line[0] != '|') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    std::string cell;
    while (std::getline(ss, cell, '|')) {
      const size_t a = cell.find_first_not_of(' ');
      const size_t b = cell.find_last_not_of(' ');
      cells.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
    }
    if (cells.size() < 4) continue;
    char* end = nullptr;
    const double v = std::strtod(cells[3].c_str(), &end);
    if (end == cells[3].c_str() || *end != '\0') continue;  // header rows
    out.push_back({cells[0], cells[3], v});
  }
  return out;
}

// Half a unit in the last digit the table prints ("2.261574e+02" -> 5e-5).
double HalfUnitInLastPlace(const std::string& text) {
  const size_t e = text.find_first_of("eE");
  const std::string mant = text.substr(0, e);
  const int exponent =
      e == std::string::npos ? 0 : std::atoi(text.c_str() + e + 1);
  const size_t dot = mant.find('.');
  const int decimals =
      dot == std::string::npos ? 0 : static_cast<int>(mant.size() - dot - 1);
  return 0.5 * std::pow(10.0, exponent - decimals);
}

// v agrees with the table's text to every digit given: rounded (within half
// a unit in the last place) or truncated (|v| up to one unit beyond, same
// sign). SDPLIB's gpp100 entry -4.49435e+01 is such a truncation: the
// optimum lies in [-44.9435508, -44.9435499] (our feasible point and
// rigorous bound; csdp: primal -44.9435500, dual -44.9435510), 5.0e-5 to
// 5.1e-5 from -44.9435, i.e. just past half a unit.
::testing::AssertionResult MatchesTableDigits(double v, const TableEntry& t) {
  const double half_ulp = HalfUnitInLastPlace(t.value_text);
  const double d = std::fabs(v - t.value);
  const bool truncated = (v < 0) == (t.value < 0) &&
                         std::fabs(v) >= std::fabs(t.value) &&
                         std::fabs(v) - std::fabs(t.value) < 2.0 * half_ulp;
  if (d <= half_ulp || truncated) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << v << " differs from the table's " << t.value_text << " by " << d
         << " (half a unit in the last place: " << half_ulp << ")";
}

// Relative tolerance against csdp (issue 3): csdp's own accuracy differs by
// family (its primal-dual gap on hinf* is ~1e-5).
double CsdpTolerance(const std::string& name) {
  if (name.rfind("hinf", 0) == 0) return 1e-4;
  if (name.rfind("control", 0) == 0 || name.rfind("truss", 0) == 0 ||
      name == "arch0")
    return 1e-5;
  return 1e-6;
}

// Relative gap the solver must certify. hinf* have an unattained dual: the
// multipliers grow without bound as the gap closes (ours ~8e3 at a gap of
// 6e-6, SDPA's ~4e4), so no finite certificate reaches 1e-8, and csdp
// itself stops at a real relative gap of -8.2e-6 (hinf1) and -5.1e-6
// (hinf2, "partial success"). 1e-5 is that level; the rigorous bound and
// the objective are still checked against the table and csdp below.
double GapTolerance(const std::string& name) {
  if (name.rfind("hinf", 0) == 0) return 1e-5;
  return Solver::Options().gap_tolerance;
}

bool RunCsdp(const std::string& file, double* objective) {
  const std::string cmd = "csdp '" + file + "' 2>/dev/null";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  if (!pipe) return false;
  char buf[512];
  bool found = false;
  while (fgets(buf, sizeof(buf), pipe.get()) != nullptr) {
    const std::string line(buf);
    const std::string key = "Primal objective value:";
    const size_t pos = line.find(key);
    if (pos != std::string::npos) {
      *objective = std::strtod(line.c_str() + pos + key.size(), nullptr);
      found = true;
    }
  }
  return found;
}

bool HaveCsdp() { return std::system("command -v csdp > /dev/null 2>&1") == 0; }

// Instances the solver does not yet solve to tolerance (issue 3 stays open
// for them; docs/sdp_solver.md explains each). They are skipped with the
// reason printed, so CI stays green on what works; set
// CERES_IK_RUN_KNOWN_FAILING=1 to run them anyway.
const std::map<std::string, std::string>& KnownFailing() {
  static const std::map<std::string, std::string> known = {};
  return known;
}

class Sdplib : public testing::TestWithParam<std::string> {};

TEST_P(Sdplib, MatchesTableAndCsdp) {
  const std::string name = GetParam();
  if (name.empty())
    GTEST_SKIP() << kDir << "/README.md not found: no SDPLIB instances";
  const std::vector<TableEntry> table = ReadTable();
  const TableEntry* entry = nullptr;
  for (const TableEntry& t : table)
    if (t.name == name) entry = &t;
  ASSERT_NE(entry, nullptr);
  const std::string file = kDir + "/" + name + ".dat-s";
  if (!std::ifstream(file)) GTEST_SKIP() << file << " not found";
  const auto known = KnownFailing().find(name);
  const char* run_all = std::getenv("CERES_IK_RUN_KNOWN_FAILING");
  if (known != KnownFailing().end() &&
      (run_all == nullptr || std::string(run_all) != "1")) {
    GTEST_SKIP() << name << ": known not to converge yet (" << known->second
                 << "); set CERES_IK_RUN_KNOWN_FAILING=1 to run";
  }

  Problem problem;
  std::string error;
  ASSERT_TRUE(ReadSdpa(file, &problem, &error)) << error;
  // The solver's defaults: no wall-clock limit, so the outcome does not
  // depend on the machine's load or a sanitizer's slowdown (issue 19: a
  // 30 s cap failed control2 under ctest -j2 on a loaded machine). The
  // iteration limits bound the solve; the slowest instances take 4-7 s on a
  // quiet machine (arch0, control2).
  Solver::Options options;
  options.gap_tolerance = GapTolerance(name);
  Solution solution;
  Solver::Summary summary;
  Solver::Solve(options, problem, &solution, &summary);
  EXPECT_EQ(summary.termination_type, TerminationType::kConvergence)
      << summary.FullReport();

  EXPECT_TRUE(MatchesTableDigits(summary.primal_objective, *entry))
      << name << ": table " << entry->value_text;
  // The bound (an upper bound: SDPA files are maximisations) within the
  // same tolerance of the optimum.
  EXPECT_TRUE(MatchesTableDigits(summary.dual_bound, *entry)) << name;

  if (!HaveCsdp())
    GTEST_SKIP() << "csdp not installed: table checked, csdp parity skipped";
  double csdp_objective = 0.0;
  ASSERT_TRUE(RunCsdp(file, &csdp_objective))
      << "could not run csdp on " << file;
  const double tol = CsdpTolerance(name);
  EXPECT_LE(std::fabs(summary.primal_objective - csdp_objective),
            tol * std::fabs(csdp_objective))
      << name << ": ours " << summary.primal_objective << " csdp "
      << csdp_objective;
}

std::vector<std::string> Names() {
  std::vector<std::string> names;
  for (const TableEntry& t : ReadTable()) names.push_back(t.name);
  if (names.empty()) names.push_back("");  // a single test that skips
  return names;
}

INSTANTIATE_TEST_SUITE_P(All, Sdplib, testing::ValuesIn(Names()),
                         [](const testing::TestParamInfo<std::string>& info) {
                           std::string s =
                               info.param.empty() ? "none" : info.param;
                           for (char& c : s)
                             if (!isalnum(static_cast<unsigned char>(c)))
                               c = '_';
                           return s;
                         });

}  // namespace
}  // namespace sdp
}  // namespace ceres_ik
