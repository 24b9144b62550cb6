// LiveSession: one live run — an experiment's Loop (rig + controller + scenario),
// built by prepare_experiment as one unbounded run, stepped on the session's own
// thread and paced to the wall clock at speed ×0.1 … ×10. Every period's row goes
// to a TelemetryRing that clients read at their own pace; a client can make this
// thread wait only for one bounded copy under the ring's lock (telemetry_ring.h).
//
// Commands (execute(), from any thread, serialised among themselves) act the way
// their cost allows: a new controller is designed on the caller's thread and handed
// to Loop::replace_controller (bumpless, next period); references and loads go to
// the Loop's LiveInputs; a plant change, a preset or a reset is built on the caller's
// thread and taken by the session thread between periods; pause, resume, step and
// speed are flags the session thread reads between periods. A faulted run (a
// diverged plant, a refused input) stops with its error; reset or a preset starts
// again. A reset or a preset makes a new run: the layout epoch increases, telemetry
// sequence numbers go on increasing.
// A hardware session (options.rig_url) runs the same Loop on a NetworkRig: each run
// connects anew (the rig disarms), nothing moves before "arm", "estop" is latched at
// once and faults the run, "clear_fault" clears the latches (then reset to run again).
// It runs at 1× only and takes no virtual loads, plant changes, pause or steps (each
// refused with its reason). Its status adds "rig" (NetworkRigStats).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "hardware/experiment/experiment.h"
#include "hardware/network_rig.h"
#include "hardware/realtime_clock.h"
#include "server/model_export.h"
#include "server/rate_limit.h"
#include "server/session_command.h"
#include "server/state_envelope.h"
#include "server/lab_sheet.h"
#include "server/lap_watch.h"
#include "server/step_watch.h"
#include "server/telemetry_ring.h"

namespace flexlab {

/// A live session's shortest control period [s] (10 kHz): every period is a row of
/// telemetry, paced to the wall clock.
inline constexpr double kMinLiveTs = 1e-4;
inline constexpr std::size_t kMaxSteps = 20;  // step reports a session keeps (status.steps)
inline constexpr std::size_t kMaxLaps = 20;   // lap reports a session keeps (status.laps)
/// The telemetry ring's memory per session [bytes]: the window is telemetry_seconds or
/// what fits in this, whichever is shorter.
inline constexpr double kMaxRingBytes = 16e6;

struct LiveSessionOptions {
  std::string config_dir;          // experiments/ and mechanisms/
  double speed = 1.0;              // ×, kMinSpeed … kMaxSpeed
  double telemetry_seconds = 10.0; // simulated time kept in the ring [s]
  double max_lag = 0.25;           // [wall s] further behind, the clock re-anchors (a "slip")
  double wake_every = 0.004;       // [wall s] a simulated session sleeps once per this and runs the
                                   // periods due until the next wake-up back to back (0: every
                                   // period; a hardware session always wakes every period)
  std::string rig_url;             // non-empty: a hardware session on this rig (udp://host:port)
  int stale_periods = 20;          // a hardware session's watchdogs (hardware/network_rig.h)
  int rig_watchdog_periods = 20;
  RigKey rig_key{};                // the rig protocol's key (hardware/rig_key.h)
  bool rig_insecure_no_key = false; // --insecure-no-key: the all-zero key
  RealTimeOptions realtime{};      // a hardware session's thread: SCHED_FIFO, mlockall (where permitted)
};

/// What a session runs: an experiment config (from a preset or given whole) and which of its runs.
struct SessionSource {
  nlohmann::json experiment;
  std::string preset;  // the config's name in experiments/, "" if given whole
  std::string run;     // run label, "" = the first
};

/// One run of a session, immutable once built (a reset builds another).
struct SessionRun {
  std::shared_ptr<PreparedExperiment> prepared;
  PreparedRun run;
  std::shared_ptr<TelemetryRing> ring;
  std::uint32_t epoch = 0;
  nlohmann::json layout;  // the protocol's "layout" message
  std::shared_ptr<NetworkRig> hardware;  // the rig the Loop drives; null: the simulated rig
  std::shared_ptr<StateEnvelope> envelope;  // a mechanism run's sanity check (status.envelope); null: cable robot
  bool envelope_reported = false;           // (the session thread's: a status was sent for it)
  std::shared_ptr<StepWatch> steps;         // a mechanism run's step characteristics (status.steps); null: none
  StepReportOptions step_options;           // from the experiment's report.step
  // The session thread's: when the step being recorded began, and the controller then.
  double step_since = -1;
  nlohmann::json step_controller;
  std::shared_ptr<LapWatch> laps;           // a cable-robot run on a repeating path (status.laps); null: none
  long lap_recording = -1;                  // (the session thread's) the lap being recorded, and
  nlohmann::json lap_controller;            // the controller it started with
};

class LiveSession {
 public:
  /// Builds the first run (std::invalid_argument naming the field for a bad
  /// source) and starts the session thread. `check` is called while the run is
  /// prepared (it may throw to stop: the request's deadline).
  LiveSession(std::string id, SessionSource source, LiveSessionOptions options,
              const std::function<void()>& check = {});
  /// Stops the thread (at most one period's wait).
  ~LiveSession();
  LiveSession(const LiveSession&) = delete;
  LiveSession& operator=(const LiveSession&) = delete;

  const std::string& id() const { return id_; }
  /// Bound to a rig (options.rig_url), not simulated.
  bool hardware() const { return !options_.rig_url.empty(); }
  /// The secret that gives control rights (hex).
  const std::string& control_key() const { return control_key_; }

