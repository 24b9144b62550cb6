// RigSession: the rig side of the rig protocol, version 2 (docs/rig-protocol.md), as
// plain data and plain functions — no socket, thread or plant: the emulator
// (hardware/emulator/rig_emulator.h) feeds it each datagram and each period's end, and so can a
// fuzzer or a test.
//
// rig_receive(), one datagram from `from` at now_ns:
//   - A datagram that fails decode_frame (its MAC above all) is dropped, counted, and
//     gets NO reply.
//   - HELLO (rig_id 0 or ours). From the session's owner, with its session's nonce: a
//     retry (the DESCRIPTION was lost) — seq-checked like every packet of the session,
//     answered with the DESCRIPTION again; nothing else changes. Any other HELLO first
//     takes a token from the HELLO bucket (kHelloRate per s, kHelloBurst; none left: no
//     reply), then: a session owned by another host → CHALLENGE "busy"; watchdog_periods
//     outside 1 … kMaxWatchdogPeriods → CHALLENGE "watchdog"; no valid, unused cookie →
//     CHALLENGE with a cookie (a CHALLENGE is smaller than a HELLO: nothing is
//     amplified); a valid cookie → the session opens: the sender (address and port)
//     owns it, session id = the HELLO's nonce | a fresh rig nonce << 32, both seqs
//     restart, disarmed (latches kept), and the DESCRIPTION is the answer.
//     A cookie is the first 16 bytes of HMAC-SHA-256 under the rig's own random secret of
//     the sender's address, port and nonce and the second on the monotonic clock; it is
//     good in that second and the next (1 … 2 s) and once only (kUsedCookies remembered).
//   - COMMAND with E-STOP set: obeyed from anyone with the key, whatever its session or
//     seq (stopping is always safe); it counts as the owner's command only if it is one.
//   - Any other COMMAND: only from the owner, in its session, with a fresh seq
//     (rigproto::seq_fresh: above the last accepted packet's, by at most kSeqWindow).
//     Then, in order: E-STOP → latched, disarmed; else CLEAR → latches cleared,
//     disarmed; else ARM with nothing latched → armed; else disarmed. Each torque is
//     clamped to the described actuator's [min, max] (counted; ±∞ clamps nothing); a
//     non-finite one latches a command fault, disarms and zeroes the torque. Last,
//     CLOSE → the session ends (disarmed; the rig is free for another host).
// rig_end_period(), once per rig period: armed and no owner's command for
// watchdog_periods periods → disarmed, watchdog latched; no accepted packet from the
// owner for max(watchdog_periods periods, kSessionIdleNs) → the session lapses (ends).
// Every refusal is counted by reason (RigSessionStats).
// Units: times [ns] on CLOCK_MONOTONIC, torques [N·m].
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "hardware/rig_key.h"
#include "hardware/rig_protocol.h"
#include "hardware/udp_socket.h"

