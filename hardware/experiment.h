// Experiment: a thesis experiment (or any scripted run) as JSON in
// config/experiments/, turned into one Loop per plant variant and run in batch.
//
//   { "name", "title", "mechanism": "mechanisms/lshape.json",
//     "mechanism_overrides": { "E_scale", "rho_scale", "length_scale", "elements_per_beam",
//                              "zero_gravity", "zero_damping" },
//     "q0_deg": [90],                    start at the static equilibrium there
//     "plants": ["nonlinear", "linear"], one run each (linear: about q0)
//     "solver": { "rtol", "atol_position", "atol_velocity", "max_step" },
//     "controller": { "type": "open_loop", "torque": "equilibrium" | [N·m …] },
//     "sensors": [ { "state": "q", "noise_std", "quantum", "delay_samples" } ],
//     "observer": { "type": "kalman", "process_noise", "measurement_noise": […],
//                   "initial_error": { "q": 0.01 } },   (measures the sensors)
//     "scenario": { … scenario_from_json … },
//     "report": { "compare": { "signals": ["q", "u11"], "at": [0.4] },
//                 "observer": { "signals": ["q", "u19"], "at": [0.2, 0.4], "tolerance": 0.01,
//                               "window": 0.4 } } }   (settle time judged on t <= window)
//
// Paths are relative to the config directory. The summary (JSON) holds the
// figures the report asks for, computed from the recorded samples.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hardware/loop.h"

namespace flexlab {

struct ExperimentRun {
  std::string plant;            // "nonlinear" or "linear"
  std::shared_ptr<Loop> loop;   // holds the recorder
  LoopResult result;
};

struct ExperimentResult {
  std::string name;
  std::vector<ExperimentRun> runs;
  nlohmann::json summary;
  bool ok() const;
};

/// Validates the whole config first (std::invalid_argument naming the field,
/// "experiment.observer.measurement_noise: …"), then runs every plant.
ExperimentResult run_experiment(const nlohmann::json& config, const std::string& config_dir);

/// Writes <out>/<name>_<plant>.csv for every run and <out>/<name>_summary.json;
/// returns the written paths.
std::vector<std::string> write_experiment_outputs(const ExperimentResult& r,
                                                  const std::string& out_dir);

}  // namespace flexlab
