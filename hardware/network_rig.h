// NetworkRig: the Rig of a real rig's real-time target over the rig protocol, version 2
// (hardware/rig_protocol.h, docs/rig-protocol.md), UDP, every packet authenticated by
// a MAC under the pre-shared key (config.key; the all-zero key only with
// config.insecure_no_key).
//
// Connecting: HELLO (a fresh random nonce, the Loop's period, the rig's watchdog) is
// sent every 100 ms; the rig's CHALLENGE gives a cookie, which the next HELLO carries
// at once; the rig's DESCRIPTION with our nonce opens the session (its id: our nonce
// and the rig's). A CHALLENGE refusing us "busy" (the rig's session belongs to another
// host) is retried until connect_timeout, then std::runtime_error "… busy …"; one
// refusing our watchdog_periods is std::invalid_argument; no answer within
// connect_timeout → std::runtime_error "no answer to HELLO" (a rig answers nothing
// whose MAC fails: a wrong key looks like no rig). The description gives the sensors
// (measurement labels, units, valid ranges) and the actuators (torque limits).
//
// Each period, on the Loop's thread:
//   read()   drains the socket; a SENSOR packet is accepted only if its MAC, rig id,
//            session and size are right and its seq is fresh (above the last accepted,
//            by at most rigproto::kSeqWindow: a replayed, reordered or far-jumping packet
//            is refused); gaps count as lost; every refusal is counted by reason. The newest
//            accepted values are returned (the previous ones again if none came: a
//            repeat). No accepted packet within stale_periods periods → our watchdog:
//            a zero, disarmed command is sent, the rig is faulted and read() throws
//            RigFault; so does a sensor outside its described range (position limits),
//            a latched e-stop or watchdog reported by the rig while we are armed, and
//            our own e-stop. The Loop ends the run on it (the session shows the error).
//   write()  torques clamped to min(torque_limit, the rig's limits) on our side too and
//            sent with the ARM flag only while armed; disarmed, faulted or e-stopped the
//            command is zero (with ESTOP once e-stopped). Loads are ignored (a real rig).
//   advance_to() does nothing: the Loop's Clock paces a hardware run.
// From any thread: arm() (nothing moves before it), disarm(), estop() — always wins: it
// is latched here, sent at once from the calling thread (twice, fresh seqs) and on every
// later command — close() and stats(). close() (and the destructor) sends CLOSE: the
// rig disarms and is free for another host at once (otherwise its session lapses when
// we fall silent: docs/rig-protocol.md). A NetworkRig that replaces another (a new run
// on the same rig) closes the old one from config.before_connect.
// Time: time() is this host's CLOCK_MONOTONIC [s] since construction; units SI.
#pragma once

#include <Eigen/Dense>
#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "hardware/clock.h"
#include "hardware/rig.h"
#include "hardware/rig_key.h"
#include "hardware/rig_protocol.h"
#include "hardware/udp_socket.h"

