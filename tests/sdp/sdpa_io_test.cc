#include "sdp/sdpa_io.h"

#include <cstdio>
#include <fstream>
#include <string>

#include "gtest/gtest.h"
#include "tests/temp_file.h"

namespace ceres_ik {
namespace sdp {
namespace {

// A small file exercising comments, separators, a diagonal block and an
// entry given with i > j.
constexpr char kSmall[] =
    "\"a comment\n"
    "* another\n"
    "2 =mdim\n"
    "2 =nblocks\n"
    "{2, -3}\n"
    "{1.0, 2.5}\n"
    "0 1 1 1 1.5\n"
    "0 1 2 1 -0.5\n"
    "0 2 3 3 4\n"
    "1 1 1 1 1\n"
    "1 1 2 2 1\n"
    "2 2 1 1 1\n"
    "2 2 2 2 2\n";

TEST(ReadSdpa, ParsesCsdpConvention) {
  Problem p;
  std::string error;
  ASSERT_TRUE(ReadSdpaFromString(kSmall, "small", &p, &error)) << error;
  EXPECT_EQ(p.sense(), Sense::kMaximize);
  ASSERT_EQ(p.num_blocks(), 2);
  EXPECT_EQ(p.block_size(0), 2);
  EXPECT_EQ(p.block_type(1), BlockType::kDiagonal);
  EXPECT_EQ(p.block_size(1), 3);
  ASSERT_EQ(p.num_constraints(), 2);
  EXPECT_EQ(p.rhs(1), 2.5);
  ASSERT_EQ(p.objective_entries().size(), 3u);
  // (2, 1) is mirrored to the upper triangle (0-based (0, 1)).
  EXPECT_EQ(p.objective_entries()[1].row, 0);
  EXPECT_EQ(p.objective_entries()[1].col, 1);
  EXPECT_EQ(p.objective_entries()[1].value, -0.5);
  EXPECT_EQ(p.constraint_entries(1).size(), 2u);
}

void ExpectSameProblem(const Problem& a, const Problem& b) {
  ASSERT_EQ(a.num_blocks(), b.num_blocks());
  ASSERT_EQ(a.num_constraints(), b.num_constraints());
  EXPECT_EQ(a.sense(), b.sense());
  for (int k = 0; k < a.num_blocks(); ++k) {
    EXPECT_EQ(a.block_size(k), b.block_size(k));
    EXPECT_EQ(a.block_type(k), b.block_type(k));
  }
  for (int i = 0; i < a.num_constraints(); ++i) {
    EXPECT_EQ(a.rhs(i), b.rhs(i));
    ASSERT_EQ(a.constraint_entries(i).size(), b.constraint_entries(i).size());
  }
  ASSERT_EQ(a.objective_entries().size(), b.objective_entries().size());
}

TEST(WriteSdpa, RoundTripIsExact) {
  Problem p;
  std::string error;
  ASSERT_TRUE(ReadSdpaFromString(kSmall, "small", &p, &error)) << error;
  std::string text;
  ASSERT_TRUE(WriteSdpaToString(p, &text, &error)) << error;
  Problem q;
  ASSERT_TRUE(ReadSdpaFromString(text, "written", &q, &error)) << error;
  ExpectSameProblem(p, q);
  std::string text2;
  ASSERT_TRUE(WriteSdpaToString(q, &text2, &error)) << error;
  EXPECT_EQ(text, text2);
}

TEST(WriteSdpa, MinimisationIsNegatedAndSubblocksExpanded) {
  Problem p;
  p.AddPsdBlock(4);
  p.AddObjectiveEntry(0, 0, 3, 1.0 / 3.0);
  p.AddIdentitySubblock(0, 0, 2);
  const int i = p.AddConstraint(0.1);
  p.AddConstraintEntry(i, 0, 3, 3, 1.0);
  std::string text, error;
  ASSERT_TRUE(WriteSdpaToString(p, &text, &error)) << error;
  Problem q;
  ASSERT_TRUE(ReadSdpaFromString(text, "written", &q, &error)) << error;
  EXPECT_EQ(q.sense(), Sense::kMaximize);
  EXPECT_EQ(q.num_constraints(), 1 + 3);
  ASSERT_EQ(q.objective_entries().size(), 1u);
  EXPECT_EQ(q.objective_entries()[0].value, -1.0 / 3.0);  // 17 digits
}

struct Malformed {
  const char* text;
  const char* message;  // expected substring, including the line
};

TEST(ReadSdpa, MalformedFilesGiveLineNumbers) {
  const Malformed cases[] = {
      {"", "bad:0: missing m"},
      {"x\n", "bad:1: expected the number of constraints"},
      {"1\n", "bad:1: missing number of blocks"},
      {"1\n0\n", "bad:2: expected a positive number of blocks"},
      {"1\n1\n0\n", "bad:3: bad block size '0'"},
      {"1\n1\n2\n", "bad:3: missing objective vector c"},
      {"1\n1\n2\nabc\n", "bad:4: bad value 'abc' in objective vector c"},
      {"1\n1\n2\n1\n0 1 1\n", "bad:5: expected 5 fields"},
      {"1\n1\n2\n1\n3 1 1 1 1\n", "bad:5: matrix number 3 out of range"},
      {"1\n1\n2\n1\n1 2 1 1 1\n", "bad:5: block number 2 out of range"},
      {"1\n1\n2\n1\n1 1 3 1 1\n", "bad:5: index (3, 1) outside block 1"},
      {"1\n1\n-2\n1\n1 1 1 2 1\n", "bad:5: off-diagonal entry (1, 2)"},
      {"1\n1\n2\n1\n1 1 1 1 nan\n", "bad:5: bad, non-finite or out-of-range"},
      // Squared norms of such data overflow (the solver returned NaN).
      {"1\n1\n2\n1\n1 1 1 1 1e300\n", "bad:5: bad, non-finite or out-of-range"},
      {"1\n1\n2\n1e200\n", "bad:4: bad value '1e200' in objective vector c"},
      {"1\n1\n2\n1\n1 1 1 2 1\n1 1 2 1 1\n",
       "bad:6: duplicate entry (matno 1, block 1, 1, 2), first given on line "
       "5"},
      {"1\n1\n2\n1\n1 1.5 1 1 1\n", "bad:5: bad block number '1.5'"},
  };
  for (const Malformed& c : cases) {
    Problem p;
    std::string error;
    EXPECT_FALSE(ReadSdpaFromString(c.text, "bad", &p, &error)) << c.text;
    EXPECT_NE(error.find(c.message), std::string::npos)
        << "got '" << error << "', want '" << c.message << "'";
  }
}

TEST(ReadSdpa, MissingFile) {
  Problem p;
  std::string error;
  EXPECT_FALSE(ReadSdpa("/nonexistent/x.dat-s", &p, &error));
  EXPECT_NE(error.find("/nonexistent/x.dat-s: cannot open file"),
            std::string::npos);
}

// Issue 19: block sizes up to 1e8 were accepted and Problem::Validate
// allocated a flag per row (a 270-byte file needed > 2 GB; sdp_tool on the
// 15-byte "0 1 100000000" ran 85 s to 3.5 GB and aborted in Spectra).
TEST(ReadSdpa, HugeBlockSizesAreRejectedBeforeAllocating) {
  const std::string path =
      testing_io::WriteTestFile("huge_block.dat-s", "0\n1\n100000000\n");
  Problem p;
  std::string error;
  EXPECT_FALSE(ReadSdpa(path, &p, &error));
  EXPECT_EQ(error, path +
                       ":3: block 1 of size 100000000 exceeds the largest PSD "
                       "block read (100000)");
  std::string many = "0\n20\n";
  for (int k = 0; k < 20; ++k) many += "-100000000 ";
  EXPECT_FALSE(ReadSdpaFromString(many + "\n", "many", &p, &error));
  EXPECT_EQ(error,
            "many:3: the blocks have 2000000000 rows in all, more than the "
            "10000000 read");
  // The largest accepted sizes read (and validate) without per-row memory.
  EXPECT_TRUE(ReadSdpaFromString("0\n2\n100000 -9900000\n", "ok", &p, &error))
      << error;
}

// Issue 19: a directory read as an empty file ("line 0: missing m").
TEST(ReadSdpa, DirectoryIsNotAFile) {
  Problem p;
  std::string error;
  EXPECT_FALSE(ReadSdpa(::testing::TempDir(), &p, &error));
  EXPECT_NE(error.find("is a directory, not a file"), std::string::npos)
      << error;
}

// Issue 19: errors quote at most ~80 bytes of the token, escaped.
TEST(ReadSdpa, ErrorsQuoteAShortPrintableExcerpt) {
  Problem p;
  std::string error;
  const std::string token = "\x02" + std::string(3000000, '1') + "z";
  EXPECT_FALSE(ReadSdpaFromString(token + "\n", "long", &p, &error));
  EXPECT_LT(error.size(), 200u) << error.substr(0, 300);
  EXPECT_NE(error.find("long:1: expected the number of constraints m, got "
                       "'\\x02111"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("...' (3000002 bytes)"), std::string::npos) << error;
}

TEST(ReadSdpa, FileRoundTripOnSdplib) {
  const std::string path =
      std::string(CERES_IK_SHARED_DIR) + "/sdplib/control1.dat-s";
  if (!std::ifstream(path)) GTEST_SKIP() << path << " not found";
  Problem p;
  std::string error;
  ASSERT_TRUE(ReadSdpa(path, &p, &error)) << error;
  EXPECT_EQ(p.num_constraints(), 21);
  const std::string out = testing::TempDir() + "/control1_rt.dat-s";
  ASSERT_TRUE(WriteSdpa(p, out, &error)) << error;
  Problem q;
  ASSERT_TRUE(ReadSdpa(out, &q, &error)) << error;
  ExpectSameProblem(p, q);
  std::remove(out.c_str());
}

}  // namespace
}  // namespace sdp
}  // namespace ceres_ik
