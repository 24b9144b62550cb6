// Scenario: what happens during one experiment, as plain data — the run length,
// the control period, a reference schedule, actuator-torque disturbance pulses
// and external load pulses.
//
// Units: times [s] in scenario time, i.e. seconds since the start of the run
// (the Loop evaluates the scenario at τ_k = k·Ts while its own clock reads
// t_k = t0 + τ_k); torques [N·m]; forces [N]; moments [N·m]; reference values
// in the controller's units (angles [rad]).
//
// Sampling convention. Everything is sampled at the start of each control period
// and held for the period. A pulse is active at τ iff τ ∈ [t_start, t_start + duration)
// (half-open), so a pulse of duration w = m·Ts starting on a period boundary is
// active for exactly m periods, beginning with the period that starts at t_start.
// Boundaries are compared with a tolerance ε = max(1e-9·Ts, 16·DBL_EPSILON·|τ|),
// so k·Ts landing a rounding error either side of a decimal boundary (e.g. 11·0.03 =
// 0.32999999999999996) counts as on it. A run has N = sample_count() periods
// k = 0 … N−1, those with τ_k ∈ [0, duration) under the same rule.
// Reference: `reference_initial` until the first change; a change {t, value, ramp}
// moves the reference linearly from its value at t to `value` over `ramp` seconds
// (ramp = 0: a step at t). Overlapping pulses add; loads on the same node add.
// A planar end-effector (the cable robot) follows a `trajectory` instead
// (hardware/planar_trajectory.h): the reference is then its 9-entry
// [x, y, θ, vx, vy, ω, ax, ay, α] at τ, evaluated exactly (not sampled and held),
// and "reference" must be absent.
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hardware/planar_trajectory.h"
#include "model/plant.h"

namespace flexlab {

/// A reference set-point change: from time t move to `value` over `ramp` seconds.
struct ReferenceChange {
  double t = 0.0;
  Eigen::VectorXd value{};
  double ramp = 0.0;  // 0 = step
};

/// Torque [N·m] added to the controller's command during [t_start, t_start + duration).
struct TorquePulse {
  double t_start = 0.0;
  double duration = 0.0;
  Eigen::VectorXd torque{};  // one entry per actuator
};

/// An offset added to one measurement (a rig sensor, by label: "q", "u19" …) during
/// [t_start, t_start + duration): sensor error the controller sees, the plant does not
/// (thesis § 5.5.1.2: 30 mrad on q for 5 s at 15 s). In the measurement's units.
struct MeasurementPulse {
  double t_start = 0.0;
  double duration = 0.0;
  std::string measurement{};
  double value = 0.0;
};

/// An external nodal load held during [t_start, t_start + duration).
struct LoadPulse {
  double t_start = 0.0;
  double duration = 0.0;
  NodalLoad load{};
};

struct Scenario {
  std::string name{};
  std::string description{};
  double duration = 0.0;  // run length [s], > 0
  double Ts = 0.0;        // control period [s], > 0
  /// Reference before the first change; empty = zeros of the changes' size
  /// (and an empty reference if there are no changes either).
  Eigen::VectorXd reference_initial{};
  std::vector<ReferenceChange> reference{};  // strictly increasing t, ramps do not overlap
  std::optional<PlanarTrajectory> trajectory{};  // instead of the reference: a planar path
  std::vector<TorquePulse> torque_pulses{};
  std::vector<LoadPulse> load_pulses{};
  std::vector<MeasurementPulse> measurement_pulses{};
};

/// Most samples a scenario may ask for (duration / Ts).
inline constexpr double kMaxScenarioSamples = 1e8;
/// The control period's range [s]: 10 µs (100 kHz) … 1 s. A live session asks more
/// (live_session.h: at least kMinLiveTs).
inline constexpr double kMinTs = 1e-5, kMaxTs = 1.0;

/// Checks every value; throws std::invalid_argument naming the field, e.g.
/// "scenario.torque_pulses[0].duration: must be > 0, got -1".
void validate(const Scenario& s);

/// N: the number of control periods in the run (see the sampling convention).
long sample_count(const Scenario& s);

/// True iff τ lies in [t_start, t_start + duration) under the tolerance above.
bool pulse_active(double t_start, double duration, double tau, double Ts);

/// Size of the reference vector (0 if the scenario has no reference).
int reference_size(const Scenario& s);

/// The reference at scenario time τ.
Eigen::VectorXd reference_at(const Scenario& s, double tau);

/// Sum of the torque pulses active at τ (zeros if none). Throws
/// std::invalid_argument if a pulse's size differs from num_actuators.
Eigen::VectorXd disturbance_torque_at(const Scenario& s, double tau, int num_actuators);

/// The loads active at τ, one per node (same-node loads summed), in order of
/// first appearance in load_pulses.
std::vector<NodalLoad> loads_at(const Scenario& s, double tau);

/// Adds the measurement pulses active at τ to y in place; index[i] is the position in
/// y of measurement_pulses[i].measurement (measurement_pulse_indices). No allocation.
void add_measurement_pulses(const Scenario& s, double tau, const std::vector<int>& index, Eigen::VectorXd& y);

/// Where each measurement pulse's label sits among `labels` (a rig's measurement
/// labels); throws std::invalid_argument("scenario.measurement_pulses[i].measurement:
/// …") for a label the rig does not measure.
std::vector<int> measurement_pulse_indices(const Scenario& s, const std::vector<std::string>& labels);

/// The same three into the caller's `out` (resized or cleared first): no heap
/// allocation once out has the size (the loads: the capacity) it needs — the
/// Loop's per-period forms.
void reference_at(const Scenario& s, double tau, Eigen::VectorXd& out);
void disturbance_torque_at(const Scenario& s, double tau, int num_actuators, Eigen::VectorXd& out);
void loads_at(const Scenario& s, double tau, std::vector<NodalLoad>& out);

/// Parses and validates
///   { "name": "...", "description": "...", "duration": 2.0, "Ts": 0.001,
///     "reference": { "initial": [0.0],   (or "trajectory": { … planar_trajectory_from_json … })
///                    "changes": [ {"t": 0.5, "value": [0.1]},
///                                 {"t": 1.0, "value": [0.2], "ramp": 0.5} ] },
///     "torque_pulses": [ {"t_start": 0.1, "duration": 0.01, "torque": [1.0]} ],
///     "load_pulses":   [ {"t_start": 0.2, "duration": 0.05, "node": 5,
///                         "force": [0, 0, 1], "moment": [0, 0, 0]} ],
///     "measurement_pulses": [ {"t_start": 15, "duration": 5, "measurement": "q", "value": 0.03} ] }
/// "duration" and "Ts" are required, everything else optional; a vector may be
/// given as a bare number when it has one entry; "moment"/"force" default to zero.
/// Unknown fields are errors (they are usually typos). Throws std::invalid_argument
/// naming the field path, e.g. "scenario.torque_pulses[0].duration: missing".
Scenario scenario_from_json(const nlohmann::json& j);

/// The inverse of scenario_from_json (vectors always as arrays).
nlohmann::json scenario_to_json(const Scenario& s);

}  // namespace flexlab
