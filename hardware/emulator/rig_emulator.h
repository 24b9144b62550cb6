// RigEmulator: the rig side of the rig protocol (hardware/rig_protocol.h) around the
// simulated nonlinear plant, so the whole hardware path is tested without hardware
// (the `flexlab-rig` executable, hardware/emulator/flexlab_rig_main.cpp, runs one).
//
// The plant and sensors are built from an experiment config exactly as a batch run
// builds them: prepare_experiment(experiment, config_dir, {first_run_only}) and run
// 0's SimRig — the plant at q0 (its static equilibrium), the experiment's "sensors"
// (quantum, noise, delay), its "torque_limit" saturation — paced at the scenario's Ts.
// Its "actuator_delay_samples" is left out: the protocol's timing (sample, send, the
// host's command applied at the next period) is that delay here.
// The emulator keeps the PreparedExperiment alive and never runs its Loop (the
// experiment's controller must still be designable from its sensors).
//
// Description (the answer to a proven HELLO): mechanism L-shape (Feriba-3 for a cable
// robot); the SimRig's measurement labels as sensors with units from the mechanism's
// DOF numbering ("q" rad, "dq" rad/s, "ddq" rad/s2; u-labels: translations m,
// rotations rad, a leading "d" per derivative adds /s, /s2) and ranges −inf … +inf,
// except "q": the experiment's optional "rig": {"position_limits_deg": [min, max]} (in
// rad on the wire); actuator "tau" N.m, ∓ the torque limit (±inf if none: then commands
// are not clamped, and flexlab-rig warns); period_ns = Ts; watchdog_periods as the
// session's HELLO asked (1 … rigproto::kMaxWatchdogPeriods). A description that does not fit one packet
// is refused (std::invalid_argument, "experiment.sensors: …"): a DESCRIPTION's
// 8192 bytes hold 203 channels (a full-state L-shape has 50 sensors).
//
// Authentication: every packet carries a MAC under config.key (hardware/rig_key.h);
// the constructor refuses the all-zero key unless config.insecure_no_key says so.
//
// The rig thread (start() spawns it, stop() and the destructor join) runs period
// k = 0, 1, … to the absolute deadline (k + 1)·Ts of its Clock (default RealTimeClock(1));
// in each:
//  1. Drain the socket (at most 256 datagrams, so a flood cannot stall the plant):
//     each goes to the protocol's rig side, hardware/rig_session.h (rig_receive: the
//     MAC, the HELLO → CHALLENGE → HELLO-with-cookie handshake and its bucket, the
//     session's owner, sequence windows, E-STOP from any key holder, the clamp to the
//     described torque limits), and its reply, if any, goes back to the sender.
//  2. rig_end_period: the command watchdog (as drive firmware: armed and no accepted
//     command for watchdog_periods consecutive periods → disarmed, kStatusWatchdog
//     latched) and the lapse of a silent owner's session.
//  3. The torque in effect from now on is written to the SimRig (saturated; 0 when
//     disarmed). Sample y = SimRig.read() (a stuck sensor repeats its value from
//     when the fault was set) and send SENSOR to the session's owner (if there is a
//     session): t_sample_ns = monotonic_ns(), command_seq = last accepted command seq,
//     status bits (armed, estop, watchdog, fault, saturated when |applied| ≥ limit),
//     values, applied = SimRig.applied_torque() (0 when disarmed): the torque of the
//     command echoed, as it acts until the next period.
//  4. Plant: armed → advance_to(plant time + Ts). Disarmed → a holding brake: the
//     plant is NOT advanced and holds its state (the inverted L-shape would fall
//     before anyone arms otherwise); its time stops too. A plant error
//     (DivergenceError or any other) latches kStatusFault for good (only a new
//     emulator clears it), disarms, and the thread keeps answering.
// Faults (RigFaults, set_faults() while running, from any thread; validated):
//   latency_s, jitter_s  each SENSOR packet is held in a queue until sample time +
//                        latency_s + U(0, jitter_s) and sent by the first period
//                        that finds it due (resolution one period; a jitter above a
//                        period can reorder packets, as a network does)
//   loss                 probability [0, 1] that a SENSOR packet is dropped (its seq
//                        is used: the host sees a gap); RNG std::mt19937_64(seed),
//                        reseeded when seed changes
//   frozen               the target hangs: nothing is sent (the queue waits) and the
//                        socket is not read (no HELLO or command is processed, the
//                        watchdog does not run); the plant keeps its last torque and
//                        keeps running
//   dead                 the thread closes the socket and ends (later packets get
//                        ICMP port unreachable); for good: clearing it does nothing
//   stuck_sensor         sensor index (−1 = none) that repeats its value from when set
// Units: SI (time [s], torque [N·m], the sensors' units above); protocol times [ns]
// on CLOCK_MONOTONIC (monotonic_ns()).
// Threads: the constructor binds the socket (port() is known before start()); the
// rig thread owns the plant and the socket; set_faults(), faults(), stats() and
// description() take a mutex and may be called from any thread. Stats are published
// before every packet the rig sends (a host that got a packet finds it counted) and
// at the end of each period. An unexpected error on the rig thread ends it as if
// dead, with stats().fault saying why.
#pragma once

