// SessionCommand: one client command to a live session (WebSocket text message or
// POST /api/sessions/{id}/commands), parsed from JSON and range-checked before it
// reaches the session. docs/protocol.md lists the commands; this is their parser.
//
//   {"id": 7, "cmd": "<name>", ...fields}      id: optional integer, echoed in the ack/error
//
//   set_controller  {"spec": {controller JSON}} | {"patch": {merge patch}}
//   set_reference   {"value": [rad…] | number, "ramp": s?}  |  {"value": null} (back to the scenario's)
//                   value required; a bare number only when the reference has one entry; ramp default 0
//   apply_force     {"node": n, "force": [N,N,N], "moment": [N·m…]?, "duration": s}
//   spring_pull     {"node": n, "target": [m,m,m], "stiffness": N/m, "damping": N·s/m?}
//   release         {}                           ends the spring pull
//   set_plant       {"overrides": {E_scale, rho_scale, length_scale, zero_gravity, zero_damping,
//                                  damping_scale}}
//                   overrides required ({} = the nominal plant); elements_per_beam is refused
//   preset          {"name": "fig3_2_lqr_step", "run": "nonlinear"?}
//   pause | resume | reset   {}
//   step            {"count": periods?}          while paused; default 1
//   speed           {"value": ×}                 0.1 … 10
//   display         {"rate": Hz}                 frames per second to this client, 1 … 120
//   subscribe       {"columns": [name…] | null, "precision": "float32" | "float64"?}
//                                                protocol 3 connections: the telemetry columns this
//                                                client's frames carry (null: every one), and their
//                                                value type (default float32)
//   arm | disarm    {}                           a hardware session's rig (hardware/network_rig.h):
//                                                arming needs control rights and the access token
//   estop           {}                           a hardware session: motors off at once, latched;
//                                                allowed to every client of the session
//   clear_fault     {}                           clears our and the rig's e-stop/watchdog latches
//   lab             {"name": name | null}        the lab sheet (config/labs/<name>.json) whose tasks the
//                                                session checks on its steps (status.lab); null: none
//
// Units SI; nodes 1-based as in the mechanism's DOF labels. Unknown commands and
// unknown fields are errors. Every error names the field ("force[1]", "node",
// "overrides.E_scale"; "" for the message itself: too long, too deep, not JSON,
// not an object). Integer fields take whole numbers (2 or 2.0, not 2.5); booleans
// are not numbers.
//
// Call the text overload with a std::string_view: a std::string or a string
// literal converts equally well to nlohmann::json, so such a call is ambiguous.
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "model/mechanism.h"

namespace flexlab {

/// What the parser needs to know about the session it is for.
struct CommandLimits {
  int num_nodes = 0;       // valid nodes are 1 … num_nodes
  int reference_size = 0;  // entries of a reference value
};

/// Range limits of the command fields (documented in docs/protocol.md).
inline constexpr std::size_t kMaxCommandBytes = 64 * 1024;
inline constexpr int kMaxCommandDepth = 32;          // nested arrays/objects, the message itself is 1
inline constexpr double kMaxForce = 200.0;          // per component: force [N] and moment [N·m]
inline constexpr double kMaxForceDuration = 60.0;   // [s]
inline constexpr double kMaxStiffness = 1e4;        // [N/m]
inline constexpr double kMaxDamping = 1e3;          // [N·s/m]
inline constexpr double kMaxTargetDistance = 10.0;  // [m] per coordinate
inline constexpr double kMaxReference = 100.0;      // [rad] per entry
inline constexpr double kMaxRamp = 3600.0;          // [s]
inline constexpr long kMaxStepCount = 1000000;
inline constexpr double kMinSpeed = 0.1, kMaxSpeed = 10.0;
inline constexpr double kMinDisplayRate = 1.0, kMaxDisplayRate = 120.0;  // [Hz]
inline constexpr std::size_t kMaxSubscribedColumns = 4096;  // names in one subscribe
inline constexpr std::size_t kMaxColumnNameBytes = 128;

struct SetControllerCommand {
  nlohmann::json spec;  // a full spec ("type" required) or a merge patch
  bool is_patch = false;
};
struct SetReferenceCommand {
  std::optional<Eigen::VectorXd> value;  // empty: back to the scenario's reference
  double ramp = 0.0;                     // [s]
};
struct ApplyForceCommand {
  int node = 0;  // 1-based
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // [N], global frame
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  // [N·m]
  double duration = 0.0;                             // [s], > 0
};
struct SpringPullCommand {
  int node = 0;  // 1-based
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // [m], global frame
  double stiffness = 0.0;                            // [N/m]
  double damping = 0.0;                              // [N·s/m]
};
struct ReleaseCommand {};
struct SetPlantCommand {
  MechanismOverrides overrides;  // the given fields on top of the defaults
  nlohmann::json given;          // the "overrides" object as sent (the session applies it on its own)
};
struct PresetCommand {
  std::string name;  // an experiment in config/experiments/ (letters, digits, _ and -)
  std::string run;   // which of its runs ("" = the first)
};
struct PauseCommand {};
struct ResumeCommand {};
struct ResetCommand {};
struct StepCommand {
  long count = 1;
};
struct SpeedCommand {
  double value = 1.0;
};
struct DisplayCommand {
  double rate = 30.0;  // [Hz]
};
struct SubscribeCommand {
  std::optional<std::vector<std::string>> columns;  // layout column names, in frame order; empty: every column
  bool float64 = false;                             // the frames' values as float64 (else float32)
};
struct ArmCommand {
  bool arm = true;  // false: disarm
};
struct EstopCommand {};
struct ClearFaultCommand {};
struct LabCommand {
  std::optional<std::string> name;  // a sheet in config/labs/; empty: none (detach)
};

using CommandAction =
    std::variant<SetControllerCommand, SetReferenceCommand, ApplyForceCommand, SpringPullCommand,
                 ReleaseCommand, SetPlantCommand, PresetCommand, PauseCommand, ResumeCommand,
                 ResetCommand, StepCommand, SpeedCommand, DisplayCommand, SubscribeCommand, ArmCommand,
                 EstopCommand, ClearFaultCommand, LabCommand>;

struct SessionCommand {
  std::optional<long long> id;  // the client's id, echoed
  std::string name;             // "set_reference", …
  CommandAction action;
};

/// A refused command: the field (dot/bracket path, "" for the message itself) and why.
struct CommandError {
  std::string field;
  std::string detail;
  std::optional<long long> id;  // the command's id when it could be read
};

/// Parses one message. Throws CommandError. Never throws anything else for any
/// input bytes (the fuzz target checks this).
SessionCommand parse_session_command(std::string_view text, const CommandLimits& limits);
/// The same for an already parsed JSON value (its depth and finiteness checked too).
SessionCommand parse_session_command(const nlohmann::json& j, const CommandLimits& limits);
/// A command that acts at once and costs nothing to speak of (a reference, a load, a
/// flag, the rig's arming): it runs where it is received, without waiting for the
/// session's other commands. The others (set_controller, set_plant, preset, reset)
/// design or build and run on the compute pool, one at a time per session.
bool immediate(const SessionCommand& c);
/// Checks a parsed command against the run that will execute it (its nodes, its
/// reference size): a command parsed before a preset or reset changed the run is
/// refused here, naming the field, instead of acting on the wrong run.
void check_command_fits(const SessionCommand& c, const CommandLimits& limits);

}  // namespace flexlab
