// The pieces of a prepared run, shared by both kinds of experiment (the mechanism's,
// hardware/experiment/experiment.h, and the cable robot's, cable/cable_experiment.h):
// how a run's Loop is built (RunOptions), a finished run (ExperimentRun), and what a
// live session changes while it runs (PreparedRun). Plain data; the preparers fill it.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hardware/experiment/controller_design.h"
#include "hardware/experiment/plant_geometry.h"
#include "hardware/experiment/retune.h"
#include "hardware/loop.h"
#include "hardware/sim_rig.h"
#include "model/mechanism.h"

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

/// What a live session needs to change run i of a prepared experiment while it
/// runs: its Loop and rig, the design context for retune(), the controller spec,
/// and how its plant was made. Pointers stay valid while `prepared` lives.
struct PreparedRun {
  std::string label;
  // A cable-robot run (hardware/experiment/cable/cable_experiment.h) has no mechanism, geometry, linear
  // model or q0: its robot and its plant's overrides (JSON) stand in for them.
  std::shared_ptr<const CableRobot> cable_robot{};
  nlohmann::json cable_plant_overrides{};
  std::shared_ptr<Loop> loop;
  std::shared_ptr<SimRig> rig;
  const Mechanism* mechanism = nullptr;  // the design model's mechanism
  std::shared_ptr<PlantGeometry> geometry;  // the plant's mechanism (drawing, spring pull)
  DesignContext design;
  ControllerDesigner designer;  // spec → this run's controller (hardware/experiment/retune.h): every live change's route
  nlohmann::json controller_spec;
  std::string plant_kind;                // "nonlinear" | "linear"
  MechanismOverrides plant_overrides;    // the plant's (absolute, not relative to the design model)
  Eigen::VectorXd q0;                    // [rad]
};
}  // namespace flexlab
