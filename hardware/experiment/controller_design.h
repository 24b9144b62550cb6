// Controller design from JSON: where a mechanism (model/) meets a control law
// (control/). One function turns a controller spec into a running Controller for
// a mechanism linearized at a design angle, at the Loop's period Ts; the same
// function serves experiments, the CLI and live retuning.
//
//   { "type": "open_loop", "torque": "equilibrium" | [N·m …] }
//   { "type": "lqr", "discrete": false,
//     "weights": { "u": 1e6, "du": 1, "q": 4e4, "dq": 10, "overrides": { "u25": 1e8 } },
//     "R": 1.0, "torque_limit": 20,                   LQR, full state (H = I)
//     "estimator": { "process_noise", "measurement_noise": […] },   → LQG (measures the rig's sensors)
//     "input_delay": 0 }   periods between a measurement and its command acting (a real rig: 1);
//                          the law acts on the model's prediction that far ahead (state_feedback.h)
//   { "type": "mpc", "Hp": 20, "Hc": 5, "outputs": ["q", "u19"], "Q": [1e3, 1e6],
//     "R1": 1e-3, "R2": 0.0,
//     "torque_bounds": { "min": -8, "max": 8, "about": "equilibrium" | "zero" },
//     "move_bounds": { "min": -1, "max": 1 },          optional, N·m per period
//     "output_bounds": [ { "state": "q", "min": 0, "max": 0.6 } ],   optional, soft, absolute
//     "estimator": { "process_noise", "disturbance_noise", "output_disturbance_noise",
//                    "measurement_noise": […] } | "none" }
//     The MPC estimator is a Kalman observer on the model augmented with a torque
//     disturbance d_u (noise intensity disturbance_noise [N²·m²·s⁻¹]) and an output
//     disturbance on every sensor but the joint angles (output_disturbance_noise
//     [unit²·s⁻¹]); process_noise [N²·m²·s] drives the torque, measurement_noise are the
//     sensors' variances [unit²].
//   { "type": "pid", "measurement": "q", "kp", "ki", "kd", "n", "tf", "tt",
//     "torque_limit": 20 | "torque_bounds": { as for mpc }, "bias": "equilibrium" | N·m,
//     "derivative_on": "measurement" | "error", "anti_windup": "back_calculation" | "conditional_integration",
//     "filters": [ { "type": "low_pass", "omega", "zeta" } | { "type": "notch", "omega", "zeta", "depth" } ] }
//     filters: second-order sections on the measurement at the Loop's Ts (control/pid.h), ω [rad/s]
//     below π/Ts, at most 8 (the shaped PID of config/experiments/pid_shaped_step.json)
//   { "type": "hybrid", "inner": { a pid, lqr or mpc spec }, "theta_deg": 5, "band": 0,
//     "rate_limit_deg": 60, "estimator": { "source": "encoder" | "accelerometer", "cutoff": 20, "damping": 0.707 } }
//     ("accelerometer": the rig has a sensor { "state": "dq", "derivative": true })
//     Hybrid position/force control (control/hybrid_force.h, thesis ch. 6): the tip force
//     estimated from the joint angle (J, moment arm and gravity torque from the rigid
//     counterpart, model/rigid_counterpart.h) shifts the inner loop's reference by
//     Θ∫f̂ dt (Θ = theta_deg deg/(N·s)), with a dead-band [N] and a rate limit [deg/s].
// Units: SI (torques N·m, angles rad, weights in cost per unit²). Weights: Q is
// diagonal over the state groups u (u7 … u30), du, q, dq with per-label overrides.
// Every field is checked; an error names it ("controller.weights.q: must be ≥ 0"),
// including designs that fail (R ≤ 0, NaN, Hc > Hp, horizons beyond kMaxHp/kMaxHc,
// a gain that does not stabilize the sampled loop).
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "control/controller.h"
#include "hardware/experiment/design_context.h"

namespace flexlab {

/// Horizon limits (documented in the protocol): the condensed QP grows as Hp·Hc.
inline constexpr int kMaxHp = 2000;
inline constexpr int kMaxHc = 200;
/// Soft output-bound rows (bounds × 2 × Hp) an MPC may ask for.
inline constexpr int kMaxSoftRows = 4000;

/// Builds the controller `spec` describes (path names the spec in errors).
/// Throws std::invalid_argument naming the field when the spec or the design is bad.
std::shared_ptr<Controller> design_controller(const nlohmann::json& spec, const DesignContext& ctx,
                                              const std::string& path = "controller");

}  // namespace flexlab
