#include "sdp/problem.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <unordered_map>
#include <utility>

#include "sdp/internal/logging.h"

namespace ceres_ik {
namespace sdp {

const char* BlockTypeToString(BlockType type) {
  switch (type) {
    case BlockType::kPsd:
      return "PSD";
    case BlockType::kDiagonal:
      return "DIAGONAL";
  }
  return "UNKNOWN";
}

const char* SenseToString(Sense sense) {
  return sense == Sense::kMinimize ? "MINIMIZE" : "MAXIMIZE";
}

int Problem::AddPsdBlock(int size) {
  CHECK_GT(size, 0);
  block_sizes_.push_back(size);
  block_types_.push_back(BlockType::kPsd);
  trace_bounds_.push_back(std::numeric_limits<double>::infinity());
  return num_blocks() - 1;
}

int Problem::AddDiagonalBlock(int size) {
  CHECK_GT(size, 0);
  block_sizes_.push_back(size);
  block_types_.push_back(BlockType::kDiagonal);
  trace_bounds_.push_back(std::numeric_limits<double>::infinity());
  return num_blocks() - 1;
}

namespace {
Triplet MakeTriplet(int block, int row, int col, double value) {
  Triplet t;
  t.block = block;
  t.row = std::min(row, col);
  t.col = std::max(row, col);
  t.value = value;
  return t;
}
}  // namespace

void Problem::AddObjectiveEntry(int block, int row, int col, double value) {
  CHECK_GE(block, 0);
  CHECK_LT(block, num_blocks());
  objective_.push_back(MakeTriplet(block, row, col, value));
}

int Problem::AddConstraint(double rhs) {
  rhs_.push_back(rhs);
  constraints_.emplace_back();
  return num_constraints() - 1;
}

void Problem::AddConstraintEntry(int constraint, int block, int row, int col,
                                 double value) {
  CHECK_GE(constraint, 0);
  CHECK_LT(constraint, num_constraints());
  CHECK_GE(block, 0);
  CHECK_LT(block, num_blocks());
  constraints_[constraint].push_back(MakeTriplet(block, row, col, value));
}

int Problem::AddInequality(const std::vector<Triplet>& entries, double rhs,
                           bool greater) {
  const int slack = AddDiagonalBlock(1);
  const int i = AddConstraint(rhs);
  for (const Triplet& t : entries) {
    AddConstraintEntry(i, t.block, t.row, t.col, t.value);
  }
  // <A, X> + s = b (<=) or <A, X> - s = b (>=), s >= 0.
  AddConstraintEntry(i, slack, 0, 0, greater ? -1.0 : 1.0);
  return i;
}

void Problem::AddIdentitySubblock(int block, int start, int size,
                                  double scale) {
  CHECK_GE(block, 0);
  CHECK_LT(block, num_blocks());
  IdentitySubblock s;
  s.block = block;
  s.start = start;
  s.size = size;
  s.scale = scale;
  identity_subblocks_.push_back(s);
}

void Problem::SetFixedDiagonal(int block, int row, double value) {
  AddIdentitySubblock(block, row, 1, value);
}

void Problem::SetTraceBound(int block, double bound) {
  CHECK_GE(block, 0);
  CHECK_LT(block, num_blocks());
  trace_bounds_[block] = bound;
}

double Problem::trace_bound(int block) const {
  CHECK_GE(block, 0);
  CHECK_LT(block, num_blocks());
  return trace_bounds_[block];
}

int Problem::total_size() const {
  int n = 0;
  for (int s : block_sizes_) n += s;
  return n;
}

bool Problem::HasSameConstraints(const Problem& other) const {
  auto same_triplets = [](const std::vector<Triplet>& a,
                          const std::vector<Triplet>& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i) {
      if (a[i].block != b[i].block || a[i].row != b[i].row ||
          a[i].col != b[i].col || a[i].value != b[i].value)
        return false;
    }
    return true;
  };
  if (sense_ != other.sense_ || block_sizes_ != other.block_sizes_ ||
      block_types_ != other.block_types_ || rhs_ != other.rhs_ ||
      trace_bounds_ != other.trace_bounds_ ||
      constraints_.size() != other.constraints_.size() ||
      identity_subblocks_.size() != other.identity_subblocks_.size()) {
    return false;
  }
  for (size_t i = 0; i < constraints_.size(); ++i) {
    if (!same_triplets(constraints_[i], other.constraints_[i])) return false;
  }
  for (size_t s = 0; s < identity_subblocks_.size(); ++s) {
    const IdentitySubblock& a = identity_subblocks_[s];
    const IdentitySubblock& b = other.identity_subblocks_[s];
    if (a.block != b.block || a.start != b.start || a.size != b.size ||
        a.scale != b.scale)
      return false;
  }
  return true;
}

int Problem::NumStructuralConstraints() const {
  int n = 0;
  for (const IdentitySubblock& s : identity_subblocks_) {
    n += s.size * (s.size + 1) / 2;
  }
  return n;
}

namespace {
// The message is built only for a bad entry: Validate runs on every solve,
// and a string per entry was 8% of a noise-free SDP-IK hand solve.
template <typename Where>
bool CheckTriplet(const Problem& p, const Triplet& t, const Where& where,
                  std::string* error) {
  const bool block_ok = t.block >= 0 && t.block < p.num_blocks();
  if (block_ok && t.row >= 0 && t.col >= t.row &&
      t.col < p.block_size(t.block) &&
      (p.block_type(t.block) != BlockType::kDiagonal || t.row == t.col) &&
      std::isfinite(t.value) && std::fabs(t.value) <= Problem::kMaxMagnitude) {
    return true;
  }
  std::ostringstream os;
  os << where() << ": ";
  if (!block_ok) {
    os << "block " << t.block << " out of range [0, " << p.num_blocks() << ")";
  } else if (t.row < 0 || t.col < t.row || t.col >= p.block_size(t.block)) {
    os << "entry (" << t.row << ", " << t.col << ") outside block " << t.block
       << " of size " << p.block_size(t.block);
  } else if (p.block_type(t.block) == BlockType::kDiagonal && t.row != t.col) {
    os << "off-diagonal entry (" << t.row << ", " << t.col
       << ") in diagonal block " << t.block;
  } else if (!std::isfinite(t.value)) {
    os << "non-finite value";
  } else {
    os << "value " << t.value << " out of range (|value| <= 1e100)";
  }
  *error = os.str();
  return false;
}
}  // namespace

bool Problem::Validate(std::string* error) const {
  CHECK(error != nullptr);
  if (num_blocks() == 0) {
    *error = "problem has no blocks";
    return false;
  }
  for (size_t e = 0; e < objective_.size(); ++e) {
    const auto where = [e] { return "objective entry " + std::to_string(e); };
    if (!CheckTriplet(*this, objective_[e], where, error)) {
      return false;
    }
  }
  for (int i = 0; i < num_constraints(); ++i) {
    if (!std::isfinite(rhs_[i])) {
      *error = "constraint " + std::to_string(i) + ": non-finite rhs";
      return false;
    }
    if (std::fabs(rhs_[i]) > kMaxMagnitude) {
      *error = "constraint " + std::to_string(i) +
               ": rhs out of range (|rhs| <= 1e100)";
      return false;
    }
    for (size_t e = 0; e < constraints_[i].size(); ++e) {
      const auto where = [i, e] {
        return "constraint " + std::to_string(i) + " entry " +
               std::to_string(e);
      };
      if (!CheckTriplet(*this, constraints_[i][e], where, error)) {
        return false;
      }
    }
  }
  for (int k = 0; k < num_blocks(); ++k) {
    const double t = trace_bounds_[k];
    if (t == std::numeric_limits<double>::infinity()) continue;
    if (!(t > 0.0) || !std::isfinite(t)) {
      *error = "trace bound of block " + std::to_string(k) +
               ": must be positive and finite";
      return false;
    }
  }
  // int total_size() must not overflow.
  long long total = 0;
  for (int k = 0; k < num_blocks(); ++k) total += block_sizes_[k];
  if (total > std::numeric_limits<int>::max()) {
    *error = "the blocks have " + std::to_string(total) +
             " rows in all (at most 2^31 - 1)";
    return false;
  }
  // Rows taken by identity sub-blocks, only for the blocks that have one (a
  // row flag for every block allocated gigabytes for a file with large
  // blocks and no sub-block).
  std::unordered_map<int, std::vector<char>> used;
  for (size_t s = 0; s < identity_subblocks_.size(); ++s) {
    const IdentitySubblock& sb = identity_subblocks_[s];
    const std::string where = "identity sub-block " + std::to_string(s);
    if (sb.block < 0 || sb.block >= num_blocks()) {
      *error = where + ": block out of range";
      return false;
    }
    if (sb.size < 1 || sb.start < 0 ||
        static_cast<long long>(sb.start) + sb.size > block_sizes_[sb.block]) {
      *error = where + ": rows [" + std::to_string(sb.start) + ", " +
               std::to_string(sb.start + sb.size) + ") outside block " +
               std::to_string(sb.block);
      return false;
    }
    if (block_types_[sb.block] == BlockType::kDiagonal && sb.size != 1) {
      *error = where + ": a diagonal block only takes size-1 sub-blocks";
      return false;
    }
    if (!(sb.scale > 0.0) || !std::isfinite(sb.scale)) {
      *error = where + ": scale must be positive and finite";
      return false;
    }
    std::vector<char>& rows = used[sb.block];
    if (rows.empty()) rows.assign(block_sizes_[sb.block], 0);
    for (int r = sb.start; r < sb.start + sb.size; ++r) {
      if (rows[r]) {
        *error = where + ": row " + std::to_string(r) +
                 " already in another identity sub-block";
        return false;
      }
      rows[r] = 1;
    }
  }
  return true;
}

}  // namespace sdp
}  // namespace ceres_ik
