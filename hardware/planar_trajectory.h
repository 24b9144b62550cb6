// PlanarTrajectory: a reference for a planar end-effector (x, y [m], θ [rad]) as
// plain data — a path of consecutive segments in x–y plus a sinusoid in θ — and its
// evaluation with the velocities and accelerations a feed-forward needs.
//
// The path starts at `start` (t = 0) and each segment begins where the one before
// ended, at the time it ended; after the last segment the path holds its end point.
// Segment kinds ("kind" in JSON), each rest-to-rest (zero velocity at both ends):
//   "cubic"      straight to `to` along s(u) = 3u² − 2u³, u = τ/duration (a 3rd-order
//                polynomial in time, thesis ch. 7 trajectory 1);
//   "trapezoid"  straight to `to` with a trapezoidal speed profile: constant
//                acceleration for accel_fraction · duration, cruise, constant
//                deceleration for the same time (0 < accel_fraction ≤ 0.5);
//   "circle"     about `center` through `turns` revolutions (> 0 counter-clockwise)
//                starting from the present point, the angle following the cubic s(u)
//                (so speed is zero at both ends);
//   "hold"       stays for `duration`.
// With `repeat` the path starts over each time it ends (it must end at its start),
// so a live run follows it for ever.
// θ(t) = theta0 + theta_amplitude · sin(2π t / theta_period + theta_phase) over the
// whole run (theta_amplitude = 0: constant theta0).
// The reference vector (9 entries, SI): [x, y, θ, vx, vy, ω, ax, ay, α].
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace flexlab {

struct PathSegment {
  enum class Kind { cubic, trapezoid, circle, hold };
  Kind kind = Kind::hold;
  double duration = 0;                     // [s], > 0
  Eigen::Vector2d to = Eigen::Vector2d::Zero();      // cubic, trapezoid: end point [m]
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // circle: centre [m]
  double turns = 1.0;                      // circle: revolutions, ≠ 0 (< 0 clockwise)
  double accel_fraction = 0.25;            // trapezoid: (0, 0.5]
};

struct PlanarTrajectory {
  Eigen::Vector2d start = Eigen::Vector2d::Zero();  // [m]
  std::vector<PathSegment> segments;
  double theta0 = 0;            // [rad]
  double theta_amplitude = 0;   // [rad]
  double theta_period = 1;      // [s], > 0
  double theta_phase = 0;       // [rad]
  bool repeat = false;          // the path starts over at its end (which must be its start)
};

/// Entries of the reference vector.
inline constexpr int kPlanarReferenceSize = 9;
/// Its labels: "x", "y", "theta", "vx", "vy", "omega", "ax", "ay", "alpha".
const std::vector<std::string>& planar_reference_labels();
/// Their units (SI).
const std::vector<std::string>& planar_reference_units();

/// Checks every value; std::invalid_argument naming the field
/// ("trajectory.segments[1].accel_fraction: must be in (0, 0.5], got 0.7").
void validate(const PlanarTrajectory& t, const std::string& path = "trajectory");
/// Sum of the segment durations [s].
double path_duration(const PlanarTrajectory& t);
/// The reference at time τ [s] (τ < 0: the start) into out (resized to 9 once).
void planar_reference_at(const PlanarTrajectory& t, double tau, Eigen::VectorXd& out);
Eigen::VectorXd planar_reference_at(const PlanarTrajectory& t, double tau);

/// JSON: { "start": [0, 0],
///         "segments": [ {"kind": "cubic", "to": [0.1, 0], "duration": 2},
///                       {"kind": "circle", "center": [0, 0], "turns": 1, "duration": 8},
///                       {"kind": "trapezoid", "to": [0, 0], "duration": 2, "accel_fraction": 0.25},
///                       {"kind": "hold", "duration": 1} ],
///         "theta": {"offset": 0, "amplitude": 0.2, "period": 4, "phase": 0},
///         "repeat": false }
/// Unknown fields are errors; validated. Angles in radians.
PlanarTrajectory planar_trajectory_from_json(const nlohmann::json& j, const std::string& path = "trajectory");
nlohmann::json planar_trajectory_to_json(const PlanarTrajectory& t);

}  // namespace flexlab
