// Rig protocol, version 2: the UDP packets between FlexLab (the host) and a rig's
// real-time target (docs/rig-protocol.md is the normative text; this is its one
// encoder and decoder, used by NetworkRig, by the flexlab-rig emulator and its
// protocol state machine, hardware/rig_session.h).
//
// Every packet, little-endian:
//   header (36 bytes)  magic "FLXR" (u32 0x52584C46), version u16 (= 2), type u8,
//                      flags u8 (0), rig_id u32, session u64 (low half the host's nonce
//                      from HELLO, high half the rig's from DESCRIPTION on; 0 there in
//                      HELLO and CHALLENGE), seq u32 (per sender and session, 1, 2, 3 …),
//                      t_send_ns u64 (sender's monotonic clock [ns]), payload_len u16,
//                      reserved u16 (0)
//   payload            by type (below)
//   mac (16 bytes)     HMAC-SHA-256 under the 32-byte pre-shared key (hardware/rig_key.h)
//                      of header + payload, its first 16 bytes (RFC 2104 truncation,
//                      as HMAC-SHA-256-128 of RFC 4868); libsodium computes and
//                      compares it (in constant time)
// Types:
//   HELLO (host → rig)        period_ns u32 (the host's control period), watchdog_periods u16
//                             (1 … kMaxWatchdogPeriods: the rig turns its motors off after that
//                             many periods without a valid command while armed), reserved u16,
//                             cookie [16] (zero, or the rig's from its CHALLENGE)
//   CHALLENGE (rig → host)    cookie [16] (zero when refused), refusal u8 (Refusal), reserved [3];
//                             smaller than a HELLO, so it amplifies nothing
//   DESCRIPTION (rig → host)  mechanism u8 (1 L-shape, 2 Feriba-3), sensors u8, actuators u8,
//                             reserved u8, period_ns u32 (the rig's sensor period), watchdog_periods
//                             u16, reserved u16; then per sensor, then per actuator: name char[16],
//                             unit char[8] (NUL-padded ASCII), min f64, max f64 (a sensor's valid
//                             range; an actuator's torque limits, which the rig clamps to)
//   SENSOR (rig → host)       t_sample_ns u64 (rig clock), command_seq u32 (last command applied),
//                             status u32 (RigStatus bits), values f64 × sensors (SI, the units
//                             described), applied f64 × actuators (motor torque from current [N·m])
//   COMMAND (host → rig)      flags u32 (CommandFlag bits), torque f64 × actuators [N·m]
// The handshake (HELLO → CHALLENGE → HELLO with its cookie → DESCRIPTION), ownership,
// sequence windows and rate limits are docs/rig-protocol.md's; the rig's side of them
// is hardware/rig_session.h.
// Units: SI; times in ns.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hardware/rig_key.h"

