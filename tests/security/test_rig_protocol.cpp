// Hardening item 8: the attacks on the rig protocol, each against
// flexlab-rig's emulator on loopback, from a second socket (the attacker) beside a
// host that holds the session: a forged HELLO taking the session over, a forged ARM
// of 1e308 N·m, seq 0xffffffff locking the host out, one HELLO reflected as a sensor
// stream, a HELLO flood, a watchdog of 65 535 periods. Each is tried without the key
// (a forger: MACs under another key), with a captured packet replayed (a valid MAC),
// and where it matters with the key (another key holder). Against version 1 every one
// of these tests failed (commit f7ed7a6: a forged HELLO took the session and the
// host's E-STOP was refused, a forged ARM was applied at 20 N·m, 0xffffffff locked the
// host out, one 44-byte HELLO drew 502 datagrams and 232 548 bytes in 0.5 s, 500 HELLOs
// drew 614 replies, a watchdog of 65 535 periods was taken).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <thread>

#include "hardware/emulator/rig_emulator.h"
#include "hardware/udp_socket.h"
#include "model/json_fields.h"

namespace flexlab {
namespace test_rig_protocol {

using namespace rigproto;
using nlohmann::json;

RigKey key_of(std::uint8_t salt) {
  RigKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(0x91 + 5 * i + salt);
  return k;
}
const RigKey kKey = key_of(0);      // the lab's
const RigKey kForged = key_of(1);   // a forger's guess

json experiment() {
  json c = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_lshape.json");
  c["sensors"] = json::array({{{"state", "q"}}, {{"state", "u25"}}});
  c["controller"] = {{"type", "open_loop"}, {"torque", "equilibrium"}};
  return c;
}

RigEmulatorConfig config() {
  RigEmulatorConfig rc;
  rc.experiment = experiment();
  rc.config_dir = FLEXLAB_CONFIG_DIR;
  rc.key = kKey;
  return rc;
}

template <class Pred>
bool wait_for(Pred pred, double timeout = 2.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return pred();
}

// One UDP endpoint speaking the protocol under `key`: the real host, or the attacker.
struct Peer {
  UdpSocket socket{"127.0.0.1", 0};
  UdpPeer rig;
  RigKey key;
  std::uint32_t nonce;
  std::uint64_t session;
  std::uint32_t seq = 0;
  Cookie cookie{};
  std::vector<std::uint8_t> tx, rx = std::vector<std::uint8_t>(kMaxDescriptionBytes + 1);
  long bytes_sent = 0;

  Peer(std::uint16_t port, std::uint32_t n, const RigKey& k = kKey)
      : rig(UdpSocket::resolve("127.0.0.1", port)), key(k), nonce(n), session(n) {}

