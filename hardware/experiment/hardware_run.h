// Hardware run: an experiment on a real rig through the rig protocol — the same
// prepare_experiment, controller design and Loop as a batch run (hardware/experiment/experiment.h),
// with a NetworkRig (hardware/network_rig.h) in place of the SimRig and a
// RealTimeClock (hardware/realtime_clock.h) pacing it at 1 s per s.
//
// Order: apply_realtime (SCHED_FIFO / mlockall if asked; refusals noted, not fatal) →
// connect (handshake; the rig must measure the experiment's "sensors" in order) →
// design → arm (only if options.arm: nothing moves otherwise, and the run is refused) →
// the Loop's periods → disarm. A RigFault (our watchdog, a limit, an e-stop) ends the
// run as a failed run with its message, like a diverged simulation. The summary gains
// "hardware": the rig's URL, its counters (NetworkRigStats), the timing statistics
// (jitter, compute, overruns [s]), the real-time note and whether the rig protocol was
// authenticated ("authenticated": false under --insecure-no-key). Units: SI, times [s].
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "hardware/experiment/experiment.h"
#include "hardware/network_rig.h"
#include "hardware/realtime_clock.h"
#include "hardware/rig_key.h"

namespace flexlab {

struct HardwareRunOptions {
  std::string url;               // "udp://host:port"
  std::string run;               // the experiment's run label; "" = its first run
  bool arm = false;              // must be true: a hardware run moves the rig
  int stale_periods = 20;        // our watchdog [periods]
  int rig_watchdog_periods = 20; // the rig's [periods] (1 … rigproto::kMaxWatchdogPeriods)
  RigKey key{};                  // the rig protocol's pre-shared key (load_rig_key(--key-file))
  bool insecure_no_key = false;  // --insecure-no-key: the all-zero key (key must be left all zero)
  RealTimeOptions realtime{};
  /// Called from the loop's thread with the connected rig before the first period
  /// (a test's fault injection, a UI's e-stop handle); may be empty.
  std::function<void(NetworkRig&)> on_connected{};
};

/// The NetworkRig of a run whose model twin is `twin` (period Ts): it must measure the
/// twin's sensors (what the controller is designed for) and keeps the twin's torque limit;
/// it authenticates with `key`, or with none if insecure_no_key (the NetworkRig refuses
/// an all-zero key without it: "network_rig.key: …").
NetworkRigConfig network_rig_config(const std::string& url, const SimRig& twin, double Ts, int stale_periods,
                                    int rig_watchdog_periods, const RigKey& key = {}, bool insecure_no_key = false);

/// std::invalid_argument for a config or option that cannot run (naming the field,
/// "--arm" missing); std::runtime_error when the rig does not answer.
ExperimentResult run_experiment_on_rig(const nlohmann::json& config, const std::string& config_dir,
                                       const HardwareRunOptions& options);

/// A rig's counters as JSON (summaries, the session status; field names as in NetworkRigStats).
nlohmann::json rig_stats_json(const NetworkRigStats& rig);
/// Timing statistics as JSON ({"periods", "overruns", "jitter_p50_s", … "compute_max_s"}).
nlohmann::json timing_json(const TimingStats& timing);

}  // namespace flexlab
