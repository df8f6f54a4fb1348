#include "sdp/sdpa_io.h"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "sdp/internal/logging.h"
#include "sdp/internal/quote.h"

namespace ceres_ik {
namespace sdp {
namespace {

using internal::Quote;

// Splits a line at whitespace and the SDPA separators , ( ) { }.
std::vector<std::string> Tokenize(const std::string& line) {
  std::vector<std::string> tokens;
  std::string cur;
  for (char ch : line) {
    if (ch == ' ' || ch == '\t' || ch == '\r' || ch == ',' || ch == '(' ||
        ch == ')' || ch == '{' || ch == '}') {
      if (!cur.empty()) tokens.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(ch);
    }
  }
  if (!cur.empty()) tokens.push_back(cur);
  return tokens;
}

bool ParseInt(const std::string& s, long* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(s.c_str(), &end, 10);
  if (errno != 0 || *end != '\0') {
    // Accept integers written as reals ("3.0"), as some generators do.
    errno = 0;
    const double d = std::strtod(s.c_str(), &end);
    if (errno != 0 || *end != '\0' || d != std::floor(d) ||
        std::fabs(d) > 2e9) {
      return false;
    }
    *v = static_cast<long>(d);
    return true;
  }
  *v = x;
  return true;
}

bool ParseDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(s.c_str(), &end);
  // Values the solver accepts (Problem::kMaxMagnitude), so that the error
  // names the line.
  return *end == '\0' && errno != ERANGE && std::isfinite(*v) &&
         std::fabs(*v) <= Problem::kMaxMagnitude;
}

class Reader {
 public:
  Reader(const std::string& text, const std::string& name)
      : in_(text), name_(name) {}

  bool Fail(int line, const std::string& what, std::string* error) {
    *error = name_ + ":" + std::to_string(line) + ": " + what;
    return false;
  }

  // Next non-empty line; false at end of input.
  bool NextLine(std::vector<std::string>* tokens) {
    std::string line;
    while (std::getline(in_, line)) {
      ++line_number_;
      *tokens = Tokenize(line);
      if (!tokens->empty()) return true;
    }
    return false;
  }

