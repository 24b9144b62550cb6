#include "hardware/rig_session.h"

#include <sodium.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace flexlab {

using namespace rigproto;

namespace {

// A cookie for (sender, nonce) in the given second.
Cookie cookie_for(const RigSession& s, const UdpPeer& from, std::uint32_t nonce, std::uint64_t second) {
  std::array<std::uint8_t, 4 + 2 + 4 + 8> in{};
  std::memcpy(in.data(), &from.addr.sin_addr.s_addr, 4);  // network byte order, as on the wire
  std::memcpy(in.data() + 4, &from.addr.sin_port, 2);
  for (int i = 0; i < 4; ++i) in[6 + i] = static_cast<std::uint8_t>(nonce >> (8 * i));
  for (int i = 0; i < 8; ++i) in[10 + i] = static_cast<std::uint8_t>(second >> (8 * i));
  const auto full = hmac_sha256(s.cookie_secret, in);
  Cookie c;
  std::memcpy(c.data(), full.data(), c.size());
  return c;
}

bool same(const Cookie& a, const Cookie& b) { return crypto_verify_16(a.data(), b.data()) == 0; }

bool is_zero(const Cookie& c) {
  return std::all_of(c.begin(), c.end(), [](std::uint8_t b) { return b == 0; });
}

// Good now (this second or the last) and not used yet.
bool cookie_good(const RigSession& s, const Cookie& c, const UdpPeer& from, std::uint32_t nonce,
                 std::uint64_t now_ns) {
  const std::uint64_t second = now_ns / kCookieSecondNs;
  const bool valid = same(c, cookie_for(s, from, nonce, second)) ||
                     (second > 0 && same(c, cookie_for(s, from, nonce, second - 1)));
  if (!valid) return false;
  for (const Cookie& used : s.used_cookies) {
    if (same(used, c)) return false;
  }
  return true;
}

bool take_token(RigSession& s, std::uint64_t now_ns) {
  if (now_ns > s.tokens_ns) {
    s.tokens = std::min(kHelloBurst, s.tokens + static_cast<double>(now_ns - s.tokens_ns) * 1e-9 * kHelloRate);
    s.tokens_ns = now_ns;
  }
  if (s.tokens < 1.0) return false;
  s.tokens -= 1.0;
  return true;
}

void challenge(RigSession& s, const RigSessionConfig& c, std::uint64_t session, const Cookie& cookie,
               Refusal refusal, std::uint64_t now_ns, std::vector<std::uint8_t>& reply) {
  encode_challenge(c.key, {PacketType::kChallenge, c.rig_id, session, 0, now_ns}, {cookie, refusal}, reply);
  ++s.stats.challenges_sent;
}

void describe(RigSession& s, const RigSessionConfig& c, std::uint64_t now_ns, std::vector<std::uint8_t>& reply) {
  Description d = c.description;  // (a handshake may allocate; the control path does not come here)
  d.watchdog_periods = s.watchdog_periods;
  encode_description(c.key, rig_next_header(s, c, PacketType::kDescription, now_ns), d, reply);
  ++s.stats.descriptions_sent;
}

void end_session(RigSession& s) {
  s.open = false;
  s.armed = false;
  s.silent = 0;
  std::fill(s.torque.begin(), s.torque.end(), 0.0);
}

void latch_estop(RigSession& s) {
  if (!s.estop) ++s.stats.estops;
  s.estop = true;
  s.armed = false;
  std::fill(s.torque.begin(), s.torque.end(), 0.0);
}

void handle_hello(RigSession& s, const RigSessionConfig& c, const Frame& f, const UdpPeer& from,
                  std::uint64_t now_ns, std::vector<std::uint8_t>& reply) {
  if (decode_hello(f, s.hello) != DecodeError::kNone || rig_nonce(f.header.session) != 0 ||
      host_nonce(f.header.session) == 0) {
    ++s.stats.refused_payload;
    return;
  }
  const std::uint32_t nonce = host_nonce(f.header.session);
  const bool owner = s.open && from == s.host;
  if (owner && nonce == host_nonce(s.session)) {  // a retry: the owner lost its DESCRIPTION
    if (f.header.seq <= s.last_rx_seq) {
      ++s.stats.refused_replay;
      return;
    }
    if (!seq_fresh(f.header.seq, s.last_rx_seq)) {
      ++s.stats.refused_window;
      return;
    }
    if (!take_token(s, now_ns)) {
      ++s.stats.refused_rate;
      return;
    }
    s.last_rx_seq = f.header.seq;
    s.last_heard_ns = now_ns;
    describe(s, c, now_ns, reply);
    return;
  }
  if (!take_token(s, now_ns)) {
    ++s.stats.refused_rate;
    return;
  }
  if (s.open && !owner) {
    ++s.stats.refused_busy;
    challenge(s, c, f.header.session, {}, Refusal::kBusy, now_ns, reply);
    return;
  }
  if (s.hello.watchdog_periods < 1 || s.hello.watchdog_periods > kMaxWatchdogPeriods) {
    ++s.stats.refused_watchdog;
    challenge(s, c, f.header.session, {}, Refusal::kWatchdog, now_ns, reply);
    return;
  }
  if (is_zero(s.hello.cookie) || !cookie_good(s, s.hello.cookie, from, nonce, now_ns)) {
    if (!is_zero(s.hello.cookie)) ++s.stats.refused_cookie;
    challenge(s, c, f.header.session, cookie_for(s, from, nonce, now_ns / kCookieSecondNs), Refusal::kNone,
              now_ns, reply);
    return;
  }
  // Proven: the sender holds the key and receives at its address, just now.
  s.used_cookies[s.used_next] = s.hello.cookie;
  s.used_next = (s.used_next + 1) % kUsedCookies;
  end_session(s);
  s.open = true;
  s.host = from;
  s.session = session_id(nonce, random_nonce());
  s.watchdog_periods = s.hello.watchdog_periods;
  s.tx_seq = 0;
  s.last_rx_seq = f.header.seq;
  s.last_command = 0;
  s.last_heard_ns = now_ns;
  ++s.stats.sessions;
  describe(s, c, now_ns, reply);
}

bool handle_command(RigSession& s, const RigSessionConfig& c, const Frame& f, const UdpPeer& from,
                    std::uint64_t now_ns) {
  const int na = static_cast<int>(c.description.actuators.size());
  if (decode_command(f, na, s.command) != DecodeError::kNone) {
    ++s.stats.refused_payload;
    return false;
  }
  const bool estop = s.command.flags & kCommandEstop;
  const bool owners = s.open && from == s.host && f.header.session == s.session;
  const bool fresh = owners && seq_fresh(f.header.seq, s.last_rx_seq);
  if (!fresh) {
    if (estop) {  // stopping is always safe: from anyone holding the key
      ++s.stats.foreign_estops;
      latch_estop(s);
      return false;
    }
    if (!owners) ++s.stats.refused_session;
    else if (f.header.seq <= s.last_rx_seq) ++s.stats.refused_replay;
    else ++s.stats.refused_window;
    return false;
  }
  s.last_rx_seq = s.last_command = f.header.seq;
  s.last_heard_ns = now_ns;
  s.silent = 0;
  ++s.stats.commands_accepted;
  const std::uint32_t flags = s.command.flags;
  bool finite = true, clamped = false;
  for (int i = 0; i < na; ++i) {
    const double v = s.command.torque[i];
    const Channel& a = c.description.actuators[i];
    if (!std::isfinite(v)) {
      finite = false;
      continue;
    }
    const double t = std::clamp(v, a.min, a.max);
    clamped |= t != v;
    s.torque[i] = t;
  }
  if (clamped) ++s.stats.commands_clamped;
  if (!finite) std::fill(s.torque.begin(), s.torque.end(), 0.0);
  if (flags & kCommandEstop) {
    latch_estop(s);
  } else if (flags & kCommandClear) {
    s.estop = s.watchdog = s.command_fault = false;
    s.armed = false;
  } else if (flags & kCommandArm) {
    s.armed = !(s.estop || s.watchdog || s.command_fault || s.plant_fault);
  } else {
    s.armed = false;
  }
  if (!finite) {
    s.command_fault = true;
    s.armed = false;
  }
  if (flags & kCommandClose) {
    ++s.stats.sessions_closed;
    end_session(s);
  }
  return true;
}

}  // namespace