#include <Eigen/Dense>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "hardware/clock.h"
#include "hardware/rig_key.h"
#include "hardware/rig_protocol.h"
#include "hardware/rig_session.h"
#include "hardware/udp_socket.h"

namespace flexlab {

struct PreparedExperiment;
class SimRig;

/// Injected faults (see above). Ideal by default.
struct RigFaults {
  double latency_s = 0.0;  // [s] >= 0
  double jitter_s = 0.0;   // [s] >= 0, uniform extra latency
  double loss = 0.0;       // [0, 1] SENSOR drop probability
  std::uint64_t seed = 0;  // of the loss and jitter RNG
  bool frozen = false;
  bool dead = false;
  int stuck_sensor = -1;   // sensor index, −1 = none
};

struct RigEmulatorConfig {
  nlohmann::json experiment;       // an experiment config (hardware/experiment/experiment.h)
  std::string config_dir;          // its paths are relative to this
  std::string host = "127.0.0.1";  // bound address ("" = every interface)
  std::uint16_t port = 0;          // 0: any free port (port() tells)
  std::uint32_t rig_id = 1;
  RigFaults faults{};
  std::shared_ptr<Clock> clock{};  // paces the periods; empty: RealTimeClock(1.0)
  RigKey key{};                    // the pre-shared key (all zero: none)
  bool insecure_no_key = false;    // must be set to run with the all-zero key
};

/// Counters since construction (the protocol's, RigSessionStats, and the emulator's),
/// and the state at the last period.
struct RigEmulatorStats : RigSessionStats {
  long periods = 0;
  long estop_period = -1;       // the period whose drain latched the first e-stop (-1: none)
  long sensor_sent = 0;         // SENSOR packets handed to the socket
  long sensor_dropped = 0;      // SENSOR packets dropped by the loss fault
  long send_errors = 0;         // sendto failures the OS reported (the packet is lost)
  bool armed = false;
  bool session_open = false;    // a host owns the session
  bool dead = false;            // the thread has ended (the dead fault, or an error: `fault`)
  std::uint32_t status = 0;     // RigStatus bits of the last sample
  std::vector<double> last_torque;  // applied [N·m] per actuator at the last sample
  std::vector<double> last_values;  // sensor values at the last sample
  double plant_time = 0.0;      // [s] (stops while the brake holds)
  std::string fault;            // why kStatusFault is latched, empty if not
};

class RigEmulator {
 public:
  /// Prepares the experiment and binds the socket. Throws std::invalid_argument
  /// naming the field (the experiment's, "rig_emulator.faults.loss: …",
  /// "rig_emulator.key: …") and std::runtime_error when the socket cannot be bound.
  explicit RigEmulator(RigEmulatorConfig config);
  ~RigEmulator();
  RigEmulator(const RigEmulator&) = delete;
  RigEmulator& operator=(const RigEmulator&) = delete;

  /// Spawns the rig thread (once; later calls do nothing).
  void start();
  /// Asks the thread to end and joins it (idempotent).
  void stop();

  /// The bound UDP port.
  std::uint16_t port() const { return port_; }
  /// The description sent in reply to a HELLO (watchdog_periods there: the last asked, or 20).
  rigproto::Description description() const;
  double period() const { return Ts_; }  // [s]
  std::uint32_t rig_id() const { return config_.rig_id; }

  /// Throws std::invalid_argument naming the field (rig_emulator.faults.<field>).
  void set_faults(const RigFaults& faults);
  RigFaults faults() const;
  RigEmulatorStats stats() const;

 private:
  void run();

  RigEmulatorConfig config_;
  std::shared_ptr<PreparedExperiment> prepared_;
  std::shared_ptr<SimRig> rig_;
  std::shared_ptr<Clock> clock_;
  double Ts_ = 0.0;
  rigproto::Description description_;  // watchdog_periods: the session's
  RigSessionConfig session_config_;    // the key, the rig id, the description
  Eigen::VectorXd torque_limit_;       // per actuator, +inf when none
  std::unique_ptr<UdpSocket> socket_;  // the rig thread's once started
  std::uint16_t port_ = 0;

  mutable std::mutex mutex_;  // guards faults_, stats_, description_.watchdog_periods
  RigFaults faults_;
  RigEmulatorStats stats_;

  std::atomic<bool> stop_{false};
  std::thread thread_;
  bool started_ = false;
};

/// Validates faults for a rig with `sensors` channels; std::invalid_argument
/// "rig_emulator.faults.<field>: …".
void validate(const RigFaults& faults, int sensors);

/// The unit of a measurement label of mechanism-state labels ("q" → "rad", "du25" →
/// "m/s", "ddq" → "rad/s2"); "SI" when the label is none of them.
std::string measurement_unit(const std::string& label, const std::vector<std::string>& joint_names);

}  // namespace flexlab