  bool Read(Problem* problem, std::string* error) {
    std::vector<std::string> tok;
    // Leading comments.
    bool have = false;
    while ((have = NextLine(&tok))) {
      const char c0 = tok[0][0];
      if (c0 != '"' && c0 != '*') break;
    }
    if (!have)
      return Fail(line_number_, "missing m (number of constraints)", error);
    long m = 0;
    if (!ParseInt(tok[0], &m) || m < 0 || m > 100000000) {
      return Fail(
          line_number_,
          "expected the number of constraints m, got " + Quote(tok[0]) + "",
          error);
    }
    if (!NextLine(&tok))
      return Fail(line_number_, "missing number of blocks", error);
    long nblocks = 0;
    if (!ParseInt(tok[0], &nblocks) || nblocks <= 0 || nblocks > 10000000) {
      return Fail(
          line_number_,
          "expected a positive number of blocks, got " + Quote(tok[0]) + "",
          error);
    }
    std::vector<long> sizes;
    const int sizes_line = line_number_ + 1;
    while (static_cast<long>(sizes.size()) < nblocks) {
      if (!NextLine(&tok))
        return Fail(
            line_number_,
            "missing block sizes (need " + std::to_string(nblocks) + ")",
            error);
      for (const std::string& t : tok) {
        if (static_cast<long>(sizes.size()) == nblocks) break;
        long s = 0;
        if (!ParseInt(t, &s) || s == 0 || std::labs(s) > 100000000) {
          return Fail(
              line_number_,
              "bad block size " + Quote(t) + " (nonzero integer expected)",
              error);
        }
        sizes.push_back(s);
      }
    }
    // Sizes the solver can hold, checked before anything is allocated: a
    // 15-byte file "0 1 100000000" asks for a dense 1e8 x 1e8 block.
    long long total = 0;
    for (size_t k = 0; k < sizes.size(); ++k) {
      if (sizes[k] > kMaxSdpaPsdBlockSize) {
        return Fail(sizes_line,
                    "block " + std::to_string(k + 1) + " of size " +
                        std::to_string(sizes[k]) +
                        " exceeds the largest PSD block read (" +
                        std::to_string(kMaxSdpaPsdBlockSize) + ")",
                    error);
      }
      total += std::labs(sizes[k]);
    }
    if (total > kMaxSdpaTotalSize) {
      return Fail(sizes_line,
                  "the blocks have " + std::to_string(total) +
                      " rows in all, more than the " +
                      std::to_string(kMaxSdpaTotalSize) + " read",
                  error);
    }
    *problem = Problem();
    problem->set_sense(Sense::kMaximize);
    for (long s : sizes) {
      if (s > 0)
        problem->AddPsdBlock(static_cast<int>(s));
      else
        problem->AddDiagonalBlock(static_cast<int>(-s));
    }
    long nc = 0;
    while (nc < m) {
      if (!NextLine(&tok))
        return Fail(line_number_,
                    "missing objective vector c (read " + std::to_string(nc) +
                        " of " + std::to_string(m) + " values)",
                    error);
      for (const std::string& t : tok) {
        if (nc == m) break;
        double v = 0.0;
        if (!ParseDouble(t, &v)) {
          return Fail(line_number_,
                      "bad value " + Quote(t) +
                          " in objective vector c (finite, |v| <= 1e100)",
                      error);
        }
        problem->AddConstraint(v);
        ++nc;
      }
    }
    // Entries.
    std::unordered_map<std::string, int> seen;
    while (NextLine(&tok)) {
      if (tok.size() != 5) {
        return Fail(line_number_,
                    "expected 5 fields 'matno blkno i j value', got " +
                        std::to_string(tok.size()),
                    error);
      }
      long matno, blk, i, j;
      double v;
      if (!ParseInt(tok[0], &matno))
        return Fail(line_number_, "bad matrix number " + Quote(tok[0]) + "",
                    error);
      if (!ParseInt(tok[1], &blk))
        return Fail(line_number_, "bad block number " + Quote(tok[1]) + "",
                    error);
      if (!ParseInt(tok[2], &i))
        return Fail(line_number_, "bad row index " + Quote(tok[2]) + "", error);
      if (!ParseInt(tok[3], &j))
        return Fail(line_number_, "bad column index " + Quote(tok[3]) + "",
                    error);
      if (!ParseDouble(tok[4], &v))
        return Fail(line_number_,
                    "bad, non-finite or out-of-range (|v| > 1e100) value " +
                        Quote(tok[4]) + "",
                    error);
      if (matno < 0 || matno > m)
        return Fail(line_number_,
                    "matrix number " + std::to_string(matno) +
                        " out of range [0, " + std::to_string(m) + "]",
                    error);
      if (blk < 1 || blk > nblocks)
        return Fail(line_number_,
                    "block number " + std::to_string(blk) +
                        " out of range [1, " + std::to_string(nblocks) + "]",
                    error);
      const long n = std::labs(sizes[blk - 1]);
      if (i < 1 || i > n || j < 1 || j > n) {
        return Fail(line_number_,
                    "index (" + std::to_string(i) + ", " + std::to_string(j) +
                        ") outside block " + std::to_string(blk) + " of size " +
                        std::to_string(n),
                    error);
      }
      if (sizes[blk - 1] < 0 && i != j) {
        return Fail(line_number_,
                    "off-diagonal entry (" + std::to_string(i) + ", " +
                        std::to_string(j) + ") in diagonal block " +
                        std::to_string(blk),
                    error);
      }
      const long lo = std::min(i, j), hi = std::max(i, j);
      const std::string key = std::to_string(matno) + ":" +
                              std::to_string(blk) + ":" + std::to_string(lo) +
                              ":" + std::to_string(hi);
      auto ins = seen.emplace(key, line_number_);
      if (!ins.second) {
        return Fail(line_number_,
                    "duplicate entry (matno " + std::to_string(matno) +
                        ", block " + std::to_string(blk) + ", " +
                        std::to_string(lo) + ", " + std::to_string(hi) +
                        "), first given on line " +
                        std::to_string(ins.first->second),
                    error);
      }
      const int b = static_cast<int>(blk - 1);
      if (matno == 0) {
        problem->AddObjectiveEntry(b, static_cast<int>(lo - 1),
                                   static_cast<int>(hi - 1), v);
      } else {
        problem->AddConstraintEntry(static_cast<int>(matno - 1), b,
                                    static_cast<int>(lo - 1),
                                    static_cast<int>(hi - 1), v);
      }
    }
    return true;
  }

