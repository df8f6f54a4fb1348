// Writes a test input to a file under the test's temporary directory, so
// that regression tests exercise the file readers (Load*, ReadSdpa) as the
// tools do.
#ifndef CERES_IK_TESTS_TEMP_FILE_H_
#define CERES_IK_TESTS_TEMP_FILE_H_

#include <fstream>
#include <string>

#include "gtest/gtest.h"

namespace ceres_ik {
namespace testing_io {

// Path of `name` under ::testing::TempDir(), with `text` written to it.
inline std::string WriteTestFile(const std::string& name,
                                 const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  EXPECT_TRUE(out.good()) << "cannot write " << path;
  return path;
}

}  // namespace testing_io
}  // namespace ceres_ik

#endif  // CERES_IK_TESTS_TEMP_FILE_H_