namespace flexlab {

/// A rig failure that ends the run: our watchdog, a limit, an e-stop.
struct RigFault : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct NetworkRigConfig {
  std::string url;                  // "udp://host:port" of the rig's target
  double period = 0.001;            // [s] the Loop's Ts, sent in HELLO
  int stale_periods = 20;           // our watchdog [periods] (≥ 1)
  int rig_watchdog_periods = 20;    // asked of the rig in HELLO (1 … rigproto::kMaxWatchdogPeriods)
  double connect_timeout = 1.0;     // [s]
  Eigen::VectorXd torque_limit{};   // our side, per actuator [N·m] (empty: the rig's only)
  std::vector<std::string> expect_sensors{};  // if given, the rig must measure exactly these
  RigKey key{};                     // the pre-shared key (load_rig_key); all zero: none
  bool insecure_no_key = false;     // must be set to connect with the all-zero key
  /// Called once, just before the first HELLO: e.g. to close() the NetworkRig this one
  /// replaces (a rig serves one host socket at a time). Empty: nothing.
  std::function<void()> before_connect{};
};

/// Counters since connection (consistent per field, read from any thread).
struct NetworkRigStats {
  long sensor_accepted = 0;
  long lost = 0;             // seq gaps
  long refused_replay = 0;   // seq not above the last accepted (replayed or reordered)
  long refused_window = 0;   // seq more than rigproto::kSeqWindow above the last accepted
  long refused_mac = 0;      // the MAC did not verify (forged, corrupted, another key)
  long refused_other = 0;    // length, magic, version, type, rig id, session, size
  long repeats = 0;          // periods that found no new packet
  long commands_sent = 0;
  std::uint32_t rig_status = 0;   // the last accepted packet's RigStatus bits
  double last_age = 0.0;          // [s] age of the newest accepted packet at the last read
  bool armed = false;
  bool estopped = false;
  bool faulted = false;
  std::string fault;              // why, empty if not faulted
};

class NetworkRig : public Rig {
 public:
  /// Connects (handshake); std::invalid_argument for a bad config field
  /// ("network_rig.stale_periods: …", "network_rig.key: …") or a rig that does not fit
  /// (expect_sensors); std::runtime_error for no answer or a busy rig.
  explicit NetworkRig(NetworkRigConfig config);
  ~NetworkRig() override;

  std::vector<std::string> measurement_labels() const override { return labels_; }
  int num_actuators() const override { return static_cast<int>(description_.actuators.size()); }
  double time() const override;
  /// No heap allocation once the first packet is in (a fault builds its message).
  const Measurement& read() override;
  void write(const Eigen::VectorXd& actuator_torque, const std::vector<NodalLoad>& loads) override;
  const Eigen::VectorXd& applied_torque() const override { return applied_; }
  void advance_to(double) override {}

  void arm();
  void disarm();
  void estop();
  /// Clears our e-stop and fault latches and asks the rig to clear its own (stays disarmed).
  void clear();
  /// Ends the session: CLOSE is sent (twice; with E-STOP if e-stopped), the rig is free
  /// for another host; from then on read() throws RigFault "rig: session closed" and
  /// nothing more is sent. Idempotent.
  void close();
  NetworkRigStats stats() const;
  const rigproto::Description& description() const { return description_; }
  const NetworkRigConfig& config() const { return config_; }

 private:
  void send_command(std::uint32_t flags, const Eigen::VectorXd& torque);
  void handshake();
  void receive_all();
  [[noreturn]] void fault(const std::string& why);

  NetworkRigConfig config_;
  rigproto::UdpAddress address_;
  UdpPeer peer_;
  UdpSocket socket_;
  std::uint64_t session_ = 0;      // our nonce, then (from the DESCRIPTION) with the rig's
  std::uint32_t rig_id_ = 0;
  rigproto::Description description_;
  std::vector<std::string> labels_;
  Eigen::VectorXd limit_;          // effective per-actuator limit [N·m]
  std::uint64_t t_origin_ns_ = 0;

  // Loop thread only.
  std::vector<std::uint8_t> rx_;
  std::vector<std::uint8_t> tx_loop_;
  rigproto::Sensor packet_;
  rigproto::Command command_;
  Eigen::VectorXd y_;
  Measurement sample_;  // read()'s: {time(), y_}
  Eigen::VectorXd applied_;
  Eigen::VectorXd zero_;
  std::uint32_t last_seq_ = 0;
  std::uint64_t last_rx_ns_ = 0;
  bool have_packet_ = false;

  std::atomic<std::uint32_t> tx_seq_{0};
  std::atomic<bool> armed_{false};
  std::atomic<bool> estop_{false};
  std::atomic<bool> faulted_{false};
  std::atomic<bool> closed_{false};
  mutable std::mutex stats_mutex_;  // guards stats_ (the socket's sendto is safe from any thread)
  NetworkRigStats stats_;
};

}  // namespace flexlab
