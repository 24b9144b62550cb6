// The parts of an experiment config both kinds of experiment share
// (hardware/experiment/experiment.h for the L-shape, hardware/experiment/cable/cable_experiment.h for the cable
// robot): the name and the variants' labels (they name files: file_name_safe), the
// cost caps on variants and plants, the sensors, read against the plant's state labels
// (the L-shape's "q", "u19" …, the cable robot's "phi1" …), and a variant's controller.
//   "sensors": [ { "state": "q", "noise_std": 0, "quantum": 0, "delay_samples": 0,
//                  "derivative": false } ]
// Errors name the field ("experiment.sensors[1].state: unknown state \"qq\" (use …)").
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hardware/sim_rig.h"

namespace flexlab {

/// Variants one experiment may list (each is designed and built before any runs).
inline constexpr std::size_t kMaxVariants = 64;

/// The experiment's "name" (required; it names files).
std::string experiment_name(const nlohmann::json& config, const std::string& path);

/// The "variants" array (at path.variants): non-empty, at most kMaxVariants.
const nlohmann::json& variants_array(const nlohmann::json& config, const std::string& path);

/// Variant i's "label" (at `vp`): it names files, and no earlier variant has it.
std::string variant_label(const nlohmann::json& variant, const std::string& vp,
                          const std::vector<std::string>& earlier);

/// The sensors listed in `sensors` (an array at `path`); `hint` ends the unknown-state
/// error (Mechanism::state_label_hint: "use u7 … u30, q, du7 … du30, dq").
std::vector<SensorSpec> sensors_from_json(const nlohmann::json& sensors, const std::vector<std::string>& state_labels,
                                          const std::string& path, const std::string& hint);

/// The "plants" of a config (an array of names among `kinds`, each at most once, default
/// `kinds[0]` alone): "<path>: expected [\"a\", \"b\"] or a subset", "<path>[1]: expected \"a\"
/// or \"b\"", "<path>[2]: \"a\" is listed twice".
std::vector<std::string> plants_from_json(const nlohmann::json& config, const std::string& path,
                                          const std::vector<std::string>& kinds);

/// A run's label: "<variant>_<plant kind>", or the plant kind alone for an experiment
/// without variants (variant ""). The one rule: prepare_experiment, the cable robot's
/// and GET /api/experiments all name runs by it.
std::string run_label(const std::string& variant, const std::string& plant_kind);

/// The plant kinds of an experiment config (its "plants", default: the first): a
/// mechanism's among nonlinear, linear; a cable robot's (a config with "robot") among
/// rigid, elastic.
std::vector<std::string> experiment_plants(const nlohmann::json& config, const std::string& path);

/// The labels of an experiment config's runs, variants × plants in run order, as the
/// preparers name them (run_label); throws FieldError as they do for a bad "plants",
/// "variants" or a variant's "label".
std::vector<std::string> experiment_run_labels(const nlohmann::json& config, const std::string& path);

/// A variant's controller: its "controller" patches the base one (JSON merge patch),
/// or replaces it when it names another "type".
nlohmann::json variant_controller(const nlohmann::json& base, const nlohmann::json& variant);

}  // namespace flexlab
