// Shared checks of the fuzz targets (one per parser, tests/fuzz/*.cc). Each
// target parses the input and, when that fails, checks the error the tools
// would print: non-empty, one line, printable, and short (offending tokens
// are quoted as at most ~80 bytes, sdp/internal/quote.h). A violated check
// aborts, which libFuzzer and the corpus driver report as a crash.
#ifndef CERES_IK_TESTS_FUZZ_FUZZ_COMMON_H_
#define CERES_IK_TESTS_FUZZ_FUZZ_COMMON_H_

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace ceres_ik {
namespace fuzz {

// Longest error message accepted: the source name, a line, a short message
// and a few quoted excerpts.
constexpr size_t kMaxErrorBytes = 1000;

inline void Require(bool condition, const char* what,
                    const std::string& error) {
  if (condition) return;
  std::fprintf(stderr, "fuzz check failed: %s\nerror (%zu bytes): %.2000s\n",
               what, error.size(), error.c_str());
  std::abort();
}

// A reader's error message, as ik_tool / sdp_tool print it.
inline void CheckError(const std::string& error, bool bounded = true) {
  Require(!error.empty(), "failure without a message", error);
  if (!bounded) return;
  Require(error.size() <= kMaxErrorBytes, "error message too long", error);
  for (char c : error) {
    const unsigned char u = static_cast<unsigned char>(c);
    Require(u >= 0x20 && u < 0x7f, "non-printable byte in the message", error);
  }
}

inline std::string AsString(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace fuzz
}  // namespace ceres_ik

#endif  // CERES_IK_TESTS_FUZZ_FUZZ_COMMON_H_