  void send(const std::vector<std::uint8_t>& p) {
    socket.send_to(rig, p);
    bytes_sent += static_cast<long>(p.size());
  }
  const std::vector<std::uint8_t>& hello(std::uint16_t watchdog_periods) {
    encode_hello(key, {PacketType::kHello, 1, nonce, ++seq, monotonic_ns()}, {1'000'000, watchdog_periods, cookie},
                 tx);
    send(tx);
    return tx;
  }
  void command(std::uint32_t flags, double torque, std::optional<std::uint32_t> s = {}) {
    encode_command(key, {PacketType::kCommand, 1, session, s ? *s : ++seq, monotonic_ns()}, {flags, {torque}}, tx);
    send(tx);
  }
  // Everything that arrives within `seconds`: {datagrams, bytes}; the last frame in *last.
  std::pair<long, long> collect(double seconds, Frame* last = nullptr) {
    long n = 0, bytes = 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      const std::size_t got = socket.receive(rx, 0.005);
      if (got > 0) {
        ++n;
        bytes += static_cast<long>(got);
        if (last) *last = decode_frame(key, {rx.data(), got});
      }
    }
    return {n, bytes};
  }
  // The handshake: HELLO, its CHALLENGE's cookie, HELLO again, the DESCRIPTION.
  bool connect(std::uint16_t watchdog_periods = 500) {
    for (int attempt = 0; attempt < 10; ++attempt) {
      cookie = {};
      hello(watchdog_periods);
      Frame f;
      collect(0.03, &f);
      Challenge c;
      if (decode_challenge(f, c) != DecodeError::kNone) continue;
      if (c.refusal != Refusal::kNone) return false;
      cookie = c.cookie;
      hello(watchdog_periods);
      for (int i = 0; i < 20; ++i) {
        const std::size_t got = socket.receive(rx, 0.01);
        const Frame d = decode_frame(key, {rx.data(), got});
        if (got > 0 && d.error == DecodeError::kNone && d.header.type == PacketType::kDescription) {
          session = d.header.session;
          return true;
        }
      }
    }
    return false;
  }
  // Connects and holds the rig armed at torque tau.
  bool connect_and_arm(double tau, RigEmulator& emu) {
    if (!connect()) return false;
    for (int i = 0; i < 200 && !emu.stats().armed; ++i) {
      command(kCommandArm, tau);
      collect(0.002);
    }
    return emu.stats().armed;
  }
  // Holds it for n periods, answering; returns the commands the rig accepted meanwhile.
  long hold(double tau, int n, RigEmulator& emu) {
    const long before = emu.stats().commands_accepted;
    for (int i = 0; i < n; ++i) {
      command(kCommandArm, tau);
      collect(0.002);
    }
    return emu.stats().commands_accepted - before;
  }
};

// "A forged HELLO from any sender takes over the session, disarms the real host and
// sets the watchdog to 65 535 periods; the real host's packets, its E-STOP included,
// are refused as wrong session."
TEST(RigSecurity, AForgedHelloFromAnotherSenderDoesNotTakeOver) {
  RigEmulator emu(config());
  emu.start();
  Peer host(emu.port(), 0x1111);
  ASSERT_TRUE(host.connect_and_arm(1.0, emu));
  const std::vector<std::uint8_t> captured = host.hello(500);  // (a retry: the rig answers the host)
  host.collect(0.02);

  Peer forger(emu.port(), 0x2222, kForged), replayer(emu.port(), 0x3333), holder(emu.port(), 0x4444);
  forger.hello(65535);                    // no key: no answer at all
  replayer.send(captured);                // the host's own HELLO, from elsewhere
  holder.hello(65535);                    // another key holder
  const auto [forger_n, forger_bytes] = forger.collect(0.05);
  Frame f;
  const auto [replay_n, replay_bytes] = replayer.collect(0.05, &f);
  Challenge c;
  ASSERT_EQ(decode_challenge(f, c), DecodeError::kNone);
  EXPECT_EQ(c.refusal, Refusal::kBusy);
  Frame g;
  holder.collect(0.05, &g);
  ASSERT_EQ(decode_challenge(g, c), DecodeError::kNone);
  EXPECT_EQ(c.refusal, Refusal::kBusy);
  EXPECT_EQ(forger_n, 0);
  EXPECT_LE(replay_bytes, replayer.bytes_sent);

  EXPECT_GE(host.hold(1.0, 20, emu), 15) << "the host lost its session";
  const RigEmulatorStats s = emu.stats();
  EXPECT_TRUE(s.armed) << "the forged HELLO disarmed the host";
  EXPECT_EQ(s.sessions, 1) << "the forged HELLO opened a session";
  EXPECT_EQ(s.refused_mac, 1);
  EXPECT_EQ(s.refused_busy, 2);
  EXPECT_EQ(emu.description().watchdog_periods, 500);
  host.command(kCommandEstop, 0.0);
  ASSERT_TRUE(wait_for([&] { return emu.stats().estops == 1; })) << "the host's E-STOP was refused";
  EXPECT_FALSE(emu.stats().armed);
}

// Another key holder may stop the rig (an E-STOP is always obeyed), and nothing else.
TEST(RigSecurity, AnyKeyHolderMayEstopButNotCommand) {
  RigEmulator emu(config());
  emu.start();
  Peer host(emu.port(), 0x1111), holder(emu.port(), 0x5555);
  ASSERT_TRUE(host.connect_and_arm(1.0, emu));
  holder.session = host.session;  // seen on the wire
  holder.seq = 1000;
  holder.command(kCommandArm, 20.0);
  holder.command(kCommandClear, 0.0);
  EXPECT_GE(host.hold(1.0, 10, emu), 8);
  EXPECT_TRUE(emu.stats().armed);
  EXPECT_EQ(emu.stats().refused_session, 2);
  holder.session = 0;  // no session at all
  holder.command(kCommandEstop, 0.0);
  ASSERT_TRUE(wait_for([&] { return emu.stats().estops == 1; }));
  EXPECT_FALSE(emu.stats().armed);
  EXPECT_EQ(emu.stats().foreign_estops, 1);
}

// "A forged ARM with 1e308 N·m is accepted (the emulated arm ran to 520°)."
TEST(RigSecurity, AForgedArmIsNotAppliedAndTheHostsOwnIsClamped) {
  RigEmulator emu(config());
  emu.start();
  Peer host(emu.port(), 0x1111);
  ASSERT_TRUE(host.connect());
  Peer forger(emu.port(), 0x1111, kForged);
  forger.session = host.session;  // it saw the session on the wire
  forger.seq = host.seq + 1;
  const long accepted = emu.stats().commands_accepted;
  for (int i = 0; i < 20; ++i) {
    forger.command(kCommandArm, 1e308);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const auto [n, bytes] = forger.collect(0.1);
  EXPECT_EQ(n, 0) << "the rig answered the forger";
  RigEmulatorStats s = emu.stats();
  EXPECT_FALSE(s.armed);
  EXPECT_EQ(s.commands_accepted, accepted);
  EXPECT_EQ(s.refused_mac, 20);
  EXPECT_EQ(s.last_torque[0], 0.0);
  // The host itself, with the key, asking for 1e308: the rig clamps it to its 20 N·m.
  for (int i = 0; i < 200 && emu.stats().last_torque[0] == 0.0; ++i) {
    host.command(kCommandArm, 1e308);
    host.collect(0.002);
  }
  s = emu.stats();
  EXPECT_TRUE(s.armed);
  EXPECT_EQ(s.last_torque[0], 20.0);
  EXPECT_GE(s.commands_clamped, 1);
  EXPECT_EQ(s.commands_clamped, s.commands_accepted);
}

// "seq = 0xffffffff locks out every later command."
TEST(RigSecurity, Seq0xffffffffDoesNotLockTheHostOut) {
  RigEmulator emu(config());
  emu.start();
  Peer host(emu.port(), 0x1111);
  ASSERT_TRUE(host.connect_and_arm(1.0, emu));
  Peer forger(emu.port(), 0x1111, kForged);
  forger.session = host.session;
  forger.command(kCommandArm, 0.0, 0xffffffffu);  // forged: refused by its MAC
  const std::uint32_t next = host.seq;
  host.command(kCommandArm, 0.0, 0xffffffffu);  // the host's own (a bug): jumps the window
  host.seq = next;
  EXPECT_GE(host.hold(1.0, 20, emu), 15) << "the host is locked out";
  EXPECT_TRUE(emu.stats().armed);
  EXPECT_EQ(emu.stats().refused_mac, 1);
  EXPECT_EQ(emu.stats().refused_window, 1);
}

// "One 44-byte HELLO makes it send 2 001 packets (920 kB) to the HELLO's source, and
// HELLOs draw 2 088-byte DESCRIPTIONs (47× amplification)." A HELLO with a valid MAC
// (one captured and replayed from a victim's address) draws one CHALLENGE, smaller
// than itself; the HELLO that opens the session had to prove its address first.
TEST(RigSecurity, OneHelloDrawsNoMoreBytesThanItHad) {
  RigEmulatorConfig rc = config();
  rc.experiment.erase("sensors");  // every state: the largest DESCRIPTION
  RigEmulator emu(rc);
  emu.start();
  Peer victim(emu.port(), 0x3333);
  victim.hello(20);
  const auto [n, bytes] = victim.collect(0.5);
  std::printf("one HELLO of %ld bytes drew %ld datagram(s), %ld bytes in 0.5 s\n", victim.bytes_sent, n, bytes);
  EXPECT_EQ(n, 1);
  EXPECT_LE(bytes, victim.bytes_sent);
  // A proven HELLO, captured and replayed from another address: a CHALLENGE again.
  Peer host(emu.port(), 0x4444);
  ASSERT_TRUE(host.connect(20));
  const std::vector<std::uint8_t> proof = host.tx;  // the HELLO with its cookie
  host.command(kCommandClose, 0.0);                   // the rig is free again
  ASSERT_TRUE(wait_for([&] { return !emu.stats().session_open; }));
  Peer other(emu.port(), 0);
  other.send(proof);
  const auto [n2, bytes2] = other.collect(0.3);
  std::printf("a captured proven HELLO of %zu bytes, replayed, drew %ld datagram(s), %ld bytes\n", proof.size(), n2,
              bytes2);
  EXPECT_LE(bytes2, other.bytes_sent);
  // …and from the host's own address (a spoofed source): the cookie is spent.
  while (host.socket.receive(host.rx, 0.0) > 0) {
  }  // the session's last sensor packets
  const long sent = host.bytes_sent;
  host.send(proof);
  const auto [n3, bytes3] = host.collect(0.3);
  EXPECT_EQ(n3, 1);
  EXPECT_LE(bytes3, host.bytes_sent - sent);
  EXPECT_EQ(emu.stats().sessions, 1);
  EXPECT_GE(emu.stats().refused_cookie, 2);
  // A HELLO that fails the MAC draws nothing.
  Peer forger(emu.port(), 0x5555, kForged);
  forger.hello(20);
  EXPECT_EQ(forger.collect(0.2).second, 0);
}

// HELLOs are rate-limited (kHelloBurst at once, kHelloRate per second); the host
// holding the session keeps control through the flood.
TEST(RigSecurity, AHelloFloodIsRateLimited) {
  RigEmulator emu(config());
  emu.start();
  Peer host(emu.port(), 0x1111);
  ASSERT_TRUE(host.connect_and_arm(1.0, emu));
  host.hold(1.0, static_cast<int>(500 * kHelloBurst / kHelloRate), emu);  // the bucket refills (2 ms a period)
  Peer flood(emu.port(), 0x4444);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 500; ++i) {
    flood.nonce = 0x4444 + i;
    flood.cookie = {};
    flood.hello(20);
  }
  const double sending = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto [n, bytes] = flood.collect(0.3);
  std::printf("500 HELLOs (%ld bytes, sent in %.1f ms) drew %ld datagrams, %ld bytes\n", flood.bytes_sent,
              sending * 1e3, n, bytes);
  EXPECT_LE(n, static_cast<long>(kHelloBurst + kHelloRate * (sending + 0.01)) + 1);
  EXPECT_GE(n, 1);
  EXPECT_LE(bytes, n * static_cast<long>(kChallengeBytes));  // each a busy CHALLENGE
  // Every answer was a busy CHALLENGE; the rest the bucket refused (those the kernel's
  // receive buffer dropped before the rig read them are neither).
  const RigEmulatorStats s = emu.stats();
  EXPECT_EQ(s.refused_busy, n);
  EXPECT_GE(s.refused_rate, 100);
  EXPECT_LE(s.refused_rate + s.refused_busy, 500);
  std::printf("the rig read %ld of them: %ld answered, %ld refused by the bucket\n", s.refused_rate + s.refused_busy,
              s.refused_busy, s.refused_rate);
  EXPECT_GE(host.hold(1.0, 20, emu), 15);
  EXPECT_TRUE(emu.stats().armed);
}

// "... sets the watchdog to 65 535 periods": refused above kMaxWatchdogPeriods.
TEST(RigSecurity, AWatchdogOf65535PeriodsIsRefused) {
  RigEmulator emu(config());
  emu.start();
  Peer host(emu.port(), 0x5555);
  host.hello(65535);
  Frame f;
  host.collect(0.1, &f);
  Challenge c;
  ASSERT_EQ(decode_challenge(f, c), DecodeError::kNone);
  EXPECT_EQ(c.refusal, Refusal::kWatchdog);
  EXPECT_EQ(emu.stats().sessions, 0);
  EXPECT_EQ(emu.stats().refused_watchdog, 1);
  EXPECT_EQ(emu.description().watchdog_periods, 20);
  EXPECT_FALSE(host.connect(kMaxWatchdogPeriods + 1));
  EXPECT_TRUE(host.connect(kMaxWatchdogPeriods));
}

}  // namespace test_rig_protocol
}  // namespace flexlab
