// Reading config JSON with errors that name the field: every failure throws a
// FieldError (model/field_error.h; a std::invalid_argument) {path, what is wrong},
// what() "<path>: <what is wrong>", e.g. "mechanism.joints[0].axis: expected 3 numbers".
#pragma once

#include <Eigen/Dense>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>

namespace flexlab {

/// Throws FieldError(path, what).
[[noreturn]] void json_error(const std::string& path, const std::string& what);

/// The member `key` of object `j` (at `path`); throws if j is not an object or
/// the member is missing.
const nlohmann::json& json_require(const nlohmann::json& j, const std::string& key,
                                   const std::string& path);

/// A finite number; `fallback` is used when the member is absent (pass NaN to
/// make it required). min/max bound it inclusively.
double json_number(const nlohmann::json& j, const std::string& key, const std::string& path,
                   double fallback, double min = -1e300, double max = 1e300);

/// An integer within [min, max]; `fallback` when absent (required if absent and
/// fallback < min).
long json_integer(const nlohmann::json& j, const std::string& key, const std::string& path,
                  long fallback, long min, long max);

std::string json_string(const nlohmann::json& j, const std::string& key, const std::string& path,
                        const std::string& fallback = "\x01required");

/// A boolean; `fallback` when absent.
bool json_bool(const nlohmann::json& j, const std::string& key, const std::string& path, bool fallback);

/// Three finite numbers.
Eigen::Vector3d json_vector3(const nlohmann::json& j, const std::string& key,
                             const std::string& path);

/// Throws unless `j` is an object whose keys are all in `allowed`:
/// "<path>: must be an object, got array", "<path>.<key>: unknown field<what> (expected one of: a, b)".
void json_check_keys(const nlohmann::json& j, const std::string& path, std::initializer_list<const char*> allowed,
                     const std::string& what = "");

/// The member `key` of object `j`, or nullptr when absent.
const nlohmann::json* json_member(const nlohmann::json& j, const char* key);

/// A value that must be a finite number ("<path>: must be a number, got string",
/// "<path>: must be finite, got inf").
double json_to_number(const nlohmann::json& v, const std::string& path);

/// A number as error messages print it ("%.10g").
std::string json_number_text(double v);

/// Checks of a value read before: "<path>: must be finite, got inf", "… must be > 0, got 0",
/// "… must be >= 0, got -1".
void json_check_finite(double v, const std::string& path);
void json_check_positive(double v, const std::string& path);
void json_check_non_negative(double v, const std::string& path);

/// Member `key` as json_to_number, or `fallback` when absent.
double json_number_or(const nlohmann::json& j, const char* key, const std::string& path, double fallback);

/// Parses a file; throws std::invalid_argument naming the file on I/O or syntax errors.
nlohmann::json json_load_file(const std::string& file);

}  // namespace flexlab
