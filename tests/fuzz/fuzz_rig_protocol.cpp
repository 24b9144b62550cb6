// libFuzzer target for the rig protocol, version 2 (hardware/rig_protocol.h) and the
// rig's side of it (hardware/rig_session.h), under a fixed key (kFuzzKey below: byte i
// is 7·i + 3). Built with clang, -fsanitize=fuzzer,address,undefined, from
// tests/fuzz/fuzz_rig_protocol.cpp hardware/rig_protocol.cpp hardware/rig_key.cpp
// hardware/rig_session.cpp and libsodium (-lsodium); see docs/rig-protocol.md.
//
// Each input, three ways:
//  1. As one datagram: decode_frame under kFuzzKey, then every payload decoder on the
//     frame (each must refuse a frame of another type); what decodes is encoded again
//     and must decode to the same values.
//  2. As datagrams to a rig (a RigSession with a session already opened by a scripted
//     host): the input is cut before each "FLXR" (so seeds are packets and the fuzzer
//     may chain them), and each piece is fixed up by its header's reserved flags byte
//     (offset 7) — bit 0: write the open session's id into it; bit 1: its seq becomes
//     the owner's last + 1; bit 2: it comes from the owner's address (else another);
//     bit 3: no MAC fix-up (else the last 16 bytes become the MAC under kFuzzKey, so
//     the decoders behind the MAC are reached) — and fed to rig_receive, its
//     t_send_ns's low byte advancing the clock [ms] and calling rig_end_period.
//     Invariants: nothing that fails the MAC is answered; no reply is larger than its
//     datagram unless it is the DESCRIPTION to the session's proven owner; every reply
//     verifies under the key; the torque is within the described limits; armed means
//     nothing latched.
//  3. As a key file's text: parse_rig_key throws std::invalid_argument or gives a key
//     whose hex parses back to it.
// A broken invariant aborts (libFuzzer keeps the input).
//
// The seed corpus tests/fuzz/corpus_rig_protocol/ is written by this target itself:
//   FUZZ_RIG_WRITE_CORPUS=tests/fuzz/corpus_rig_protocol /tmp/fuzz_rig -runs=0
// (one valid packet of each type under kFuzzKey, with fix-up flags, and a chain).
#include <arpa/inet.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "hardware/rig_key.h"
#include "hardware/rig_protocol.h"
#include "hardware/rig_session.h"

namespace {

using namespace flexlab;
using namespace flexlab::rigproto;

RigKey fuzz_key() {
  RigKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(7 * i + 3);
  return k;
}
const RigKey kFuzzKey = fuzz_key();

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "fuzz_rig_protocol: invariant broken: %s\n", what);
  std::abort();
}
void check(bool ok, const char* what) {
  if (!ok) broken(what);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!same_bits(a[i], b[i])) return false;
  }
  return true;
}

RigSessionConfig rig_config() {
  RigSessionConfig c;
  c.key = kFuzzKey;
  c.rig_id = 1;
  c.description = {Mechanism::kLShape, 1'000'000, 20,
                   {{"q", "rad", 0.5, 2.6}, {"u25", "m", -INFINITY, INFINITY}},
                   {{"tau", "N.m", -20.0, 20.0}}};
  return c;
}

UdpPeer peer(std::uint32_t ip, std::uint16_t port) {
  UdpPeer p;
  p.addr.sin_family = AF_INET;
  p.addr.sin_addr.s_addr = htonl(ip);
  p.addr.sin_port = htons(port);
  return p;
}
const UdpPeer kOwner = peer(0x0A000001, 40000);
const UdpPeer kOther = peer(0x0A000002, 40001);

