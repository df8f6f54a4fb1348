// Quoting of user input in error messages: at most kMaxQuotedBytes bytes of
// the offending token, non-printable bytes escaped, so that a 100 MB token
// or binary garbage gives a short, printable one-line message. Used by every
// reader (SDPA here, the skeleton and motion readers of ceres_ik/io).
#ifndef CERES_IK_SDP_INTERNAL_QUOTE_H_
#define CERES_IK_SDP_INTERNAL_QUOTE_H_

#include <cstdio>
#include <string>

namespace ceres_ik {
namespace sdp {
namespace internal {

constexpr size_t kMaxQuotedBytes = 80;

// `text` with bytes outside printable ASCII as \xNN (and \n, \t, \r, \\, \'
// escaped), cut after max_bytes input bytes with "..." appended.
inline std::string Escape(const std::string& text,
                          size_t max_bytes = kMaxQuotedBytes) {
  std::string out;
  const size_t n = text.size() < max_bytes ? text.size() : max_bytes;
  for (size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\\' || c == '\'') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c >= 0x7f) {
      char buffer[8];
      std::snprintf(buffer, sizeof(buffer), "\\x%02x", c);
      out += buffer;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (n < text.size()) out += "...";
  return out;
}

// `text` with only the bytes outside printable ASCII escaped (\xNN), cut
// after max_bytes with "...": for a whole message that may hold input.
inline std::string Printable(const std::string& text, size_t max_bytes) {
  std::string out;
  const size_t n = text.size() < max_bytes ? text.size() : max_bytes;
  for (size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c >= 0x7f) {
      char buffer[8];
      std::snprintf(buffer, sizeof(buffer), "\\x%02x", c);
      out += buffer;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (n < text.size()) out += "...";
  return out;
}

// 'Escape(text)', and " (N bytes)" after it when it was cut.
inline std::string Quote(const std::string& text) {
  std::string out = "'" + Escape(text) + "'";
  if (text.size() > kMaxQuotedBytes) {
    out += " (" + std::to_string(text.size()) + " bytes)";
  }
  return out;
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_QUOTE_H_