namespace flexlab {

inline constexpr double kHelloRate = 20.0;   // HELLO answers per second, sustained
inline constexpr double kHelloBurst = 10.0;  // … and at once
inline constexpr std::uint64_t kSessionIdleNs = 1'000'000'000;  // a silent owner's session lapses after this, at least
inline constexpr std::uint64_t kCookieSecondNs = 1'000'000'000;  // a cookie is good in its second and the next
inline constexpr std::size_t kUsedCookies = 64;  // ≥ the sessions that can open in a cookie's 2 s (10 + 2·20)
static_assert(kUsedCookies >= kHelloBurst + 2 * kHelloRate, "a used cookie must be remembered while it is good");

struct RigSessionConfig {
  RigKey key{};
  std::uint32_t rig_id = 1;
  rigproto::Description description;  // what DESCRIPTION says (watchdog_periods: the session's)
};

/// Counters since construction.
struct RigSessionStats {
  long sessions = 0;           // sessions opened
  long sessions_closed = 0;    // ended by the owner's CLOSE
  long sessions_lapsed = 0;    // ended by the owner's silence
  long commands_accepted = 0;  // from the owner, in the session, fresh
  long commands_clamped = 0;   // accepted commands with a torque beyond the described limits
  long challenges_sent = 0;    // CHALLENGE answers (a cookie, or a refusal)
  long descriptions_sent = 0;
  long estops = 0;             // e-stops latched (an E-STOP while latched counts no more)
  long foreign_estops = 0;     // E-STOPs obeyed from outside the session (another sender, session or seq)
  long watchdog_trips = 0;
  long refused_mac = 0;        // MAC did not verify (forged, corrupted, another key): no reply
  long refused_short = 0;      // malformed: length, magic, version, unknown type
  long refused_rig_id = 0;     // another rig's id
  long refused_type = 0;       // a type the rig does not take (DESCRIPTION, SENSOR, CHALLENGE)
  long refused_payload = 0;    // a payload of the wrong size or contents
  long refused_session = 0;    // a command of no session, another session, or not from the owner
  long refused_replay = 0;     // seq not above the last accepted (replayed, reordered)
  long refused_window = 0;     // seq more than kSeqWindow above the last accepted
  long refused_rate = 0;       // a HELLO beyond the bucket: no reply
  long refused_busy = 0;       // a HELLO while another host owns the session
  long refused_watchdog = 0;   // a HELLO asking for watchdog_periods outside 1 … kMaxWatchdogPeriods
  long refused_cookie = 0;     // a HELLO with a cookie that is not (or no longer) good
};

/// What the rig's protocol layer holds (plain data; the rig thread's alone).
struct RigSession {
  bool open = false;               // a session exists
  UdpPeer host{};                  // its owner
  std::uint64_t session = 0;       // its id
  std::uint16_t watchdog_periods = 20;
  std::uint32_t tx_seq = 0;        // the rig's packets in this session
  std::uint32_t last_rx_seq = 0;   // the owner's last accepted packet
  std::uint32_t last_command = 0;  // the owner's last accepted COMMAND (SENSOR.command_seq)
  std::uint64_t last_heard_ns = 0; // when the owner's last packet was accepted
  bool armed = false;
  bool estop = false;
  bool watchdog = false;
  bool command_fault = false;      // a non-finite torque (CLEAR clears it)
  bool plant_fault = false;        // set by the rig (its plant or drive failed): no ARM
  long silent = 0;                 // periods armed without an accepted command
  std::vector<double> torque;      // the last accepted command's, clamped [N·m]
  double tokens = kHelloBurst;     // the HELLO bucket
  std::uint64_t tokens_ns = 0;
  std::array<std::uint8_t, 32> cookie_secret{};
  std::array<rigproto::Cookie, kUsedCookies> used_cookies{};
  std::size_t used_next = 0;
  rigproto::Command command;       // decode buffer
  rigproto::Hello hello;
  RigSessionStats stats;
};

/// A rig with no session: torque sized to the actuators, a random cookie secret, a
/// full HELLO bucket at now_ns.
RigSession new_rig_session(const RigSessionConfig& config, std::uint64_t now_ns);

/// One datagram (see above). `reply` is cleared, then holds the datagram to send back
/// to `from`, if any. Returns true when it was a COMMAND accepted from the owner (the
/// command watchdog's input).
bool rig_receive(RigSession& s, const RigSessionConfig& config, std::span<const std::uint8_t> datagram,
                 const UdpPeer& from, std::uint64_t now_ns, std::vector<std::uint8_t>& reply);

/// The end of a rig period (see above).
void rig_end_period(RigSession& s, const RigSessionConfig& config, bool command_accepted, std::uint64_t now_ns);

/// The header of the rig's next packet of the session (its seq taken).
rigproto::Header rig_next_header(RigSession& s, const RigSessionConfig& config, rigproto::PacketType type,
                                 std::uint64_t now_ns);

}  // namespace flexlab