// 1. One datagram through the decoders.
void decoders(std::span<const std::uint8_t> d) {
  const Frame f = decode_frame(kFuzzKey, d);
  if (f.error != DecodeError::kNone) return;
  check(f.payload.size() + kHeaderBytes + kMacBytes == d.size(), "payload inside the datagram");
  std::vector<std::uint8_t> again;
  Hello h;
  if (decode_hello(f, h) == DecodeError::kNone) {
    check(f.header.type == PacketType::kHello, "hello of its type");
    check(h.watchdog_periods > 0 && h.period_ns > 0, "hello's zeros refused");
    encode_hello(kFuzzKey, f.header, h, again);
    Hello b;
    check(decode_hello(decode_frame(kFuzzKey, again), b) == DecodeError::kNone, "hello re-decodes");
    check(b.period_ns == h.period_ns && b.watchdog_periods == h.watchdog_periods && b.cookie == h.cookie,
          "hello round trip");
  }
  Challenge c;
  if (decode_challenge(f, c) == DecodeError::kNone) {
    check(f.header.type == PacketType::kChallenge, "challenge of its type");
    encode_challenge(kFuzzKey, f.header, c, again);
    check(again.size() <= kHelloBytes, "a challenge never outgrows a hello");
    Challenge b;
    check(decode_challenge(decode_frame(kFuzzKey, again), b) == DecodeError::kNone && b.cookie == c.cookie &&
              b.refusal == c.refusal,
          "challenge round trip");
  }
  Description desc;
  if (decode_description(f, desc) == DecodeError::kNone) {
    check(f.header.type == PacketType::kDescription, "description of its type");
    check(desc.sensors.size() <= kMaxChannels && desc.actuators.size() <= kMaxChannels, "channel counts");
    encode_description(kFuzzKey, f.header, desc, again);
    Description b;
    check(decode_description(decode_frame(kFuzzKey, again), b) == DecodeError::kNone, "description re-decodes");
    check(b.sensors.size() == desc.sensors.size() && b.actuators.size() == desc.actuators.size() &&
              b.period_ns == desc.period_ns && b.watchdog_periods == desc.watchdog_periods,
          "description round trip");
    for (std::size_t i = 0; i < b.sensors.size(); ++i) {
      check(b.sensors[i].name == desc.sensors[i].name && b.sensors[i].unit == desc.sensors[i].unit &&
                same_bits(b.sensors[i].min, desc.sensors[i].min) && same_bits(b.sensors[i].max, desc.sensors[i].max),
            "channel round trip");
    }
  }
  // Counts as a description might give them: from the payload's size.
  const int ns = f.payload.empty() ? 0 : f.payload[0] % (kMaxChannels + 1);
  const int na = f.payload.size() < 2 ? 1 : f.payload[1] % (kMaxChannels + 1);
  for (int sensors : {2, ns}) {
    for (int actuators : {1, na}) {
      Sensor s;
      if (decode_sensor(f, sensors, actuators, s) == DecodeError::kNone) {
        check(f.header.type == PacketType::kSensor, "sensor of its type");
        check(s.values.size() == static_cast<std::size_t>(sensors) &&
                  s.applied.size() == static_cast<std::size_t>(actuators),
              "sensor sizes");
        encode_sensor(kFuzzKey, f.header, s, again);
        Sensor b;
        check(decode_sensor(decode_frame(kFuzzKey, again), sensors, actuators, b) == DecodeError::kNone &&
                  b.status == s.status && b.command_seq == s.command_seq && same_bits(b.values, s.values) &&
                  same_bits(b.applied, s.applied),
              "sensor round trip");
      }
    }
  }
  for (int actuators : {1, na}) {
    Command cmd;
    if (decode_command(f, actuators, cmd) == DecodeError::kNone) {
      check(f.header.type == PacketType::kCommand, "command of its type");
      check(cmd.torque.size() == static_cast<std::size_t>(actuators), "command size");
      encode_command(kFuzzKey, f.header, cmd, again);
      Command b;
      check(decode_command(decode_frame(kFuzzKey, again), actuators, b) == DecodeError::kNone &&
                b.flags == cmd.flags && same_bits(b.torque, cmd.torque),
            "command round trip");
    }
  }
}

