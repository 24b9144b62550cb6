// Rig protocol: the UDP packets between FlexLab (the host) and a rig's real-time
// target (docs/rig-protocol.md is the normative text; this is its one encoder and
// decoder, used by NetworkRig and by the flexlab-rig emulator).
//
// Every packet, little-endian:
//   header (32 bytes)  magic "FLXR" (u32 0x52584C46), version u16 (= 1), type u8,
//                      flags u8 (0), rig_id u32, session u32 (the host's nonce from
//                      HELLO, echoed by the rig), seq u32 (per sender and session,
//                      1, 2, 3 …), t_send_ns u64 (sender's monotonic clock [ns]),
//                      payload_len u16, reserved u16 (0)
//   payload            by type (below)
//   crc u32            CRC-32 (IEEE 802.3, reflected, as zlib) of header + payload
// Types:
//   HELLO (host → rig)        period_ns u32 (the host's control period), watchdog_periods u16
//                             (the rig turns its motors off after that many periods without
//                             a valid command while armed), reserved u16
//   DESCRIPTION (rig → host)  mechanism u8 (1 L-shape, 2 Feriba-3), sensors u8, actuators u8,
//                             reserved u8, period_ns u32 (the rig's sensor period), watchdog_periods
//                             u16, reserved u16; then per sensor, then per actuator: name char[16],
//                             unit char[8] (NUL-padded ASCII), min f64, max f64 (a sensor's valid
//                             range; an actuator's torque limits)
//   SENSOR (rig → host)       t_sample_ns u64 (rig clock), command_seq u32 (last command applied),
//                             status u32 (RigStatus bits), values f64 × sensors (SI, the units
//                             described), applied f64 × actuators (motor torque from current [N·m])
//   COMMAND (host → rig)      flags u32 (CommandFlag bits), torque f64 × actuators [N·m]
// Units: SI; times in ns.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace flexlab::rigproto {

inline constexpr std::uint32_t kMagic = 0x52584C46;  // "FLXR" in little-endian byte order
inline constexpr std::uint16_t kVersion = 1;
inline constexpr std::size_t kHeaderBytes = 32;
inline constexpr std::size_t kCrcBytes = 4;
inline constexpr std::size_t kMaxPacketBytes = 1400;  // below a 1500-byte MTU: every packet but…
inline constexpr std::size_t kMaxDescriptionBytes = 8192;  // …a DESCRIPTION (sent once: may fragment)
inline constexpr int kMaxChannels = 64;               // sensors, and actuators, each
inline constexpr std::size_t kNameBytes = 16;
inline constexpr std::size_t kUnitBytes = 8;

enum class PacketType : std::uint8_t { kHello = 1, kDescription = 2, kSensor = 3, kCommand = 4 };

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
  kCommandEstop = 1u << 1,  // e-stop: motors off at once, latched
  kCommandClear = 1u << 2,  // clears a latched e-stop or watchdog (the rig stays disarmed)
};

struct Header {
  PacketType type = PacketType::kHello;
  std::uint32_t rig_id = 0;
  std::uint32_t session = 0;
  std::uint32_t seq = 0;
  std::uint64_t t_send_ns = 0;
};

struct Hello {
  std::uint32_t period_ns = 1'000'000;
  std::uint16_t watchdog_periods = 20;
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
  kShort,       // shorter than header + crc, or than its payload_len says
  kMagic,       // not a FlexLab rig packet
  kVersion,     // another protocol version
  kChecksum,    // crc mismatch (corrupted)
  kType,        // unknown type, or not the type expected
  kPayload,     // payload size or contents do not match the type (or the description)
};
const char* to_string(DecodeError e);

/// A datagram's header, checked (magic, version, length, crc); payload is the bytes
/// after the header. error != kNone means nothing else is valid.
struct Frame {
  DecodeError error = DecodeError::kNone;
  Header header{};
  std::span<const std::uint8_t> payload{};
};
Frame decode_frame(std::span<const std::uint8_t> datagram);

/// Encoders: a whole datagram (header, payload, crc) in `out` (cleared first; no
/// allocation once out has kMaxPacketBytes of capacity; a DESCRIPTION may take up to
/// kMaxDescriptionBytes, so receive buffers hold kMaxDescriptionBytes + 1). They throw
/// std::invalid_argument for what cannot be encoded (too many channels, a name too long).
void encode_hello(const Header& h, const Hello& p, std::vector<std::uint8_t>& out);
void encode_description(const Header& h, const Description& p, std::vector<std::uint8_t>& out);
void encode_sensor(const Header& h, const Sensor& p, std::vector<std::uint8_t>& out);
void encode_command(const Header& h, const Command& p, std::vector<std::uint8_t>& out);

/// Payload decoders for a frame of the matching type. Sensor and command sizes are
/// checked against the counts from the description; `out` keeps its capacity.
DecodeError decode_hello(const Frame& f, Hello& out);
DecodeError decode_description(const Frame& f, Description& out);
DecodeError decode_sensor(const Frame& f, int sensors, int actuators, Sensor& out);
DecodeError decode_command(const Frame& f, int actuators, Command& out);

/// CRC-32 (IEEE, as zlib's crc32) of bytes.
std::uint32_t crc32(std::span<const std::uint8_t> bytes);

/// "udp://host:port" → host, port; std::invalid_argument naming what is wrong.
struct UdpAddress {
  std::string host;
  std::uint16_t port = 0;
};
UdpAddress parse_udp_url(const std::string& url);

}  // namespace flexlab::rigproto