 private:
  std::istringstream in_;
  std::string name_;
  int line_number_ = 0;
};

// Sums duplicate positions so the written file has each entry once.
std::map<std::tuple<int, int, int>, double> Merge(
    const std::vector<Triplet>& entries) {
  std::map<std::tuple<int, int, int>, double> merged;
  for (const Triplet& t : entries)
    merged[std::make_tuple(t.block, t.row, t.col)] += t.value;
  return merged;
}

}  // namespace

bool ReadSdpaFromString(const std::string& text, const std::string& name,
                        Problem* problem, std::string* error) {
  CHECK(problem != nullptr);
  CHECK(error != nullptr);
  Reader reader(text, name);
  if (!reader.Read(problem, error)) return false;
  std::string why;
  if (!problem->Validate(&why)) {
    *error = name + ": " + why;
    return false;
  }
  return true;
}

bool ReadSdpa(const std::string& path, Problem* problem, std::string* error) {
  CHECK(error != nullptr);
  struct stat info;
  if (stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode)) {
    *error = path + ": is a directory, not a file";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open file";
    return false;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return ReadSdpaFromString(ss.str(), path, problem, error);
}

bool WriteSdpaToString(const Problem& problem, std::string* text,
                       std::string* error) {
  CHECK(text != nullptr);
  CHECK(error != nullptr);
  if (!problem.Validate(error)) return false;
  const int m = problem.num_constraints();
  const int ms = m + problem.NumStructuralConstraints();
  std::ostringstream os;
  os.precision(17);
  os << "\"written by ceres_ik::sdp (" << SenseToString(problem.sense())
     << " <C,X>; F0 = " << (problem.sense() == Sense::kMaximize ? "C" : "-C")
     << ")\n";
  os << ms << "\n" << problem.num_blocks() << "\n";
  for (int k = 0; k < problem.num_blocks(); ++k) {
    const int n = problem.block_size(k);
    os << (problem.block_type(k) == BlockType::kDiagonal ? -n : n)
       << (k + 1 < problem.num_blocks() ? " " : "\n");
  }
  for (int i = 0; i < m; ++i) os << problem.rhs(i) << " ";
  for (const IdentitySubblock& s : problem.identity_subblocks()) {
    for (int u = 0; u < s.size; ++u) {
      for (int v = u; v < s.size; ++v) os << (u == v ? s.scale : 0.0) << " ";
    }
  }
  os << "\n";
  const double sign = problem.sense() == Sense::kMaximize ? 1.0 : -1.0;
  for (const auto& e : Merge(problem.objective_entries())) {
    os << 0 << " " << std::get<0>(e.first) + 1 << " "
       << std::get<1>(e.first) + 1 << " " << std::get<2>(e.first) + 1 << " "
       << sign * e.second << "\n";
  }
  for (int i = 0; i < m; ++i) {
    for (const auto& e : Merge(problem.constraint_entries(i))) {
      os << i + 1 << " " << std::get<0>(e.first) + 1 << " "
         << std::get<1>(e.first) + 1 << " " << std::get<2>(e.first) + 1 << " "
         << e.second << "\n";
    }
  }
  int i = m;
  for (const IdentitySubblock& s : problem.identity_subblocks()) {
    for (int u = 0; u < s.size; ++u) {
      for (int v = u; v < s.size; ++v) {
        ++i;
        os << i << " " << s.block + 1 << " " << s.start + u + 1 << " "
           << s.start + v + 1 << " " << (u == v ? 1.0 : 0.5) << "\n";
      }
    }
  }
  *text = os.str();
  return true;
}

bool WriteSdpa(const Problem& problem, const std::string& path,
               std::string* error) {
  std::string text;
  if (!WriteSdpaToString(problem, &text, error)) return false;
  std::ofstream out(path, std::ios::binary);
  if (!out) {
    *error = path + ": cannot open file for writing";
    return false;
  }
  out << text;
  out.close();
  if (!out) {
    *error = path + ": write failed";
    return false;
  }
  return true;
}

}  // namespace sdp
}  // namespace ceres_ik
