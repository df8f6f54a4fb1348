// Quoting of user input in error messages: at most kMaxQuotedBytes bytes of
// the offending token, non-printable bytes escaped, so that a 100 MB token
// or binary garbage gives a short, printable one-line message. Used by every
// reader (SDPA here, the skeleton and motion readers of ceres_ik/io).
#ifndef CERES_IK_SDP_INTERNAL_QUOTE_H_
#define CERES_IK_SDP_INTERNAL_QUOTE_H_

#include <cstdio>
#include <cstring>
#include <string>

namespace ceres_ik {
namespace sdp {
namespace internal {

constexpr size_t kMaxQuotedBytes = 80;

// Appends `text` to *out with bytes outside printable ASCII as \xNN (and,
// with `escape_quotes`, \n, \t, \r, \\ and \' escaped) until *out would
// pass max_bytes; returns the number of input bytes taken.
inline size_t AppendEscaped(const std::string& text, size_t max_bytes,
                            bool escape_quotes, std::string* out) {
  const size_t limit = out->size() + max_bytes;
  size_t i = 0;
  for (; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    char buffer[8] = {static_cast<char>(c), 0};
    if (escape_quotes && c == '\n') {
      std::snprintf(buffer, sizeof(buffer), "\\n");
    } else if (escape_quotes && c == '\t') {
      std::snprintf(buffer, sizeof(buffer), "\\t");
    } else if (escape_quotes && c == '\r') {
      std::snprintf(buffer, sizeof(buffer), "\\r");
    } else if (escape_quotes && (c == '\\' || c == '\'')) {
      buffer[0] = '\\';
      buffer[1] = static_cast<char>(c);
      buffer[2] = 0;
    } else if (c < 0x20 || c >= 0x7f) {
      std::snprintf(buffer, sizeof(buffer), "\\x%02x", c);
    }
    const size_t length = std::strlen(buffer);
    if (out->size() + length > limit) break;
    out->append(buffer, length);
  }
  return i;
}

// `text` escaped as above, at most max_bytes characters, "..." appended
// when it was cut.
inline std::string Escape(const std::string& text,
                          size_t max_bytes = kMaxQuotedBytes) {
  std::string out;
  if (AppendEscaped(text, max_bytes, /*escape_quotes=*/true, &out) <
      text.size()) {
    out += "...";
  }
  return out;
}

// `text` with only the bytes outside printable ASCII escaped (\xNN), at most
// max_bytes characters with "..." when cut: for a whole message that may
// hold input.
inline std::string Printable(const std::string& text, size_t max_bytes) {
  std::string out;
  if (AppendEscaped(text, max_bytes, /*escape_quotes=*/false, &out) <
      text.size()) {
    out += "...";
  }
  return out;
}

// 'Escape(text)', and " (N bytes)" after it when it was cut: at most ~80
// characters of the token, whatever it holds.
inline std::string Quote(const std::string& text) {
  std::string out = "'";
  const size_t taken =
      AppendEscaped(text, kMaxQuotedBytes, /*escape_quotes=*/true, &out);
  if (taken < text.size()) {
    out += "...' (" + std::to_string(text.size()) + " bytes)";
  } else {
    out += "'";
  }
  return out;
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik

#endif  // CERES_IK_SDP_INTERNAL_QUOTE_H_
