#include "ceres_ik/io/internal/json_reader.h"

#include <sys/stat.h>

#include <algorithm>
#include <climits>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string_view>

#include "sdp/internal/quote.h"

namespace ceres_ik {
namespace io_internal {
namespace {

// nlohmann's message without "[json.exception.parse_error.101] parse error at
// line 1, column 3: ", its quoted input ("last read: '...'", "number
// overflow parsing '...'", up to the whole token) cut to a short, printable
// excerpt, and a hint for the non-JSON literals NaN and Infinity. Reads the
// message in place: it may hold a 100 MB token.
std::string CleanJsonMessage(std::string_view what) {
  const std::string_view::size_type column = what.find(", column ");
  if (column != std::string_view::npos) {
    const std::string_view::size_type colon = what.find(": ", column);
    if (colon != std::string_view::npos) what = what.substr(colon + 2);
  } else if (what.substr(0, 16) == "[json.exception." &&
             what.find("] ") != std::string_view::npos) {
    what = what.substr(what.find("] ") + 2);
  }
  const std::string_view::size_type open = what.find('\'');
  if (open == std::string_view::npos) return std::string(what);
  // The token may hold anything, also "'; expected": nlohmann's own suffix
  // is after the last one.
  std::string_view::size_type close = what.rfind("'; expected ");
  if (close == std::string_view::npos) close = what.rfind('\'');
  if (close <= open) return std::string(what);
  const std::string_view token = what.substr(open + 1, close - open - 1);
  std::string hint;
  const std::string_view::size_type last = token.find_last_of("[{,: \t\r\n");
  const size_t start = last == std::string_view::npos ? 0 : last + 1;
  if (start < token.size() &&
      std::string_view("NnIi").find(token[start]) != std::string_view::npos) {
    hint = " (NaN and Infinity are not JSON numbers)";
  }
  // As Quote(), reading at most its excerpt of the (maybe huge) token.
  const size_t excerpt = std::min(token.size(), sdp::internal::kMaxQuotedBytes);
  std::string quoted = "'";
  const size_t taken = sdp::internal::AppendEscaped(
      std::string(token.substr(0, excerpt)), sdp::internal::kMaxQuotedBytes,
      /*escape_quotes=*/true, &quoted);
  if (taken < token.size()) {
    quoted += "...' (" + std::to_string(token.size()) + " bytes)";
  } else {
    quoted += "'";
  }
  return std::string(what.substr(0, open)) + quoted +
         std::string(what.substr(close + 1)) + hint;
}

// Builds the DOM (nlohmann's own SAX DOM builder) and records where the
// first error is, in one pass: a throwing parse gives no byte offset for a
// number too large for a double (1e999, out_of_range.406), and a second pass
// for the position doubled the time of a 100 MB bad token.
class DomWithErrorPosition {
 public:
  explicit DomWithErrorPosition(Json* root)
      : dom_(*root, /*allow_exceptions=*/false) {}

  bool null() { return dom_.null(); }
  bool boolean(bool value) { return dom_.boolean(value); }
  bool number_integer(Json::number_integer_t value) {
    return dom_.number_integer(value);
  }
  bool number_unsigned(Json::number_unsigned_t value) {
    return dom_.number_unsigned(value);
  }
  bool number_float(Json::number_float_t value, const Json::string_t& text) {
    return dom_.number_float(value, text);
  }
  bool string(Json::string_t& value) { return dom_.string(value); }
  bool binary(Json::binary_t& value) { return dom_.binary(value); }
  bool start_object(std::size_t size) { return dom_.start_object(size); }
  bool key(Json::string_t& value) { return dom_.key(value); }
  bool end_object() { return dom_.end_object(); }
  bool start_array(std::size_t size) { return dom_.start_array(size); }
  bool end_array() { return dom_.end_array(); }
  template <typename Exception>
  bool parse_error(std::size_t position, const std::string& /*last_token*/,
                   const Exception& e) {
    failed = true;
    byte = position;
    // Whatever the split above made of an odd token, the message is
    // printable and short.
    what = sdp::internal::Printable(CleanJsonMessage(e.what()), 400);
    return false;
  }

  bool failed = false;
  size_t byte = 0;
  std::string what = "invalid JSON";

 private:
  nlohmann::detail::json_sax_dom_parser<Json> dom_;
};

}  // namespace

bool ReadFile(const std::string& path, std::string* text, std::string* error) {
  // A directory opens as a stream that reads as empty ("unexpected end of
  // input"); say what it is instead.
  struct stat info;
  if (stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode)) {
    *error = path + ": is a directory, not a file";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open file for reading";
    return false;
  }
  // Straight into `text` (a stringstream held a second copy).
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size >= 0 && in) {
    text->resize(static_cast<size_t>(size));
    in.read(text->data(), size);
    if (in.gcount() == size) return true;
    in.clear();
    in.seekg(0, std::ios::beg);
  }
  std::ostringstream buffer;  // Not seekable (e.g. a pipe).
  buffer << in.rdbuf();
  if (in.bad()) {
    *error = path + ": read error";
    return false;
  }
  *text = buffer.str();
  return true;
}

bool WriteFile(const std::string& path, const std::string& text,
               std::string* error) {
  std::ofstream out(path, std::ios::binary);
  if (!out) {
    *error = path + ": cannot open file for writing";
    return false;
  }
  out << text;
  out.close();
  if (!out) {
    *error = path + ": write error";
    return false;
  }
  return true;
}

