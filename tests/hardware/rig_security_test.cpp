// The attacks of the hardening issue's item 8 on the rig protocol, each against
// flexlab-rig's emulator on loopback, from a second socket (the attacker) beside a
// host that holds the session: a forged HELLO taking the session over, a forged ARM
// of 1e308 N·m, seq 0xffffffff locking the host out, one HELLO reflected as a sensor
// stream, a HELLO flood, a watchdog of 65 535 periods. Each test asserts what the
// protocol must guarantee; against version 1 every one of them failed.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <thread>

#include "hardware/rig_emulator.h"
#include "hardware/udp_socket.h"
#include "model/json_fields.h"

namespace flexlab {
namespace {

using namespace rigproto;
using nlohmann::json;

json experiment() {
  json c = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_lshape.json");
  c["sensors"] = json::array({{{"state", "q"}}, {{"state", "u25"}}});
  c["controller"] = {{"type", "open_loop"}, {"torque", "equilibrium"}};
  return c;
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

// One UDP endpoint speaking the protocol: the real host, or the attacker.
struct Peer {
  UdpSocket socket{"127.0.0.1", 0};
  UdpPeer rig;
  std::uint32_t session = 0;
  std::uint32_t seq = 0;
  std::vector<std::uint8_t> tx, rx = std::vector<std::uint8_t>(kMaxDescriptionBytes + 1);
  long bytes_sent = 0;

  explicit Peer(std::uint16_t port, std::uint32_t nonce) : rig(UdpSocket::resolve("127.0.0.1", port)), session(nonce) {}

  void send(const std::vector<std::uint8_t>& p) {
    socket.send_to(rig, p);
    bytes_sent += static_cast<long>(p.size());
  }
  void hello(std::uint16_t watchdog_periods) {
    encode_hello({PacketType::kHello, 1, session, ++seq, monotonic_ns()}, {1'000'000, watchdog_periods}, tx);
    send(tx);
  }
  void command(std::uint32_t flags, double torque, std::optional<std::uint32_t> s = {}) {
    encode_command({PacketType::kCommand, 1, session, s ? *s : ++seq, monotonic_ns()}, {flags, {torque}}, tx);
    send(tx);
  }
  // Everything that arrives within `seconds`: {datagrams, bytes}.
  std::pair<long, long> collect(double seconds) {
    long n = 0, bytes = 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      const std::size_t got = socket.receive(rx, 0.01);
      if (got > 0) {
        ++n;
        bytes += static_cast<long>(got);
      }
    }
    return {n, bytes};
  }
  // Connects and holds the rig armed at torque tau for a few periods.
  bool connect_and_arm(double tau, RigEmulator& emu) {
    for (int i = 0; i < 10 && emu.stats().sessions == 0; ++i) {
      hello(500);
      collect(0.05);
    }
    for (int i = 0; i < 200 && !emu.stats().armed; ++i) {
      command(kCommandArm, tau);
      collect(0.002);
    }
    return emu.stats().armed;
  }
};

RigEmulatorConfig config() {
  RigEmulatorConfig rc;
  rc.experiment = experiment();
  rc.config_dir = FLEXLAB_CONFIG_DIR;
  return rc;
}

// "A forged HELLO from any sender takes over the session, disarms the real host and
// sets the watchdog to 65 535 periods; the real host's packets, its E-STOP included,
// are refused as wrong session."
TEST(RigSecurity, AForgedHelloFromAnotherSenderDoesNotTakeOver) {
  RigEmulator emu(config());
  emu.start();
  Peer host(emu.port(), 0x1111), attacker(emu.port(), 0x2222);
  ASSERT_TRUE(host.connect_and_arm(1.0, emu));
  attacker.hello(65535);
  attacker.collect(0.05);
  for (int i = 0; i < 20; ++i) {
    host.command(kCommandArm, 1.0);
    host.collect(0.002);
  }
  const RigEmulatorStats s = emu.stats();
  EXPECT_TRUE(s.armed) << "the forged HELLO disarmed the host";
  EXPECT_EQ(s.sessions, 1) << "the forged HELLO opened a session";
  EXPECT_EQ(emu.description().watchdog_periods, 500);
  host.command(kCommandEstop, 0.0);
  ASSERT_TRUE(wait_for([&] { return emu.stats().estops == 1; })) << "the host's E-STOP was refused";
  EXPECT_FALSE(emu.stats().armed);
}

// "A forged ARM with 1e308 N·m is accepted (the emulated arm ran to 520°)."
TEST(RigSecurity, AForgedArmIsNotApplied) {
  RigEmulator emu(config());
  emu.start();
  Peer host(emu.port(), 0x1111), attacker(emu.port(), 0x1111);  // it saw the session on the wire
  for (int i = 0; i < 10 && emu.stats().sessions == 0; ++i) {
    host.hello(500);
    host.collect(0.05);
  }
  ASSERT_EQ(emu.stats().sessions, 1);
  const long accepted = emu.stats().commands_accepted;
  attacker.seq = 1000;
  for (int i = 0; i < 20; ++i) {
    attacker.command(kCommandArm, 1e308);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const auto [n, bytes] = attacker.collect(0.1);
  EXPECT_EQ(n, 0) << "the rig answered the forger";
  const RigEmulatorStats s = emu.stats();
  EXPECT_FALSE(s.armed);
  EXPECT_EQ(s.commands_accepted, accepted);
  EXPECT_EQ(s.last_torque[0], 0.0);
}

// "seq = 0xffffffff locks out every later command."
TEST(RigSecurity, Seq0xffffffffDoesNotLockTheHostOut) {
  RigEmulator emu(config());
  emu.start();
  Peer host(emu.port(), 0x1111), attacker(emu.port(), 0x1111);
  ASSERT_TRUE(host.connect_and_arm(1.0, emu));
  attacker.command(kCommandArm, 0.0, 0xffffffffu);
  attacker.collect(0.02);
  const long accepted = emu.stats().commands_accepted;
  for (int i = 0; i < 20; ++i) {
    host.command(kCommandArm, 1.0);
    host.collect(0.002);
  }
  EXPECT_GE(emu.stats().commands_accepted, accepted + 15) << "the host is locked out";
  EXPECT_TRUE(emu.stats().armed);
}

// "One 44-byte HELLO makes it send 2 001 packets (920 kB) to the HELLO's source, and
// HELLOs draw 2 088-byte DESCRIPTIONs (47× amplification)."
TEST(RigSecurity, OneHelloDrawsNoMoreBytesThanItHad) {
  RigEmulatorConfig rc = config();
  rc.experiment.erase("sensors");  // every state: the largest DESCRIPTION
  RigEmulator emu(rc);
  emu.start();
  Peer victim(emu.port(), 0x3333);
  victim.hello(20);
  const auto [n, bytes] = victim.collect(0.5);
  std::printf("one HELLO of %ld bytes drew %ld datagrams, %ld bytes\n", victim.bytes_sent, n, bytes);
  EXPECT_LE(bytes, victim.bytes_sent);
}

// HELLOs are rate-limited: a flood draws answers at the documented rate, no more.
TEST(RigSecurity, AHelloFloodIsRateLimited) {
  RigEmulator emu(config());
  emu.start();
  Peer flood(emu.port(), 0x4444);
  for (int i = 0; i < 500; ++i) {
    flood.session = 0x4444 + i;
    flood.hello(20);
  }
  const auto [n, bytes] = flood.collect(0.3);
  std::printf("500 HELLOs drew %ld datagrams, %ld bytes\n", n, bytes);
  EXPECT_LE(n, 20);
}

// "... sets the watchdog to 65 535 periods": refused above 1000.
TEST(RigSecurity, AWatchdogOf65535PeriodsIsRefused) {
  RigEmulator emu(config());
  emu.start();
  Peer host(emu.port(), 0x5555);
  host.hello(65535);
  host.collect(0.1);
  EXPECT_EQ(emu.stats().sessions, 0);
  EXPECT_EQ(emu.description().watchdog_periods, 20);
}

}  // namespace
}  // namespace flexlab
