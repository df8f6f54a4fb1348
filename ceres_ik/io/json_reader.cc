#include "ceres_ik/io/internal/json_reader.h"

#include <sys/stat.h>

#include <climits>
#include <cstdint>
#include <fstream>
#include <sstream>

#include "sdp/internal/quote.h"

namespace ceres_ik {
namespace io_internal {
namespace {

// Records where the first error is. A number too large for a double (e.g.
// 1e999, out_of_range.406) reaches this callback with its position like a
// syntax error does, but the exception a throwing parse raises for it carries
// no byte offset.
class ErrorPosition : public nlohmann::json_sax<Json> {
 public:
  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return true; }
  bool key(string_t&) override { return true; }
  bool end_object() override { return true; }
  bool start_array(std::size_t) override { return true; }
  bool end_array() override { return true; }
  bool parse_error(std::size_t position, const std::string&,
                   const Json::exception& e) override {
    byte = position;
    what = e.what();
    return false;
  }

  size_t byte = 0;
  std::string what = "invalid JSON";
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
  std::ostringstream buffer;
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

namespace {

// nlohmann's message without "[json.exception.parse_error.101] parse error at
// line 1, column 3: ", its quoted input ("last read: '...'") cut to a short,
// printable excerpt, and a hint for the non-JSON literals NaN and Infinity.
std::string CleanJsonMessage(std::string what) {
  const std::string::size_type column = what.find(", column ");
  if (column != std::string::npos) {
    const std::string::size_type colon = what.find(": ", column);
    if (colon != std::string::npos) what = what.substr(colon + 2);
  } else if (what.rfind("[json.exception.", 0) == 0 &&
             what.find("] ") != std::string::npos) {
    what = what.substr(what.find("] ") + 2);
  }
  // nlohmann quotes the input it choked on ("last read: '...'", "number
  // overflow parsing '...'"), up to the whole token: keep an excerpt.
  const std::string::size_type open = what.find('\'');
  if (open != std::string::npos) {
    std::string::size_type close = what.find("'; expected", open + 1);
    if (close == std::string::npos) close = what.rfind('\'');
    if (close > open) {
      const std::string token = what.substr(open + 1, close - open - 1);
      std::string hint;
      const std::string::size_type last = token.find_last_of("[{,: \t\r\n");
      const size_t start = last == std::string::npos ? 0 : last + 1;
      if (start < token.size() &&
          std::string("NnIi").find(token[start]) != std::string::npos) {
        hint = " (NaN and Infinity are not JSON numbers)";
      }
      what = what.substr(0, open) + sdp::internal::Quote(token) +
             what.substr(close + 1) + hint;
    }
  }
  return what;
}

}  // namespace

bool ParseJson(const std::string& text, const std::string& source, Json* json,
               std::string* error) {
  // One parse: a syntax error's exception carries its byte offset. A number
  // too large for a double (e.g. 1e999, out_of_range.406) does not, so only
  // then a SAX pass finds the position.
  size_t byte = 0;
  std::string what;
  try {
    *json = Json::parse(text);
    return true;
  } catch (const Json::parse_error& e) {
    byte = e.byte;
    what = e.what();
  } catch (const Json::exception& e) {
    ErrorPosition sax;
    Json::sax_parse(text, &sax);
    byte = sax.byte;
    what = sax.what.empty() ? e.what() : sax.what;
  }
  what = CleanJsonMessage(what);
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
      return Fail("/format",
                  "expected \"" + format + "\", got \"" + given + "\"");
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
      return reader->Fail("/units/length", "unknown length unit '" + unit +
                                               "' (use mm, cm, m or in)");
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
      return reader->Fail("/units/angle",
                          "unknown angle unit '" + unit + "' (use deg or rad)");
    }
  }
  return true;
}

}  // namespace io_internal
}  // namespace ceres_ik
