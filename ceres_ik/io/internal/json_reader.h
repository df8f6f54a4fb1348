// Small helpers for reading project JSON files with errors that name the file
// and the JSON path of the offending value (e.g. "hand.json: /joints/3/dofs/0
// /axis: expected 3 numbers"). Parse errors carry line and column. Internal:
// nlohmann::json does not appear in public headers.
#ifndef CERES_IK_IO_INTERNAL_JSON_READER_H_
#define CERES_IK_IO_INTERNAL_JSON_READER_H_

#include <cmath>
#include <initializer_list>
#include <string>

#include "Eigen/Core"
#include "nlohmann/json.hpp"

namespace ceres_ik {
namespace io_internal {

using Json = nlohmann::json;

// Reads a whole file; false with a message if it cannot be opened.
bool ReadFile(const std::string& path, std::string* text, std::string* error);
bool WriteFile(const std::string& path, const std::string& text,
               std::string* error);

// Parses `text`; on a syntax error reports "source:line:column: message".
bool ParseJson(const std::string& text, const std::string& source, Json* json,
               std::string* error);

// Collects the first error of a sequence of reads, prefixed with the source
// name and the JSON path.
class JsonReader {
 public:
  explicit JsonReader(std::string source) : source_(std::move(source)) {}

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  // Records an error at `path` (first one wins); always returns false.
  bool Fail(const std::string& path, const std::string& message);

  // Each returns false (and records the error) if the member is missing or
  // has the wrong type. `path` is the JSON path of `object`.
  bool RequireObject(const Json& value, const std::string& path);
  // Every member of `object` is one of `known` (a misspelt "unit" must not
  // be ignored); false with "unknown field 'x' (expected a, b, c)".
  bool CheckKnownFields(const Json& object, const std::string& path,
                        std::initializer_list<const char*> known);
  // Optional top-level "format" and "version": when present they must be
  // `format` and `version`.
  bool CheckFormatAndVersion(const Json& root, const std::string& format,
                             int version);
  bool GetString(const Json& object, const std::string& path, const char* key,
                 std::string* value);
  bool GetNumber(const Json& object, const std::string& path, const char* key,
                 double* value);
  // An integer that fits an int (4294967297 is an error, not 1).
  bool GetInt(const Json& object, const std::string& path, const char* key,
              int* value);
  // A finite number at `value` itself.
  bool AsNumber(const Json& value, const std::string& path, double* number);
  // An array of exactly n finite numbers.
  bool AsNumbers(const Json& value, const std::string& path, int n,
                 double* numbers);
  bool AsVector3(const Json& value, const std::string& path,
                 Eigen::Vector3d* v) {
    return AsNumbers(value, path, 3, v->data());
  }

 private:
  std::string source_;
  std::string error_;
};

// Length and angle units of the "units" object: millimetres per unit and
// radians per unit. Defaults mm and deg.
bool ReadUnits(const Json& root, JsonReader* reader, double* mm_per_unit,
               double* rad_per_unit);

}  // namespace io_internal
}  // namespace ceres_ik

#endif  // CERES_IK_IO_INTERNAL_JSON_READER_H_