RigSession new_rig_session(const RigSessionConfig& config, std::uint64_t now_ns) {
  if (sodium_init() < 0) throw std::runtime_error("libsodium: sodium_init failed");
  for (const Channel& a : config.description.actuators) {
    if (!(a.min <= 0.0 && a.max >= 0.0)) {
      throw std::invalid_argument("rig_session.description: actuator " + a.name +
                                  "'s torque limits must hold 0 (min <= 0 <= max)");
    }
  }
  RigSession s;
  s.watchdog_periods = config.description.watchdog_periods;
  s.torque.assign(config.description.actuators.size(), 0.0);
  s.command.torque.reserve(config.description.actuators.size());
  s.tokens_ns = now_ns;
  randombytes_buf(s.cookie_secret.data(), s.cookie_secret.size());
  return s;
}

rigproto::Header rig_next_header(RigSession& s, const RigSessionConfig& config, rigproto::PacketType type,
                                 std::uint64_t now_ns) {
  return {type, config.rig_id, s.session, ++s.tx_seq, now_ns};
}

bool rig_receive(RigSession& s, const RigSessionConfig& c, std::span<const std::uint8_t> datagram,
                 const UdpPeer& from, std::uint64_t now_ns, std::vector<std::uint8_t>& reply) {
  reply.clear();
  const Frame f = decode_frame(c.key, datagram);
  if (f.error != DecodeError::kNone) {
    ++(f.error == DecodeError::kMac ? s.stats.refused_mac : s.stats.refused_short);
    return false;
  }
  if (f.header.type == PacketType::kHello) {
    if (f.header.rig_id != 0 && f.header.rig_id != c.rig_id) {
      ++s.stats.refused_rig_id;
      return false;
    }
    handle_hello(s, c, f, from, now_ns, reply);
    return false;
  }
  if (f.header.rig_id != c.rig_id) {
    ++s.stats.refused_rig_id;
    return false;
  }
  if (f.header.type != PacketType::kCommand) {
    ++s.stats.refused_type;
    return false;
  }
  return handle_command(s, c, f, from, now_ns);
}

void rig_end_period(RigSession& s, const RigSessionConfig& c, bool command_accepted, std::uint64_t now_ns) {
  if (command_accepted) {
    s.silent = 0;
  } else if (s.armed && ++s.silent >= s.watchdog_periods) {
    s.armed = false;
    s.watchdog = true;
    ++s.stats.watchdog_trips;
  }
  const std::uint64_t idle =
      std::max<std::uint64_t>(kSessionIdleNs, static_cast<std::uint64_t>(s.watchdog_periods) * c.description.period_ns);
  if (s.open && now_ns > s.last_heard_ns && now_ns - s.last_heard_ns > idle) {
    ++s.stats.sessions_lapsed;
    end_session(s);
  }
}

}  // namespace flexlab
