// Experiment: a thesis experiment (or any scripted run) as JSON in
// config/experiments/, turned into one Loop per plant × variant and run in batch.
//
//   { "name", "title", "mechanism": "mechanisms/lshape.json",
//     "mechanism_overrides": { "E_scale", "rho_scale", "length_scale", "elements_per_beam",
//                              "zero_gravity", "zero_damping", "damping_scale" },   design model and plant
//     "plant_overrides": { … the same keys … },   the plant only (robustness: the
//                                                 controller keeps the nominal model)
//     "q0_deg": [90],                    start at the static equilibrium there
//     "plants": ["nonlinear", "linear"], one run each (linear: about q0)
//     "solver": { "rtol", "atol_position", "atol_velocity", "max_step" },
//     "torque_limit": 20,                the rig's actuator saturation [N·m] (0: none)
//     "actuator_delay_samples": 1,       the simulated rig's command acts this many periods
//                                        late, as a real rig's does (0: at once; a network
//                                        rig brings its own)
//     "noise_seed": 0,                   the seed of the simulated sensors' noise (std::mt19937_64)
//     "controller": { "type": "open_loop" | "lqr" | "mpc" | "pid", … }
//                                        (hardware/experiment/controller_design.h), designed on the
//                                        linear model at q0 for the loop period Ts
//     "variants": [ { "label": "Hc2", "controller": { patch }, "plant_overrides": { … },
//                     "Ts": 0.001 } ],   optional: one run per variant and plant; the
//                                        patch merges into "controller" (a different
//                                        "type" replaces it); runs are "<label>_<plant>"
//     "sensors": [ { "state": "q", "noise_std", "quantum", "delay_samples",
//                    "derivative": false } ]     (true: the state's rate, e.g. a joint
//                                                 accelerometer on "dq", labelled "ddq")
//                                        (none: every state, ideal — H = I),
//     "observer": { "type": "kalman", "process_noise", "measurement_noise": […],
//                   "initial_error": { "q": 0.01 } },   (recorded alongside; measures the sensors)
//     "scenario": { … scenario_from_json … },
//     "report": { "compare": { "signals": ["q", "u11"], "at": [0.4] },
//                 "observer": { "signals": ["q", "u19"], "at": [0.2, 0.4], "tolerance": 0.01,
//                               "window": 0.4 },   (settle time judged on t <= window)
//                 "step": { "signal": "q", "vibration": ["u7", "u25"], "tolerance": 0.02 } } }
//
// Paths are relative to the config directory. Every controller is designed before
// anything runs, so a bad variant fails the whole config with its field named. The
// summary (JSON) holds the figures the report asks for, computed from the recorded
// samples ("step": hardware/experiment/step_metrics.h, per run).
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hardware/experiment/prepared_run.h"
#include "model/erls_plant.h"

namespace flexlab {

/// An experiment validated, its controllers designed and its Loops built, not run.
struct PreparedExperiment;

/// Validates the whole config (std::invalid_argument naming the field,
/// "experiment.observer.measurement_noise: …"), designs every controller and builds
/// every Loop: what can be refused is refused here, before any time is spent.
std::shared_ptr<PreparedExperiment> prepare_experiment(const nlohmann::json& config,
                                                       const std::string& config_dir,
                                                       const RunOptions& options = {});

std::size_t prepared_run_count(const PreparedExperiment& prepared);
PreparedRun prepared_run(const PreparedExperiment& prepared, std::size_t i);
/// A plant of the same kind as run i with other overrides, for a live change of
/// its parameters (the mesh must stay: std::invalid_argument otherwise), and its
/// mechanism in *geometry when given (for PlantGeometry::set).
std::shared_ptr<Plant> make_run_plant(const PreparedExperiment& prepared, std::size_t i,
                                      const MechanismOverrides& overrides,
                                      std::shared_ptr<const Mechanism>* geometry = nullptr);
/// Control periods over all runs of a prepared experiment (its cost).
long prepared_samples(const PreparedExperiment& prepared);
/// Recorded values over all runs: Σ periods × columns (8 bytes each in memory, about
/// 20 as CSV text).
double prepared_values(const PreparedExperiment& prepared);
/// Runs every Loop of a prepared experiment (once) and computes the report. `stop`
/// (Loop::run_batch) ends a run early with its reason; the later runs do not start.
ExperimentResult run_prepared(PreparedExperiment& prepared, const std::function<std::string()>& stop = {});
/// prepare_experiment + run_prepared.
ExperimentResult run_experiment(const nlohmann::json& config, const std::string& config_dir);

/// Writes <out>/<name>_<plant>.csv for every run and <out>/<name>_summary.json;
/// returns the written paths.
std::vector<std::string> write_experiment_outputs(const ExperimentResult& r,
                                                  const std::string& out_dir);

}  // namespace flexlab