bool ParseJson(const std::string& text, const std::string& source, Json* json,
               std::string* error) {
  DomWithErrorPosition sax(json);
  const bool ok = Json::sax_parse(text, &sax);
  if (ok && !sax.failed) return true;
  const size_t byte = sax.byte;
  const std::string& what = sax.what;
  int line = 1, column = 1;
  for (size_t i = 0; i + 1 < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  *error = source + ":" + std::to_string(line) + ":" + std::to_string(column) +
           ": JSON syntax error: " + what;
  return false;
}

bool JsonReader::Fail(const std::string& path, const std::string& message) {
  if (error_.empty()) {
    // The path holds the input's keys: print at most an excerpt.
    error_ = source_ + ": " +
             (path.empty() ? "/" : sdp::internal::Escape(path)) + ": " +
             message;
  }
  return false;
}

bool JsonReader::RequireObject(const Json& value, const std::string& path) {
  if (!value.is_object()) return Fail(path, "expected a JSON object");
  return true;
}

bool JsonReader::CheckFormatAndVersion(const Json& root,
                                       const std::string& format, int version) {
  if (root.contains("format")) {
    std::string given;
    if (!GetString(root, "", "format", &given)) return false;
    if (given != format) {
      return Fail("/format", "expected \"" + format + "\", got " +
                                 sdp::internal::Quote(given));
    }
  }
  if (root.contains("version")) {
    int given = 0;
    if (!GetInt(root, "", "version", &given)) return false;
    if (given != version) {
      return Fail("/version", "unsupported version " + std::to_string(given) +
                                  " (this library reads version " +
                                  std::to_string(version) + ")");
    }
  }
  return true;
}

bool JsonReader::CheckKnownFields(const Json& object, const std::string& path,
                                  std::initializer_list<const char*> known) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    bool ok = false;
    for (const char* key : known) ok = ok || it.key() == key;
    if (ok) continue;
    std::string expected;
    for (const char* key : known) {
      expected += (expected.empty() ? "" : ", ") + std::string(key);
    }
    return Fail(path, "unknown field " + sdp::internal::Quote(it.key()) +
                          " (expected " + expected + ")");
  }
  return true;
}

bool JsonReader::GetString(const Json& object, const std::string& path,
                           const char* key, std::string* value) {
  auto it = object.find(key);
  if (it == object.end()) {
    return Fail(path, std::string("missing field '") + key + "'");
  }
  if (!it->is_string()) {
    return Fail(path + "/" + key, "expected a string");
  }
  *value = it->get<std::string>();
  return true;
}

bool JsonReader::AsNumber(const Json& value, const std::string& path,
                          double* number) {
  if (!value.is_number()) return Fail(path, "expected a number");
  *number = value.get<double>();
  if (!std::isfinite(*number)) return Fail(path, "number is not finite");
  return true;
}

bool JsonReader::GetNumber(const Json& object, const std::string& path,
                           const char* key, double* value) {
  auto it = object.find(key);
  if (it == object.end()) {
    return Fail(path, std::string("missing field '") + key + "'");
  }
  return AsNumber(*it, path + "/" + key, value);
}

bool JsonReader::GetInt(const Json& object, const std::string& path,
                        const char* key, int* value) {
  auto it = object.find(key);
  if (it == object.end()) {
    return Fail(path, std::string("missing field '") + key + "'");
  }
  if (!it->is_number_integer()) {
    return Fail(path + "/" + key, "expected an integer");
  }
  const bool in_range =
      it->is_number_unsigned()
          ? it->get<std::uint64_t>() <= static_cast<std::uint64_t>(INT_MAX)
          : it->get<std::int64_t>() >= INT_MIN &&
                it->get<std::int64_t>() <= INT_MAX;
  if (!in_range) {
    return Fail(path + "/" + key,
                "integer out of range [-2147483648, 2147483647]");
  }
  *value = it->get<int>();
  return true;
}

bool JsonReader::AsNumbers(const Json& value, const std::string& path, int n,
                           double* numbers) {
  if (!value.is_array() || static_cast<int>(value.size()) != n) {
    return Fail(path, "expected an array of " + std::to_string(n) + " numbers");
  }
  for (int i = 0; i < n; ++i) {
    if (!AsNumber(value[i], path + "/" + std::to_string(i), &numbers[i])) {
      return false;
    }
  }
  return true;
}

bool ReadUnits(const Json& root, JsonReader* reader, double* mm_per_unit,
               double* rad_per_unit) {
  *mm_per_unit = 1.0;
  *rad_per_unit = M_PI / 180.0;
  auto it = root.find("units");
  if (it == root.end()) return true;
  if (!reader->RequireObject(*it, "/units")) return false;
  if (!reader->CheckKnownFields(*it, "/units", {"length", "angle"})) {
    return false;
  }
  auto length = it->find("length");
  if (length != it->end()) {
    if (!length->is_string()) {
      return reader->Fail("/units/length", "expected a string");
    }
    const std::string unit = length->get<std::string>();
    if (unit == "mm") {
      *mm_per_unit = 1.0;
    } else if (unit == "cm") {
      *mm_per_unit = 10.0;
    } else if (unit == "m") {
      *mm_per_unit = 1000.0;
    } else if (unit == "in") {
      *mm_per_unit = 25.4;
    } else {
      return reader->Fail("/units/length", "unknown length unit " +
                                               sdp::internal::Quote(unit) +
                                               " (use mm, cm, m or in)");
    }
  }
  auto angle = it->find("angle");
  if (angle != it->end()) {
    if (!angle->is_string()) {
      return reader->Fail("/units/angle", "expected a string");
    }
    const std::string unit = angle->get<std::string>();
    if (unit == "deg") {
      *rad_per_unit = M_PI / 180.0;
    } else if (unit == "rad") {
      *rad_per_unit = 1.0;
    } else {
      return reader->Fail("/units/angle", "unknown angle unit " +
                                              sdp::internal::Quote(unit) +
                                              " (use deg or rad)");
    }
  }
  return true;
}

}  // namespace io_internal
}  // namespace ceres_ik
