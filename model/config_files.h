// Config files a client may name — the one gate for every path that reaches the
// program from outside: an experiment's "mechanism" and "robot", a preset, a
// mechanism, robot or experiment name in a query or a command. A name is 1 … 64
// letters, digits, '_' or '-' (no '/', no '.', so no "..", no absolute path); the file
// is <config_dir>/<folder>/<name>.json and must be a regular file that stays inside
// <config_dir>/<folder> once symbolic links are resolved. Errors are
// std::invalid_argument("<field>: …") and show the relative reference only, never a
// path of the machine.
#pragma once

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>

namespace flexlab {

/// A well-formed name with no such config file ("<field>: no mechanisms/x.json").
struct ConfigNotFound : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

/// The file of config `name` in `folder` ("mechanisms", "robots", "experiments").
std::string config_file(const std::string& config_dir, std::string_view folder, std::string_view name,
                        const std::string& field);

/// An experiment's reference "<folder>/<name>.json" (e.g. "mechanisms/lshape.json") → config_file.
std::string config_reference(const std::string& config_dir, std::string_view folder, std::string_view ref,
                             const std::string& field);

/// Reads and parses a file found by the two above; errors name `shown` (its relative
/// reference), not the file. A config with "extends": "<name>" is that sibling config
/// of its folder (found by config_file) patched by the rest of it (JSON merge patch:
/// objects merge, anything else replaces); at most 4 deep, a circle is an error.
nlohmann::json load_config(const std::string& file, const std::string& shown, const std::string& field);

/// A name that may become part of a file name (an experiment's name, a variant's
/// label): 1 … 64 letters, digits, '_', '-', '+' or '.', not starting with '.'.
bool file_name_safe(std::string_view name);

}  // namespace flexlab