void put_le(std::vector<std::uint8_t>& d, std::size_t at, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes && at + i < d.size(); ++i) d[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// A rig whose session a scripted host at kOwner has opened (HELLO, CHALLENGE, HELLO
// with the cookie, DESCRIPTION).
struct OpenRig {
  RigSessionConfig config = rig_config();
  std::uint64_t now = 50'000'000'000;
  RigSession s = new_rig_session(config, now);
  std::vector<std::uint8_t> reply, tx;

  OpenRig() {
    encode_hello(kFuzzKey, {PacketType::kHello, 0, 0x1234, 1, 0}, {1'000'000, 20, {}}, tx);
    rig_receive(s, config, tx, kOwner, now, reply);
    Challenge c;
    check(decode_challenge(decode_frame(kFuzzKey, reply), c) == DecodeError::kNone, "scripted challenge");
    encode_hello(kFuzzKey, {PacketType::kHello, 0, 0x1234, 2, 0}, {1'000'000, 20, c.cookie}, tx);
    rig_receive(s, config, tx, kOwner, now, reply);
    check(s.open, "scripted session opens");
  }
};

// 2. The pieces of the input as datagrams to a rig.
void rig_side(std::span<const std::uint8_t> data) {
  OpenRig rig;
  RigSession& s = rig.s;
  std::size_t start = 0;
  while (start < data.size()) {
    std::size_t end = start + 4;
    while (end + 4 <= data.size() && std::memcmp(data.data() + end, "FLXR", 4) != 0) ++end;
    if (end + 4 > data.size()) end = data.size();
    std::vector<std::uint8_t> d(data.begin() + static_cast<std::ptrdiff_t>(start),
                                data.begin() + static_cast<std::ptrdiff_t>(end));
    start = end;
    const std::uint8_t fix = d.size() > 7 ? d[7] : 0;
    if ((fix & 1) && s.open) put_le(d, 12, s.session, 8);
    if (fix & 2) put_le(d, 20, s.last_rx_seq + 1, 4);
    if (!(fix & 8) && d.size() >= kMacBytes) {
      const Mac mac = packet_mac(kFuzzKey, {d.data(), d.size() - kMacBytes});
      std::memcpy(d.data() + d.size() - kMacBytes, mac.data(), kMacBytes);
    }
    const UdpPeer& from = (fix & 4) ? kOwner : kOther;
    const bool authentic = decode_frame(kFuzzKey, d).error == DecodeError::kNone;
    const bool owner_before = s.open && from == s.host;
    const long sessions_before = s.stats.sessions;
    rig_receive(s, rig.config, d, from, rig.now, rig.reply);
    if (!authentic) check(rig.reply.empty(), "an unauthenticated datagram is answered");
    if (!rig.reply.empty()) {
      const Frame r = decode_frame(kFuzzKey, rig.reply);
      check(r.error == DecodeError::kNone, "a reply fails its own MAC");
      check(r.header.type == PacketType::kChallenge || r.header.type == PacketType::kDescription,
            "a reply is a challenge or a description");
      if (rig.reply.size() > d.size()) {
        check(r.header.type == PacketType::kDescription && s.open && from == s.host &&
                  (owner_before || s.stats.sessions == sessions_before + 1),
              "a reply larger than its datagram to an unproven sender");
      }
    }
    for (std::size_t i = 0; i < s.torque.size(); ++i) {
      const Channel& a = rig.config.description.actuators[i];
      check(s.torque[i] >= a.min && s.torque[i] <= a.max, "torque within the described limits");
    }
    check(!s.armed || !(s.estop || s.watchdog || s.command_fault || s.plant_fault), "armed with a latch");
    check(s.watchdog_periods >= 1 && s.watchdog_periods <= kMaxWatchdogPeriods, "watchdog periods in range");
    const std::uint64_t step_ms = d.size() > 24 ? d[24] : 1;
    for (std::uint64_t k = 0; k < step_ms; ++k) {
      rig.now += 1'000'000;
      rig_end_period(s, rig.config, false, rig.now);
    }
    check(!s.armed || !s.watchdog, "armed with the watchdog tripped");
  }
}

// 3. The input as a key file's text.
void key_text(std::span<const std::uint8_t> data) {
  const std::string text(reinterpret_cast<const char*>(data.data()), data.size());
  try {
    const RigKey k = parse_rig_key(text, "fuzz");
    check(!is_insecure(k), "the all-zero key accepted");
    check(parse_rig_key(rig_key_hex(k), "fuzz") == k, "key hex round trip");
  } catch (const std::invalid_argument& e) {
    check(std::string(e.what()).rfind("--key-file: fuzz: ", 0) == 0, "key refusal names --key-file");
  }
}

// The seeds: one valid packet of each type, fix-up flags set so they act in the session.
void write_corpus(const std::string& dir) {
  auto put = [&](const std::string& name, std::vector<std::uint8_t> d, std::uint8_t fix) {
    d[7] = fix;
    const Mac mac = packet_mac(kFuzzKey, {d.data(), d.size() - kMacBytes});
    std::memcpy(d.data() + d.size() - kMacBytes, mac.data(), kMacBytes);
    std::ofstream(dir + "/" + name, std::ios::binary).write(reinterpret_cast<const char*>(d.data()),
                                                            static_cast<std::streamsize>(d.size()));
    return d;
  };
  std::vector<std::uint8_t> p;
  const Header session{PacketType::kCommand, 1, 0, 3, 1'000'000};
  encode_hello(kFuzzKey, {PacketType::kHello, 0, 0x5678, 1, 0}, {1'000'000, 20, {}}, p);
  put("hello", p, 4);
  encode_hello(kFuzzKey, {PacketType::kHello, 0, 0x1234, 9, 0}, {1'000'000, 65535, {}}, p);
  put("hello_watchdog_65535", p, 2 | 4);
  encode_challenge(kFuzzKey, {PacketType::kChallenge, 1, 0x1234, 0, 0}, {{1, 2, 3}, Refusal::kBusy}, p);
  put("challenge_busy", p, 0);
  encode_description(kFuzzKey, {PacketType::kDescription, 1, 0x1234, 1, 0}, rig_config().description, p);
  put("description", p, 0);
  encode_sensor(kFuzzKey, {PacketType::kSensor, 1, 0x1234, 2, 0}, {5, 1, kStatusArmed, {1.5, 1e-4}, {3.0}}, p);
  put("sensor", p, 0);
  const std::vector<std::pair<std::string, Command>> commands{
      {"command_arm", {kCommandArm, {5.0}}},         {"command_arm_1e308", {kCommandArm, {1e308}}},
      {"command_arm_nan", {kCommandArm, {NAN}}},     {"command_estop", {kCommandEstop, {0.0}}},
      {"command_clear", {kCommandClear, {0.0}}},     {"command_close", {kCommandClose, {0.0}}}};
  std::vector<std::uint8_t> chain;
  for (const auto& [name, c] : commands) {
    encode_command(kFuzzKey, session, c, p);
    const auto d = put(name, p, 1 | 2 | 4);
    chain.insert(chain.end(), d.begin(), d.end());
  }
  encode_command(kFuzzKey, {PacketType::kCommand, 1, 0, 0xffffffffu, 0}, {kCommandArm, {1.0}}, p);
  put("command_seq_ffffffff", p, 1 | 4);
  encode_command(kFuzzKey, session, {kCommandEstop, {0.0}}, p);
  put("command_estop_foreign", p, 0);
  std::ofstream(dir + "/chain", std::ios::binary).write(reinterpret_cast<const char*>(chain.data()),
                                                        static_cast<std::streamsize>(chain.size()));
  std::ofstream(dir + "/key_text", std::ios::binary) << rig_key_hex(kFuzzKey) << "\n";
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* dir = std::getenv("FUZZ_RIG_WRITE_CORPUS")) {
    write_corpus(dir);
    std::fprintf(stderr, "fuzz_rig_protocol: seeds written to %s\n", dir);
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> in(data, size);
  decoders(in);
  if (size >= kMacBytes) {  // with the MAC made right: the decoders behind it
    std::vector<std::uint8_t> fixed(in.begin(), in.end());
    const Mac mac = packet_mac(kFuzzKey, {fixed.data(), fixed.size() - kMacBytes});
    std::memcpy(fixed.data() + fixed.size() - kMacBytes, mac.data(), kMacBytes);
    decoders(fixed);
  }
  rig_side(in);
  if (size <= 256) key_text(in);
  return 0;
}
