#include "sdp/problem.h"

#include <cmath>
#include <limits>
#include <string>

#include "gtest/gtest.h"

namespace ceres_ik {
namespace sdp {
namespace {

TEST(Problem, BuildsBlocksAndStoresUpperTriangle) {
  Problem p;
  EXPECT_EQ(p.AddPsdBlock(3), 0);
  EXPECT_EQ(p.AddDiagonalBlock(2), 1);
  p.AddObjectiveEntry(0, 2, 1, 0.5);
  const int i = p.AddConstraint(4.0);
  p.AddConstraintEntry(i, 0, 1, 1, 1.0);
  EXPECT_EQ(p.num_blocks(), 2);
  EXPECT_EQ(p.total_size(), 5);
  EXPECT_EQ(p.block_type(1), BlockType::kDiagonal);
  ASSERT_EQ(p.objective_entries().size(), 1u);
  EXPECT_EQ(p.objective_entries()[0].row, 1);
  EXPECT_EQ(p.objective_entries()[0].col, 2);
  EXPECT_EQ(p.rhs(i), 4.0);
  std::string error;
  EXPECT_TRUE(p.Validate(&error)) << error;
}

// Issue 19: Validate allocated a flag for every row of every block (2 GB
// for two blocks of 1e9 rows) and summed the sizes in an int.
TEST(Problem, ValidateAllocatesNoRowFlagsAndChecksTheTotalSize) {
  Problem p;
  p.AddDiagonalBlock(1500000000);
  p.AddDiagonalBlock(1500000000);
  std::string error;
  EXPECT_FALSE(p.Validate(&error));
  EXPECT_EQ(error, "the blocks have 3000000000 rows in all (at most 2^31 - 1)");
  Problem q;
  q.AddDiagonalBlock(2000000000);
  q.AddPsdBlock(3);
  q.AddIdentitySubblock(1, 0, 3);
  EXPECT_TRUE(q.Validate(&error)) << error;
}

TEST(Problem, InequalityAddsSlackBlock) {
  Problem p;
  p.AddPsdBlock(2);
  Triplet t;
  t.block = 0;
  t.row = 0;
  t.col = 0;
  t.value = 1.0;
  const int i = p.AddInequality({t}, 3.0, /*greater=*/true);
  EXPECT_EQ(p.num_blocks(), 2);
  EXPECT_EQ(p.block_type(1), BlockType::kDiagonal);
  ASSERT_EQ(p.constraint_entries(i).size(), 2u);
  EXPECT_EQ(p.constraint_entries(i)[1].value, -1.0);
}

TEST(Problem, StructuralConstraintCount) {
  Problem p;
  p.AddPsdBlock(7);
  p.AddIdentitySubblock(0, 0, 3);
  p.SetFixedDiagonal(0, 6, 2.0);
  EXPECT_EQ(p.NumStructuralConstraints(), 6 + 1);
  std::string error;
  EXPECT_TRUE(p.Validate(&error)) << error;
}

TEST(Problem, ValidateRejectsBadInput) {
  std::string error;
  {
    Problem p;
    EXPECT_FALSE(p.Validate(&error));
    EXPECT_NE(error.find("no blocks"), std::string::npos);
  }
  {
    Problem p;
    p.AddPsdBlock(2);
    p.AddObjectiveEntry(0, 0, 5, 1.0);
    EXPECT_FALSE(p.Validate(&error));
    EXPECT_NE(error.find("objective entry 0"), std::string::npos) << error;
  }
  {
    Problem p;
    p.AddDiagonalBlock(3);
    const int i = p.AddConstraint(1.0);
    p.AddConstraintEntry(i, 0, 0, 1, 1.0);
    EXPECT_FALSE(p.Validate(&error));
    EXPECT_NE(error.find("off-diagonal"), std::string::npos) << error;
  }
  {
    Problem p;
    p.AddPsdBlock(2);
    p.AddConstraint(std::numeric_limits<double>::quiet_NaN());
    EXPECT_FALSE(p.Validate(&error));
    EXPECT_NE(error.find("non-finite rhs"), std::string::npos) << error;
  }
  {
    // Finite but beyond Problem::kMaxMagnitude: squared norms would overflow
    // (the solver returned NaN for a 1e300 entry before this check).
    Problem p;
    p.AddPsdBlock(2);
    const int i = p.AddConstraint(1.0);
    p.AddConstraintEntry(i, 0, 0, 0, 1e300);
    EXPECT_FALSE(p.Validate(&error));
    EXPECT_NE(error.find("out of range"), std::string::npos) << error;
    Problem q;
    q.AddPsdBlock(2);
    q.AddConstraint(-1e200);
    EXPECT_FALSE(q.Validate(&error));
    EXPECT_NE(error.find("rhs out of range"), std::string::npos) << error;
  }
  {
    Problem p;
    p.AddPsdBlock(5);
    p.AddIdentitySubblock(0, 0, 3);
    p.AddIdentitySubblock(0, 2, 2);
    EXPECT_FALSE(p.Validate(&error));
    EXPECT_NE(error.find("already in another identity sub-block"),
              std::string::npos)
        << error;
  }
  {
    Problem p;
    p.AddPsdBlock(5);
    p.AddIdentitySubblock(0, 4, 3);
    EXPECT_FALSE(p.Validate(&error));
    EXPECT_NE(error.find("outside block"), std::string::npos) << error;
  }
}

TEST(Problem, TraceBoundDefaultsToInfinityAndIsValidated) {
  Problem p;
  const int k = p.AddPsdBlock(3);
  const int d = p.AddDiagonalBlock(2);
  EXPECT_EQ(p.trace_bound(k), std::numeric_limits<double>::infinity());
  p.SetTraceBound(k, 3.0);
  p.SetTraceBound(d, 4.0);
  EXPECT_EQ(p.trace_bound(k), 3.0);
  EXPECT_EQ(p.trace_bound(d), 4.0);
  std::string error;
  EXPECT_TRUE(p.Validate(&error)) << error;
  p.SetTraceBound(d, -1.0);
  EXPECT_FALSE(p.Validate(&error));
  EXPECT_NE(error.find("trace bound of block 1"), std::string::npos) << error;
  p.SetTraceBound(d, std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(p.Validate(&error));
  p.SetTraceBound(d, 2.0);
  EXPECT_TRUE(p.Validate(&error)) << error;
}

}  // namespace
}  // namespace sdp
}  // namespace ceres_ik
