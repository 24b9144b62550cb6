// Cable-robot experiments: an experiment config with "robot" (config/robots/) in
// place of "mechanism", turned into one Loop per plant × variant. The same Loop,
// SimRig, Recorder and outputs as the L-shape's (hardware/experiment/experiment.h, which
// dispatches here; the shared run types: prepared_run.h); only the plant, sensors, controller and report differ.
//
//   { "name", "title", "robot": "robots/feriba3.json",
//     "plants": ["rigid", "elastic"],        rigid: eq. 7-6; elastic: cables as springs,
//                                            drives with inertia (model/cable_robot_plant.h)
//     "plant_overrides": { "mass_scale": 1.2, "inertia_scale": 1.2, "max_step": 1e-4 },
//                                            the plant only (the controller keeps the design m, I)
//     "sensors": [ { "state": "phi1", "quantum": 3.8e-4, "noise_std": 0, "delay_samples": 0 } … ],
//                                            default: the m motor encoders, ideal
//     "actuator_delay_samples": 0,
//     "controller": { "type": "cable_lqr", "Q": [qx, qy, qθ, qvx, qvy, qω], "L": [l1, l2, l3],
//                     "discrete": false,     true: the discrete LQR at Ts (a continuous gain the
//                                            sampled loop cannot follow is refused)
//                     "stretch_compensation": false,   (cable_tracking_controller.h)
//                     "tension": { "method": "closed_form", "t_min": 0.5, "t_max": 3.5 },
//                     "estimator": { "type": "kalman", "accel_std": 2, "pose_std": [2e-5, 2e-5, 1e-3] } }
//                 | { "type": "cable_feedforward", "tension": …, "estimator": … }   (open loop)
//                                            tension limits default to the robot's
//     "variants": [ { "label": "open_loop", "controller": { "type": "cable_feedforward" },
//                     "plant_overrides": { … } } ],
//     "scenario": { "duration", "Ts", "trajectory": { … hardware/planar_trajectory.h … } },
//     "report": { "tracking": {} } }     per run: RMS / max error in x, y, θ; tensions
//
// Live (RunOptions::live_inputs): node 1 is the disc centre, pulled in the plane.
// Every run starts at rest at the trajectory's start pose, its cables at the
// tensions the tension calculation gives for zero wrench there. Paths are relative
// to the config directory; errors name the field ("experiment.controller.Q[2]: …").
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "control/controller.h"
#include "hardware/experiment/prepared_run.h"
#include "model/cable_robot.h"

namespace flexlab {

/// True when the config describes a cable-robot experiment (it names a "robot").
bool is_cable_experiment(const nlohmann::json& config);

/// A cable controller from its JSON spec (see above) for the design robot, the loop
/// period Ts and the rig's measurement labels (the encoders "phi1" … must be among them).
std::shared_ptr<Controller> design_cable_controller(const nlohmann::json& spec, const CableRobot& robot, double Ts,
                                                    const std::vector<std::string>& measurement_labels,
                                                    const std::string& path);

/// The runs of a cable experiment, validated and built, not run.
struct PreparedCableRuns {
  std::shared_ptr<const CableRobot> robot;  // the design robot
  std::vector<ExperimentRun> runs;
  std::vector<nlohmann::json> run_info;    // per run: label, plant, variant, controller, Ts
  std::vector<PreparedRun> parts;          // per run: what a live session changes
  nlohmann::json summary;                  // name, title, robot
};
PreparedCableRuns prepare_cable_runs(const nlohmann::json& config, const std::string& config_dir,
                                     const RunOptions& options);

/// Tracking figures of one finished run: per axis (x, y, θ) the RMS and max |error|
/// of the true pose (on a real rig: the controller's estimate; "pose_source") against
/// the reference [m, rad]; the commanded tensions' min and
/// max [N]; infeasible periods; the peak applied motor torque [N·m].
nlohmann::json cable_tracking_report(const ExperimentRun& run);

}  // namespace flexlab