namespace flexlab::rigproto {

inline constexpr std::uint32_t kMagic = 0x52584C46;  // "FLXR" in little-endian byte order
inline constexpr std::uint16_t kVersion = 2;
inline constexpr std::size_t kHeaderBytes = 36;
inline constexpr std::size_t kMacBytes = 16;          // HMAC-SHA-256 truncated to 128 bits
inline constexpr std::size_t kCookieBytes = 16;
inline constexpr std::size_t kMaxPacketBytes = 1400;  // below a 1500-byte MTU: every packet but…
inline constexpr std::size_t kMaxDescriptionBytes = 8192;  // …a DESCRIPTION (sent once: may fragment)
inline constexpr int kMaxChannels = 64;               // sensors, and actuators, each
inline constexpr std::size_t kNameBytes = 16;
inline constexpr std::size_t kUnitBytes = 8;
inline constexpr std::size_t kHelloPayloadBytes = 8 + kCookieBytes;
inline constexpr std::size_t kChallengePayloadBytes = kCookieBytes + 4;
inline constexpr std::size_t kHelloBytes = kHeaderBytes + kHelloPayloadBytes + kMacBytes;          // 76
inline constexpr std::size_t kChallengeBytes = kHeaderBytes + kChallengePayloadBytes + kMacBytes;  // 72
static_assert(kChallengeBytes <= kHelloBytes, "a CHALLENGE must not amplify a HELLO");
/// A rig accepts watchdog_periods 1 … this in a HELLO (and refuses a session above it).
inline constexpr std::uint16_t kMaxWatchdogPeriods = 1000;
/// A packet is fresh when last < seq ≤ last + kSeqWindow (per sender and session): a
/// seq that jumps further ahead is refused, so no one seq can lock a sender out.
inline constexpr std::uint32_t kSeqWindow = 1u << 16;

enum class PacketType : std::uint8_t {
  kHello = 1,
  kDescription = 2,
  kSensor = 3,
  kCommand = 4,
  kChallenge = 5,
};

enum class Mechanism : std::uint8_t { kLShape = 1, kFeriba3 = 2 };

/// SENSOR status bits.
enum RigStatus : std::uint32_t {
  kStatusArmed = 1u << 0,      // motors enabled, commands applied
  kStatusEstop = 1u << 1,      // e-stop latched: motors off until kCommandClear
  kStatusWatchdog = 1u << 2,   // the rig's command watchdog tripped (latched like e-stop)
  kStatusFault = 1u << 3,      // any other rig fault (a sensor, the drive)
  kStatusSaturated = 1u << 4,  // an actuator is at its torque limit
};

/// COMMAND flag bits.
enum CommandFlag : std::uint32_t {
  kCommandArm = 1u << 0,    // set: motors enabled; clear: disarmed (torque ignored)
  kCommandEstop = 1u << 1,  // e-stop: motors off at once, latched (obeyed from any key holder)
  kCommandClear = 1u << 2,  // clears a latched e-stop or watchdog (the rig stays disarmed)
  kCommandClose = 1u << 3,  // ends the session: disarmed, the rig is free for another host
};

/// CHALLENGE refusal codes.
enum class Refusal : std::uint8_t {
  kNone = 0,      // the cookie is valid: send HELLO again with it
  kBusy = 1,      // the session belongs to another host (until it closes or falls silent)
  kWatchdog = 2,  // watchdog_periods outside 1 … kMaxWatchdogPeriods
};
const char* to_string(Refusal r);

using Cookie = std::array<std::uint8_t, kCookieBytes>;
using Mac = std::array<std::uint8_t, kMacBytes>;

struct Header {
  PacketType type = PacketType::kHello;
  std::uint32_t rig_id = 0;
  std::uint64_t session = 0;
  std::uint32_t seq = 0;
  std::uint64_t t_send_ns = 0;
};

/// The session id of a host nonce and a rig nonce.
constexpr std::uint64_t session_id(std::uint32_t host_nonce, std::uint32_t rig_nonce) {
  return static_cast<std::uint64_t>(rig_nonce) << 32 | host_nonce;
}
constexpr std::uint32_t host_nonce(std::uint64_t session) { return static_cast<std::uint32_t>(session); }
constexpr std::uint32_t rig_nonce(std::uint64_t session) { return static_cast<std::uint32_t>(session >> 32); }

/// True when seq is fresh after last: last < seq ≤ last + kSeqWindow.
constexpr bool seq_fresh(std::uint32_t seq, std::uint32_t last) {
  return seq > last && seq - last <= kSeqWindow;
}

struct Hello {
  std::uint32_t period_ns = 1'000'000;
  std::uint16_t watchdog_periods = 20;
  Cookie cookie{};  // zero in a first HELLO
};

struct Challenge {
  Cookie cookie{};
  Refusal refusal = Refusal::kNone;
};

struct Channel {
  std::string name;  // ≤ 16 ASCII bytes
  std::string unit;  // ≤ 8 ASCII bytes
  double min = 0.0;
  double max = 0.0;
};

struct Description {
  Mechanism mechanism = Mechanism::kLShape;
  std::uint32_t period_ns = 1'000'000;
  std::uint16_t watchdog_periods = 20;
  std::vector<Channel> sensors;
  std::vector<Channel> actuators;
};

struct Sensor {
  std::uint64_t t_sample_ns = 0;
  std::uint32_t command_seq = 0;
  std::uint32_t status = 0;
  std::vector<double> values;   // one per described sensor
  std::vector<double> applied;  // one per described actuator
};

struct Command {
  std::uint32_t flags = 0;
  std::vector<double> torque;  // one per described actuator
};

/// Why a datagram was refused.
enum class DecodeError {
  kNone,
  kShort,    // shorter than header + mac, or not the length its payload_len says
  kMagic,    // not a FlexLab rig packet
  kVersion,  // another protocol version (1 had no MAC)
  kMac,      // the MAC does not verify: forged, corrupted, or another key
  kType,     // unknown type, or not the type expected
  kPayload,  // payload size or contents do not match the type (or the description)
};
const char* to_string(DecodeError e);

/// A datagram's header, checked (magic, version, length, then the MAC under key, then
/// the type); payload is the bytes after the header. error != kNone means nothing else
/// is valid. No allocation.
struct Frame {
  DecodeError error = DecodeError::kNone;
  Header header{};
  std::span<const std::uint8_t> payload{};
};
Frame decode_frame(const RigKey& key, std::span<const std::uint8_t> datagram);

/// Encoders: a whole datagram (header, payload, MAC under key) in `out` (cleared first;
/// no allocation once out has kMaxPacketBytes of capacity; a DESCRIPTION may take up to
/// kMaxDescriptionBytes, so receive buffers hold kMaxDescriptionBytes + 1). They throw
/// std::invalid_argument for what cannot be encoded (too many channels, a name too long).
void encode_hello(const RigKey& key, const Header& h, const Hello& p, std::vector<std::uint8_t>& out);
void encode_challenge(const RigKey& key, const Header& h, const Challenge& p, std::vector<std::uint8_t>& out);
void encode_description(const RigKey& key, const Header& h, const Description& p, std::vector<std::uint8_t>& out);
void encode_sensor(const RigKey& key, const Header& h, const Sensor& p, std::vector<std::uint8_t>& out);
void encode_command(const RigKey& key, const Header& h, const Command& p, std::vector<std::uint8_t>& out);

/// Payload decoders for a frame of the matching type. Sensor and command sizes are
/// checked against the counts from the description; `out` keeps its capacity.
DecodeError decode_hello(const Frame& f, Hello& out);
DecodeError decode_challenge(const Frame& f, Challenge& out);
DecodeError decode_description(const Frame& f, Description& out);
DecodeError decode_sensor(const Frame& f, int sensors, int actuators, Sensor& out);
DecodeError decode_command(const Frame& f, int actuators, Command& out);

/// HMAC-SHA-256 (RFC 2104) of data under a key of any length, by libsodium
/// (crypto_auth_hmacsha256_init/update/final). No allocation.
std::array<std::uint8_t, 32> hmac_sha256(std::span<const std::uint8_t> key, std::span<const std::uint8_t> data);
/// A packet's MAC: hmac_sha256(key, bytes), its first kMacBytes.
Mac packet_mac(const RigKey& key, std::span<const std::uint8_t> bytes);
/// A non-zero random 32-bit nonce (libsodium's randombytes_buf).
std::uint32_t random_nonce();

/// "udp://host:port" → host, port; std::invalid_argument naming what is wrong.
struct UdpAddress {
  std::string host;
  std::uint16_t port = 0;
};
UdpAddress parse_udp_url(const std::string& url);

}  // namespace flexlab::rigproto