  /// Runs a command; returns the ack's result object. Throws CommandError
  /// naming the field when refused (nothing changes then). Commands that design or
  /// build (set_controller, set_plant, preset, reset) are serialised among themselves;
  /// immediate ones (session_command.h) are not, and never wait for them. A set_controller with a full
  /// spec is designed before the command lock is taken (a μ-synthesis takes seconds:
  /// other commands, the e-stop among them, go on meanwhile) and installed only if the
  /// run is still the one it was designed for; `progress` receives the design's events
  /// (hardware/experiment/controller_design.h DesignContext::progress) on the calling thread;
  /// `check` is called while a preset or reset is prepared (it may throw to stop).
  nlohmann::json execute(const SessionCommand& command,
                         const std::function<void(const nlohmann::json&)>& progress = {},
                         const std::function<void()>& check = {});
  /// What the parser needs for this session's commands.
  CommandLimits limits() const;
  /// The REST commands' rate limit (50 per s, burst 100): false when over it.
  bool allow_command();

  /// The current run (shared: it stays valid for the holder across a reset).
  std::shared_ptr<const SessionRun> current() const;
  /// {"id", "state", "error", "t", "speed", "real_time_factor", "samples", "epoch",
  ///  "preset", "run", "plant", "controller", "plant_overrides", "clients", "slips", "overruns",
  ///  "envelope", "steps" (the last 20 step reports, oldest first), "step_recording_since",
  ///  "lab" (null, or the sheet's name, title, preset and tasks [{id, text, met, by}])};
  /// state is running | paused | faulted | stopped
  nlohmann::json status() const;
  /// The loop analysis of the running design at the present angle (server/loop_report.h);
  /// std::invalid_argument naming the field when it cannot be made. `check` may throw (a deadline).
  nlohmann::json loop_analysis(const std::function<void()>& check = {}) const;
  /// FrameFlags of the state now.
  std::uint32_t flags() const;
  double real_time_factor() const { return rtf_.load(); }
  /// Changes whenever status() would (state, error, speed, epoch, controller).
  std::uint64_t status_version() const { return status_version_.load(); }

  /// Clients attached (for idle expiry and the status). When the last control
  /// connection of a hardware session detaches, its rig is disarmed.
  void attach(bool control);
  void detach(bool control);
  int clients() const { return clients_.load(); }
  /// Wall time since the last command or client change.
  std::chrono::steady_clock::duration idle_for() const;
  /// Stops the thread now (idempotent; at most one period's computation): the
  /// destructor calls it. Clients then see the state "stopped".
  void stop();
  /// The same without waiting for the thread (stop() then joins it at once).
  void request_stop();
  bool stopped() const { return stopped_.load(); }

 private:
  std::shared_ptr<SessionRun> build(const SessionSource& source, std::uint64_t first_seq, std::uint32_t epoch,
                                    const std::function<void()>& check = {}) const;
  struct Execution;  // one command's handlers (live_session.cpp)
  nlohmann::json estop(const SessionCommand& command);
  void run_thread();
  void note_steps(SessionRun& run);  // the session thread's, after each period
  void note_laps(SessionRun& run);   // likewise for a cable robot's laps
  void note_lab(const nlohmann::json& report, const char* by);  // (mu_ held) the tasks a report meets first
  void touch();
  void changed() { ++status_version_; }

  const std::string id_;
  const std::string control_key_;
  const LiveSessionOptions options_;
  std::shared_ptr<class SessionClock> clock_;

  std::mutex command_mu_;  // serialises the commands that design or build
  mutable std::mutex mu_;  // everything below, unless atomic
  std::condition_variable cv_;
  SessionSource source_;
  std::shared_ptr<SessionRun> run_;
  nlohmann::json controller_spec_;
  nlohmann::json steps_ = nlohmann::json::array();  // the last kMaxSteps step reports (status.steps)
  long steps_done_ = 0;
  nlohmann::json laps_ = nlohmann::json::array();   // the last kMaxLaps lap reports (status.laps)
  long laps_done_ = 0;
  std::shared_ptr<const LabSheet> lab_;  // the lab sheet checked on the steps (status.lab); null: none
  std::vector<nlohmann::json> lab_met_;  // per task: null, or {step, t_step_s, controller} that met it
  nlohmann::json lab_status() const;     // (mu_ held)
  std::shared_ptr<SessionRun> pending_run_;
  std::shared_ptr<Plant> pending_plant_;
  std::shared_ptr<const Mechanism> pending_geometry_;  // pending_plant_'s mechanism
  MechanismOverrides plant_overrides_;     // of the plant running or about to be swapped in
  MechanismOverrides overrides_in_force_;  // of the plant running while a swap is pending
  std::optional<double> pending_speed_;
  double speed_;
  bool paused_ = false;
  long step_budget_ = 0;
  bool faulted_ = false;
  std::string error_;
  bool stopping_ = false;
  long slips_ = 0;
  std::chrono::steady_clock::time_point last_activity_;
  RateLimiter rest_limiter_{50.0, 100};

  std::string realtime_note_;  // what apply_realtime granted a hardware session's thread (mu_)
  std::atomic<double> rtf_{0.0};
  std::atomic<double> t_{0.0};
  std::atomic<long> samples_{0};
  std::atomic<long> overruns_{0};
  std::atomic<int> clients_{0};
  std::atomic<int> control_clients_{0};
  std::atomic<bool> stopped_{false};
  std::atomic<std::uint64_t> status_version_{1};
  std::thread thread_;
};

/// The telemetry window a run's ring keeps, as CSV (a header of column names, with
/// units_row a line of their units (layout.units), then one row per period) or JSON
/// {"columns", "units", "first_seq", "rows"}.
std::string telemetry_text(const SessionRun& run, ExportFormat format, bool units_row = false);

}  // namespace flexlab
