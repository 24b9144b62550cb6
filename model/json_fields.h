// Reading config JSON with errors that name the field: every failure throws
// std::invalid_argument("<path>: <what is wrong>"), e.g.
// "mechanism.joints[0].axis: expected 3 numbers".
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>

namespace flexlab {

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

/// Parses a file; throws std::invalid_argument naming the file on I/O or syntax errors.
nlohmann::json json_load_file(const std::string& file);

}  // namespace flexlab
