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
// Description (every valid HELLO gets one): mechanism L-shape; the SimRig's
// measurement labels as sensors with units from the mechanism's DOF numbering
// ("q" rad, "dq" rad/s, "ddq" rad/s2; u-labels: translations m, rotations rad, a
// leading "d" per derivative adds /s, /s2) and ranges −inf … +inf, except "q": the
// experiment's optional "rig": {"position_limits_deg": [min, max]} (in rad on the
// wire); actuator "tau" N.m, ∓ the torque limit (±inf if none); period_ns = Ts;
// watchdog_periods as the HELLO asked. A description that does not fit one packet
// is refused (std::invalid_argument, "experiment.sensors: …"): a DESCRIPTION's
// 8192 bytes hold 203 channels (a full-state L-shape has 50 sensors).
//
// The rig thread (start() spawns it, stop() and the destructor join) runs period
// k = 0, 1, … to the absolute deadline (k + 1)·Ts of its Clock (default RealTimeClock(1));
// in each:
//  1. Drain the socket. HELLO (rig_id 0 = any, or ours) → a new session: the sender
//     becomes the host; its nonce, its watchdog_periods; command seq tracking reset;
//     rig seq restarts at 1 (DESCRIPTION and SENSOR share it); disarmed, latches
//     kept (an e-stop stays latched across sessions until CLEAR); DESCRIPTION back.
//     A HELLO repeating the session's nonce from its host (a retry) is answered and
//     disarms too, but keeps both seq counters (the rig's stays increasing for the
//     host, old commands stay refused).
//     COMMAND → accepted only if rig_id and session match, the payload holds the
//     described actuator count, and seq > the last accepted command seq (replays and
//     reordering are refused); every refusal is counted by reason. An accepted
//     command, in this order: ESTOP → e-stop latched, disarmed, torque 0 at once;
//     else CLEAR → e-stop, watchdog and command-fault latches cleared, stays
//     disarmed (even with ARM set); else ARM set and nothing latched → armed; ARM
//     clear → disarmed. Its torque is stored; a non-finite one latches kStatusFault
//     (cleared by CLEAR) and disarms.
//  2. Watchdog (as drive firmware): armed and no accepted command for
//     watchdog_periods consecutive periods → disarmed, kStatusWatchdog latched.
//  3. The torque in effect from now on is written to the SimRig (saturated; 0 when
//     disarmed). Sample y = SimRig.read() (a stuck sensor repeats its value from
//     when the fault was set) and send SENSOR to the host (if there is a session):
//     t_sample_ns = monotonic_ns(), command_seq = last accepted command seq, status
//     bits (armed, estop, watchdog, fault, saturated when |applied| ≥ limit), values,
//     applied = SimRig.applied_torque() (0 when disarmed): the torque of the command
//     echoed, as it acts until the next period.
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
#include "hardware/rig_protocol.h"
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
  nlohmann::json experiment;       // an experiment config (hardware/experiment.h)
  std::string config_dir;          // its paths are relative to this
  std::string host = "127.0.0.1";  // bound address ("" = every interface)
  std::uint16_t port = 0;          // 0: any free port (port() tells)
  std::uint32_t rig_id = 1;
  RigFaults faults{};
  std::shared_ptr<Clock> clock{};  // paces the periods; empty: RealTimeClock(1.0)
};

/// Counters since construction, and the state at the last period.
struct RigEmulatorStats {
  long periods = 0;
  long sessions = 0;            // sessions begun (HELLOs with a new nonce or host)
  long sensor_sent = 0;         // SENSOR packets handed to the socket
  long sensor_dropped = 0;      // SENSOR packets dropped by the loss fault
  long commands_accepted = 0;
  long refused_checksum = 0;    // crc mismatch
  long refused_session = 0;     // a command of no session or another session
  long refused_replay = 0;      // a command seq not above the last accepted
  long refused_payload = 0;     // payload of the wrong size (actuator count) or contents
  long refused_other = 0;       // magic, version, length, type, rig id
  long watchdog_trips = 0;
  long estops = 0;              // e-stops latched (an ESTOP while latched counts no more)
  long send_errors = 0;         // sendto failures the OS reported (the packet is lost)
  bool armed = false;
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
  /// naming the field (the experiment's, "rig_emulator.faults.loss: …") and
  /// std::runtime_error when the socket cannot be bound.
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
  rigproto::Description description_;  // watchdog_periods filled per HELLO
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
