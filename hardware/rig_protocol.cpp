#include "hardware/rig_protocol.h"

#include <sodium.h>

#include <cstring>
#include <stdexcept>

namespace flexlab::rigproto {

namespace {

// Little-endian writers and readers, byte by byte (independent of the host's order).
void put_u8(std::vector<std::uint8_t>& out, std::uint8_t v) { out.push_back(v); }
void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_u64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_f64(std::vector<std::uint8_t>& out, double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  put_u64(out, bits);
}
void put_text(std::vector<std::uint8_t>& out, const std::string& s, std::size_t width,
              const char* field) {
  if (s.size() > width) {
    throw std::invalid_argument(std::string("rig_protocol.") + field + ": \"" + s +
                                "\" is longer than " + std::to_string(width) + " bytes");
  }
  for (std::size_t i = 0; i < width; ++i) out.push_back(i < s.size() ? s[i] : 0);
}

std::uint64_t get_le(const std::uint8_t* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}
double get_f64(const std::uint8_t* p) {
  const std::uint64_t bits = get_le(p, 8);
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}
std::string get_text(const std::uint8_t* p, std::size_t width) {
  std::size_t n = 0;
  while (n < width && p[n] != 0) ++n;
  return std::string(reinterpret_cast<const char*>(p), n);
}

void begin(const Header& h, PacketType type, std::vector<std::uint8_t>& out) {
  out.clear();
  put_u32(out, kMagic);
  put_u16(out, kVersion);
  put_u8(out, static_cast<std::uint8_t>(type));
  put_u8(out, 0);
  put_u32(out, h.rig_id);
  put_u64(out, h.session);
  put_u32(out, h.seq);
  put_u64(out, h.t_send_ns);
  put_u16(out, 0);  // payload_len, filled in by finish()
  put_u16(out, 0);
}

constexpr std::size_t kPayloadLenAt = 32;

void finish(const RigKey& key, std::vector<std::uint8_t>& out, std::size_t limit = kMaxPacketBytes) {
  const std::size_t payload = out.size() - kHeaderBytes;
  if (out.size() + kMacBytes > limit) {
    throw std::invalid_argument("rig_protocol: packet of " + std::to_string(out.size() + kMacBytes) +
                                " bytes exceeds " + std::to_string(limit));
  }
  out[kPayloadLenAt] = static_cast<std::uint8_t>(payload);
  out[kPayloadLenAt + 1] = static_cast<std::uint8_t>(payload >> 8);
  const Mac mac = packet_mac(key, out);
  out.insert(out.end(), mac.begin(), mac.end());
}

void check_count(std::size_t n, const char* field) {
  if (n > static_cast<std::size_t>(kMaxChannels)) {
    throw std::invalid_argument(std::string("rig_protocol.") + field + ": " + std::to_string(n) +
                                " channels, at most " + std::to_string(kMaxChannels));
  }
}

constexpr std::size_t kChannelBytes = kNameBytes + kUnitBytes + 16;

}  // namespace

const char* to_string(DecodeError e) {
  switch (e) {
    case DecodeError::kNone: return "ok";
    case DecodeError::kShort: return "short packet";
    case DecodeError::kMagic: return "not a rig packet (magic)";
    case DecodeError::kVersion: return "unsupported protocol version";
    case DecodeError::kMac: return "authentication failed (MAC)";
    case DecodeError::kType: return "unexpected packet type";
    case DecodeError::kPayload: return "payload does not match its type";
  }
  return "?";
}

const char* to_string(Refusal r) {
  switch (r) {
    case Refusal::kNone: return "none";
    case Refusal::kBusy: return "busy: the rig's session belongs to another host";
    case Refusal::kWatchdog: return "watchdog_periods out of range";
  }
  return "?";
}

std::array<std::uint8_t, 32> hmac_sha256(std::span<const std::uint8_t> key, std::span<const std::uint8_t> data) {
  crypto_auth_hmacsha256_state state;
  std::array<std::uint8_t, 32> out{};
  crypto_auth_hmacsha256_init(&state, key.data(), key.size());
  crypto_auth_hmacsha256_update(&state, data.data(), data.size());
  crypto_auth_hmacsha256_final(&state, out.data());
  sodium_memzero(&state, sizeof state);
  return out;
}

Mac packet_mac(const RigKey& key, std::span<const std::uint8_t> bytes) {
  const std::array<std::uint8_t, 32> full = hmac_sha256(key.bytes, bytes);
  Mac mac;
  std::memcpy(mac.data(), full.data(), mac.size());
  return mac;
}

std::uint32_t random_nonce() {
  static const bool ready = sodium_init() >= 0;
  if (!ready) throw std::runtime_error("libsodium: sodium_init failed");
  std::uint32_t n = 0;
  while (n == 0) randombytes_buf(&n, sizeof n);
  return n;
}

Frame decode_frame(const RigKey& key, std::span<const std::uint8_t> d) {
  Frame f;
  if (d.size() < kHeaderBytes + kMacBytes) return {DecodeError::kShort};
  const std::uint8_t* p = d.data();
  if (get_le(p, 4) != kMagic) return {DecodeError::kMagic};
  if (get_le(p + 4, 2) != kVersion) return {DecodeError::kVersion};
  const std::size_t payload_len = get_le(p + kPayloadLenAt, 2);
  if (d.size() != kHeaderBytes + payload_len + kMacBytes) return {DecodeError::kShort};
  const Mac mac = packet_mac(key, d.subspan(0, kHeaderBytes + payload_len));
  if (crypto_verify_16(mac.data(), p + kHeaderBytes + payload_len) != 0) return {DecodeError::kMac};
  const std::uint8_t type = p[6];
  if (type < 1 || type > 5) return {DecodeError::kType};
  f.header.type = static_cast<PacketType>(type);
  f.header.rig_id = static_cast<std::uint32_t>(get_le(p + 8, 4));
  f.header.session = get_le(p + 12, 8);
  f.header.seq = static_cast<std::uint32_t>(get_le(p + 20, 4));
  f.header.t_send_ns = get_le(p + 24, 8);
  f.payload = d.subspan(kHeaderBytes, payload_len);
  return f;
}

void encode_hello(const RigKey& key, const Header& h, const Hello& p, std::vector<std::uint8_t>& out) {
  begin(h, PacketType::kHello, out);
  put_u32(out, p.period_ns);
  put_u16(out, p.watchdog_periods);
  put_u16(out, 0);
  out.insert(out.end(), p.cookie.begin(), p.cookie.end());
  finish(key, out);
}

void encode_challenge(const RigKey& key, const Header& h, const Challenge& p, std::vector<std::uint8_t>& out) {
  begin(h, PacketType::kChallenge, out);
  out.insert(out.end(), p.cookie.begin(), p.cookie.end());
  put_u8(out, static_cast<std::uint8_t>(p.refusal));
  for (int i = 0; i < 3; ++i) put_u8(out, 0);
  finish(key, out);
}

void encode_description(const RigKey& key, const Header& h, const Description& p, std::vector<std::uint8_t>& out) {
  check_count(p.sensors.size(), "description.sensors");
  check_count(p.actuators.size(), "description.actuators");
  begin(h, PacketType::kDescription, out);
  put_u8(out, static_cast<std::uint8_t>(p.mechanism));
  put_u8(out, static_cast<std::uint8_t>(p.sensors.size()));
  put_u8(out, static_cast<std::uint8_t>(p.actuators.size()));
  put_u8(out, 0);
  put_u32(out, p.period_ns);
  put_u16(out, p.watchdog_periods);
  put_u16(out, 0);
  for (const auto* list : {&p.sensors, &p.actuators}) {
    for (const Channel& c : *list) {
      put_text(out, c.name, kNameBytes, "channel.name");
      put_text(out, c.unit, kUnitBytes, "channel.unit");
      put_f64(out, c.min);
      put_f64(out, c.max);
    }
  }
  finish(key, out, kMaxDescriptionBytes);
}

void encode_sensor(const RigKey& key, const Header& h, const Sensor& p, std::vector<std::uint8_t>& out) {
  check_count(p.values.size(), "sensor.values");
  check_count(p.applied.size(), "sensor.applied");
  begin(h, PacketType::kSensor, out);
  put_u64(out, p.t_sample_ns);
  put_u32(out, p.command_seq);
  put_u32(out, p.status);
  for (double v : p.values) put_f64(out, v);
  for (double v : p.applied) put_f64(out, v);
  finish(key, out);
}

void encode_command(const RigKey& key, const Header& h, const Command& p, std::vector<std::uint8_t>& out) {
  check_count(p.torque.size(), "command.torque");
  begin(h, PacketType::kCommand, out);
  put_u32(out, p.flags);
  for (double v : p.torque) put_f64(out, v);
  finish(key, out);
}

DecodeError decode_hello(const Frame& f, Hello& out) {
  if (f.error != DecodeError::kNone) return f.error;
  if (f.header.type != PacketType::kHello) return DecodeError::kType;
  if (f.payload.size() != kHelloPayloadBytes) return DecodeError::kPayload;
  out.period_ns = static_cast<std::uint32_t>(get_le(f.payload.data(), 4));
  out.watchdog_periods = static_cast<std::uint16_t>(get_le(f.payload.data() + 4, 2));
  std::memcpy(out.cookie.data(), f.payload.data() + 8, kCookieBytes);
  if (out.period_ns == 0 || out.watchdog_periods == 0) return DecodeError::kPayload;
  return DecodeError::kNone;
}

DecodeError decode_challenge(const Frame& f, Challenge& out) {
  if (f.error != DecodeError::kNone) return f.error;
  if (f.header.type != PacketType::kChallenge) return DecodeError::kType;
  if (f.payload.size() != kChallengePayloadBytes) return DecodeError::kPayload;
  const std::uint8_t r = f.payload[kCookieBytes];
  if (r > static_cast<std::uint8_t>(Refusal::kWatchdog)) return DecodeError::kPayload;
  std::memcpy(out.cookie.data(), f.payload.data(), kCookieBytes);
  out.refusal = static_cast<Refusal>(r);
  return DecodeError::kNone;
}

DecodeError decode_description(const Frame& f, Description& out) {
  if (f.error != DecodeError::kNone) return f.error;
  if (f.header.type != PacketType::kDescription) return DecodeError::kType;
  const auto& pl = f.payload;
  if (pl.size() < 12) return DecodeError::kPayload;
  const int ns = pl[1], na = pl[2];
  if (ns > kMaxChannels || na > kMaxChannels) return DecodeError::kPayload;
  if (pl.size() != 12 + static_cast<std::size_t>(ns + na) * kChannelBytes) return DecodeError::kPayload;
  if (pl[0] != 1 && pl[0] != 2) return DecodeError::kPayload;
  out.mechanism = static_cast<Mechanism>(pl[0]);
  out.period_ns = static_cast<std::uint32_t>(get_le(pl.data() + 4, 4));
  out.watchdog_periods = static_cast<std::uint16_t>(get_le(pl.data() + 8, 2));
  out.sensors.clear();
  out.actuators.clear();
  const std::uint8_t* c = pl.data() + 12;
  for (int i = 0; i < ns + na; ++i, c += kChannelBytes) {
    Channel ch{get_text(c, kNameBytes), get_text(c + kNameBytes, kUnitBytes),
               get_f64(c + kNameBytes + kUnitBytes), get_f64(c + kNameBytes + kUnitBytes + 8)};
    (i < ns ? out.sensors : out.actuators).push_back(std::move(ch));
  }
  return DecodeError::kNone;
}

DecodeError decode_sensor(const Frame& f, int sensors, int actuators, Sensor& out) {
  if (f.error != DecodeError::kNone) return f.error;
  if (f.header.type != PacketType::kSensor) return DecodeError::kType;
  const auto& pl = f.payload;
  if (pl.size() != 16 + 8 * static_cast<std::size_t>(sensors + actuators)) return DecodeError::kPayload;
  out.t_sample_ns = get_le(pl.data(), 8);
  out.command_seq = static_cast<std::uint32_t>(get_le(pl.data() + 8, 4));
  out.status = static_cast<std::uint32_t>(get_le(pl.data() + 12, 4));
  out.values.resize(sensors);
  out.applied.resize(actuators);
  const std::uint8_t* v = pl.data() + 16;
  for (int i = 0; i < sensors; ++i, v += 8) out.values[i] = get_f64(v);
  for (int i = 0; i < actuators; ++i, v += 8) out.applied[i] = get_f64(v);
  return DecodeError::kNone;
}

DecodeError decode_command(const Frame& f, int actuators, Command& out) {
  if (f.error != DecodeError::kNone) return f.error;
  if (f.header.type != PacketType::kCommand) return DecodeError::kType;
  const auto& pl = f.payload;
  if (pl.size() != 4 + 8 * static_cast<std::size_t>(actuators)) return DecodeError::kPayload;
  out.flags = static_cast<std::uint32_t>(get_le(pl.data(), 4));
  out.torque.resize(actuators);
  for (int i = 0; i < actuators; ++i) out.torque[i] = get_f64(pl.data() + 4 + 8 * i);
  return DecodeError::kNone;
}

UdpAddress parse_udp_url(const std::string& url) {
  const std::string scheme = "udp://";
  if (url.rfind(scheme, 0) != 0) {
    throw std::invalid_argument("rig: \"" + url + "\" must look like udp://host:port");
  }
  const std::string rest = url.substr(scheme.size());
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == rest.size()) {
    throw std::invalid_argument("rig: \"" + url + "\" needs a host and a port (udp://host:port)");
  }
  const std::string port = rest.substr(colon + 1);
  if (port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5 ||
      std::stoul(port) == 0 || std::stoul(port) > 65535) {
    throw std::invalid_argument("rig: port \"" + port + "\" must be 1 … 65535");
  }
  return {rest.substr(0, colon), static_cast<std::uint16_t>(std::stoul(port))};
}

}  // namespace flexlab::rigproto
