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
//     "controller": { "type": "open_loop" | "lqr" | "mpc" | "pid", … }
//                                        (hardware/controller_design.h), designed on the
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
// samples ("step": hardware/step_metrics.h, per run).
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hardware/controller_design.h"
#include "hardware/loop.h"
#include "hardware/plant_geometry.h"
#include "hardware/retune.h"
#include "hardware/sim_rig.h"
#include "model/erls_plant.h"

namespace flexlab {

struct CableRobot;

struct ExperimentRun {
  std::string plant;            // run label: "nonlinear", "linear" or "<variant>_<plant>"
  std::shared_ptr<Loop> loop;   // holds the recorder
  LoopResult result;
};

struct ExperimentResult {
  std::string name;
  std::vector<ExperimentRun> runs;
  nlohmann::json summary;
  bool ok() const;
};

/// An experiment validated, its controllers designed and its Loops built, not run.
struct PreparedExperiment;

/// How prepare_experiment builds its Loops. The defaults make batch runs that
/// record every sample; a live session asks for one unbounded, paced run.
struct RunOptions {
  std::string only_run{};              // build only the run with this label; "" = every run
  bool first_run_only = false;         // build only the first run (when only_run is "")
  std::shared_ptr<Clock> clock{};      // empty: BatchClock
  bool unbounded = false;              // LoopSetup::unbounded
  bool keep_samples = true;            // LoopSetup::keep_samples
  std::shared_ptr<SampleSink> sink{};  // LoopSetup::sink
  bool live_inputs = false;            // give each Loop LiveInputs (spring pull through node_poses)
  std::vector<std::string> extra_signals{};  // LoopSetup::extra_signals (mechanism runs)
  /// A hardware run: the Loop runs against the rig this returns instead of the simulated
  /// one, which it is given (the run's model twin, kept in PreparedRun::rig: its sensors
  /// and torque limit are the experiment's) with the period Ts. Called once, after the
  /// controller is designed; one run only (only_run or first_run_only). The rig must
  /// measure the twin's sensors, in order, and drive as many actuators
  /// (std::invalid_argument otherwise).
  std::function<std::shared_ptr<Rig>(const SimRig& twin, double Ts)> make_rig{};
  /// Called before each controller design and at each iteration of a long one (D-K);
  /// it may throw to stop preparing (the server's deadline). Empty: none.
  std::function<void()> check{};
};

/// The rig make_rig returned, checked against its twin: the same measurement labels
/// in order and as many actuators (std::invalid_argument "rig: measures […] …" otherwise).
std::shared_ptr<Rig> checked_hardware_rig(std::shared_ptr<Rig> hw, const SimRig& twin);

/// Validates the whole config (std::invalid_argument naming the field,
/// "experiment.observer.measurement_noise: …"), designs every controller and builds
/// every Loop: what can be refused is refused here, before any time is spent.
std::shared_ptr<PreparedExperiment> prepare_experiment(const nlohmann::json& config,
                                                       const std::string& config_dir,
                                                       const RunOptions& options = {});

/// What a live session needs to change run i of a prepared experiment while it
/// runs: its Loop and rig, the design context for retune(), the controller spec,
/// and how its plant was made. Pointers stay valid while `prepared` lives.
struct PreparedRun {
  std::string label;
  // A cable-robot run (hardware/cable_experiment.h) has no mechanism, geometry, linear
  // model or q0: its robot and its plant's overrides (JSON) stand in for them.
  std::shared_ptr<const CableRobot> cable_robot{};
  nlohmann::json cable_plant_overrides{};
  std::shared_ptr<Loop> loop;
  std::shared_ptr<SimRig> rig;
  const Mechanism* mechanism = nullptr;  // the design model's mechanism
  std::shared_ptr<PlantGeometry> geometry;  // the plant's mechanism (drawing, spring pull)
  DesignContext design;
  ControllerDesigner designer;  // spec → this run's controller (hardware/retune.h): every live change's route
  nlohmann::json controller_spec;
  std::string plant_kind;                // "nonlinear" | "linear"
  MechanismOverrides plant_overrides;    // the plant's (absolute, not relative to the design model)
  Eigen::VectorXd q0;                    // [rad]
};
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
