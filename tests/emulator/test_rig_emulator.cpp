// RigEmulator: the rig side of the rig protocol against a minimal host written here
// (UdpSocket + the rigproto encoders, independent of NetworkRig), on loopback:
// the handshake and description, the holding brake, armed motion, the watchdog, the
// e-stop, refused commands, the key, and the injected faults (loss, latency, dead,
// frozen, stuck). Item 8's attacks are tests/security/test_rig_protocol.cpp's.
// Waits are generous and assertions are on packet contents and counts, not timing.
#include "hardware/emulator/rig_emulator.h"
#include "hardware/realtime_clock.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <thread>

#include "hardware/udp_socket.h"
#include "model/equilibrium.h"
#include "model/json_fields.h"
#include "model/mechanism.h"

namespace flexlab {
namespace test_rig_emulator {

using rigproto::Challenge;
using rigproto::Cookie;
using rigproto::decode_challenge;
using rigproto::decode_description;
using rigproto::decode_frame;
using rigproto::decode_sensor;
using rigproto::DecodeError;
using rigproto::Description;
using rigproto::encode_command;
using rigproto::encode_hello;
using rigproto::Frame;
using rigproto::Header;
using rigproto::kCommandArm;
using rigproto::kCommandClear;
using rigproto::kCommandEstop;
using rigproto::kHeaderBytes;
using rigproto::kStatusArmed;
using rigproto::kStatusEstop;
using rigproto::kStatusWatchdog;
using rigproto::PacketType;
using rigproto::Sensor;
using nlohmann::json;

constexpr double kQuantum = 9.587379924285257e-05;  // 2π / 65536 [rad]
constexpr double kQ0 = std::numbers::pi / 2;

RigKey test_key() {
  RigKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(0x5A ^ (7 * i));
  return k;
}
const RigKey kKey = test_key();

json experiment() {
  json c = json_load_file(std::string(FLEXLAB_CONFIG_DIR) + "/experiments/live_lshape.json");
  c["sensors"] = json::array({{{"state", "q"}, {"quantum", kQuantum}}, {{"state", "u25"}}});
  c["controller"] = {{"type", "open_loop"}, {"torque", "equilibrium"}};  // the rig has none; two
                                                                         // sensors cannot feed its LQR
  return c;
}

RigEmulatorConfig config(json c = experiment(), RigFaults faults = {}) {
  RigEmulatorConfig rc;
  rc.experiment = std::move(c);
  rc.config_dir = FLEXLAB_CONFIG_DIR;
  rc.faults = faults;
  rc.key = kKey;
  return rc;
}

// The torque holding the L-shape at q0 (its static equilibrium), computed here.
double equilibrium_torque() {
  static const double tau = [] {
    const Mechanism m = load_mechanism(std::string(FLEXLAB_CONFIG_DIR) + "/mechanisms/lshape.json");
    return static_equilibrium(m, Eigen::VectorXd::Constant(1, kQ0)).torque[0];
  }();
  return tau;
}

struct SensorPacket {
  Header header;
  Sensor sensor;
  std::uint64_t rx_ns = 0;  // our monotonic clock at receive
};

// The host side: HELLO, COMMAND out; CHALLENGE, DESCRIPTION, SENSOR in.
struct Host {
  UdpSocket socket{"127.0.0.1", 0};
  UdpPeer rig;
  RigKey key = kKey;
  std::uint32_t rig_id = 1;
  std::uint32_t nonce = 0xC0FFEE01;  // ours, in HELLO
  std::uint64_t session = 0;         // nonce and the rig's, from the DESCRIPTION
  std::uint32_t seq = 0;
  Cookie cookie{};
  int sensors = 2, actuators = 1;
  std::vector<std::uint8_t> tx, rx = std::vector<std::uint8_t>(rigproto::kMaxDescriptionBytes + 1);

  explicit Host(std::uint16_t port) : rig(UdpSocket::resolve("127.0.0.1", port)) {}

  // retry: the same nonce again, our seq and cookie going on.
  void hello(std::uint16_t watchdog_periods, bool retry = false) {
    if (!retry) {
      seq = 0;
      cookie = {};
    }
    encode_hello(key, {PacketType::kHello, rig_id, nonce, ++seq, monotonic_ns()}, {1'000'000, watchdog_periods, cookie},
                 tx);
    socket.send_to(rig, tx);
  }
  // The next datagram's frame within timeout [s] (error kShort if none came).
  Frame next(double timeout, std::uint64_t* rx_ns = nullptr) {
    const std::size_t n = socket.receive(rx, timeout);
    if (rx_ns) *rx_ns = monotonic_ns();
    if (n == 0) return Frame{DecodeError::kShort};
    return decode_frame(key, {rx.data(), n});
  }
  // A CHALLENGE's cookie for our nonce within timeout [s].
  std::optional<Challenge> wait_challenge(double timeout) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    while (std::chrono::steady_clock::now() < end) {
      const Frame f = next(0.01);
      Challenge c;
      if (f.error == DecodeError::kNone && f.header.session == nonce && decode_challenge(f, c) == DecodeError::kNone) {
        return c;
      }
    }
    return std::nullopt;
  }
  std::optional<Description> wait_description(double timeout, std::uint32_t* rig_seq = nullptr) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    while (std::chrono::steady_clock::now() < end) {
      const Frame f = next(0.01);
      Description d;
      if (f.error == DecodeError::kNone && f.header.type == PacketType::kDescription &&
          decode_description(f, d) == DecodeError::kNone) {
        EXPECT_EQ(rigproto::host_nonce(f.header.session), nonce);
        EXPECT_NE(rigproto::rig_nonce(f.header.session), 0u);
        EXPECT_EQ(f.header.rig_id, rig_id);
        session = f.header.session;
        if (rig_seq) *rig_seq = f.header.seq;
        sensors = static_cast<int>(d.sensors.size());
        actuators = static_cast<int>(d.actuators.size());
        return d;
      }
    }
    return std::nullopt;
  }
  // HELLO → CHALLENGE → HELLO with its cookie → DESCRIPTION.
  Description connect(std::uint16_t watchdog_periods = 20, std::uint32_t* rig_seq = nullptr) {
    for (int attempt = 0; attempt < 10; ++attempt) {
      hello(watchdog_periods);
      const auto c = wait_challenge(0.1);
      if (!c || c->refusal != rigproto::Refusal::kNone) continue;
      cookie = c->cookie;
      hello(watchdog_periods, true);
      if (auto d = wait_description(0.1, rig_seq)) return *d;
    }
    ADD_FAILURE() << "no DESCRIPTION";
    return {};
  }
  std::optional<SensorPacket> sensor(double timeout = 1.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    while (std::chrono::steady_clock::now() < end) {
      SensorPacket p;
      const Frame f = next(0.01, &p.rx_ns);
      if (f.error != DecodeError::kNone || f.header.type != PacketType::kSensor) continue;
      if (decode_sensor(f, sensors, actuators, p.sensor) != DecodeError::kNone) continue;
      p.header = f.header;
      return p;
    }
    return std::nullopt;
  }
  std::vector<std::uint8_t> command_bytes(std::uint32_t flags, double torque, std::uint32_t s,
                                          std::uint64_t sess) {
    std::vector<std::uint8_t> out;
    encode_command(key, {PacketType::kCommand, rig_id, sess, s, monotonic_ns()}, {flags, {torque}}, out);
    return out;
  }
  std::uint32_t command(std::uint32_t flags, double torque) {
    socket.send_to(rig, command_bytes(flags, torque, ++seq, session));
    return seq;
  }
  void drain() {
    while (socket.receive(rx, 0.0) > 0) {
    }
  }
};

// Answers each sensor packet with (flags, torque) until pred(packet) or n packets.
template <class Pred>
std::optional<SensorPacket> answer_until(Host& h, std::uint32_t flags, double torque, int n, Pred pred) {
  for (int i = 0; i < n; ++i) {
    auto p = h.sensor();
    if (!p) return std::nullopt;
    if (pred(*p)) return p;
    h.command(flags, torque);
  }
  return std::nullopt;
}

bool armed(const SensorPacket& p) { return p.sensor.status & kStatusArmed; }

template <class Pred>
bool wait_for(Pred pred, double timeout = 2.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return pred();
}

TEST(RigEmulator, HelloGetsTheDescription) {
  json c = experiment();
  RigEmulator emu(config(c));
  emu.start();
  Host h(emu.port());
  const Description d = h.connect(7);
  EXPECT_EQ(d.mechanism, rigproto::Mechanism::kLShape);
  EXPECT_EQ(d.period_ns, 1'000'000u);
  EXPECT_EQ(d.watchdog_periods, 7);
  ASSERT_EQ(d.sensors.size(), 2u);
  EXPECT_EQ(d.sensors[0].name, "q");
  EXPECT_EQ(d.sensors[0].unit, "rad");
  EXPECT_EQ(d.sensors[1].name, "u25");
  EXPECT_EQ(d.sensors[1].unit, "m");
  EXPECT_EQ(d.sensors[0].min, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(d.sensors[0].max, std::numeric_limits<double>::infinity());
  ASSERT_EQ(d.actuators.size(), 1u);
  EXPECT_EQ(d.actuators[0].name, "tau");
  EXPECT_EQ(d.actuators[0].unit, "N.m");
  EXPECT_EQ(d.actuators[0].min, -20.0);
  EXPECT_EQ(d.actuators[0].max, 20.0);
  // A retry of the session (its DESCRIPTION lost) gets it again, the rig's seq going
  // on; a new session (a new nonce, a new handshake) restarts it, with the watchdog it
  // asks for.
  auto p = h.sensor();
  ASSERT_TRUE(p);
  h.hello(8, true);
  std::uint32_t seq = 0;
  ASSERT_TRUE(h.wait_description(1.0, &seq));
  EXPECT_GT(seq, p->header.seq);
  EXPECT_EQ(emu.stats().sessions, 1);
  EXPECT_EQ(emu.stats().challenges_sent, 1);
  h.nonce = 0xBEEF;
  const Description d9 = h.connect(9, &seq);
  EXPECT_EQ(d9.watchdog_periods, 9);
  EXPECT_EQ(seq, 1u);
  EXPECT_EQ(emu.stats().sessions, 2);

  // The position limits of the experiment's "rig", in rad on the wire.
  c["rig"] = {{"position_limits_deg", {-10, 190}}};
  RigEmulator limited(config(c));
  const Description dl = limited.description();
  EXPECT_NEAR(dl.sensors[0].min, -10 * std::numbers::pi / 180, 1e-15);
  EXPECT_NEAR(dl.sensors[0].max, 190 * std::numbers::pi / 180, 1e-15);
  EXPECT_EQ(dl.sensors[1].min, -std::numeric_limits<double>::infinity());
  c["rig"] = {{"position_limits_deg", {10}}};
  try {
    RigEmulator bad(config(c));
    ADD_FAILURE() << "accepted one position limit";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("experiment.rig.position_limits_deg"), std::string::npos)
        << e.what();
  }
}

TEST(RigEmulator, UnitsFromTheDofNumbering) {
  const std::vector<std::string> joints{"q"};
  EXPECT_EQ(measurement_unit("q", joints), "rad");
  EXPECT_EQ(measurement_unit("dq", joints), "rad/s");
  EXPECT_EQ(measurement_unit("ddq", joints), "rad/s2");
  EXPECT_EQ(measurement_unit("u25", joints), "m");    // node 5, x
  EXPECT_EQ(measurement_unit("du27", joints), "m/s");  // node 5, z
  EXPECT_EQ(measurement_unit("u28", joints), "rad");  // node 5, θx
  EXPECT_EQ(measurement_unit("ddu30", joints), "rad/s2");
  EXPECT_EQ(measurement_unit("strain", joints), "SI");
}

TEST(RigEmulator, DisarmedTheBrakeHolds) {
  RigEmulator emu(config());
  emu.start();
  Host h(emu.port());
  h.connect();
  const double q0 = kQuantum * std::round(kQ0 / kQuantum);
  int packets = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(100);
  while (std::chrono::steady_clock::now() < end || packets < 50) {
    auto p = h.sensor();
    ASSERT_TRUE(p);
    ++packets;
    EXPECT_EQ(p->sensor.values[0], q0);
    EXPECT_EQ(p->sensor.applied[0], 0.0);
    EXPECT_FALSE(armed(*p));
    h.command(0, 5.0);  // ARM clear: the torque is stored, not applied
  }
  EXPECT_GT(emu.stats().commands_accepted, 40);
  EXPECT_EQ(emu.stats().plant_time, 0.0);
}

TEST(RigEmulator, ArmedTheHostHoldsItAndTheTorqueMovesIt) {
  RigEmulator emu(config());
  emu.start();
  Host h(emu.port());
  h.connect(500);
  const double tau_e = equilibrium_torque();
  ASSERT_TRUE(answer_until(h, kCommandArm, tau_e, 100, armed));
  std::uint32_t last_seq = 0, last_echo = 0;
  int echoed = 0;
  for (int i = 0; i < 150; ++i) {
    auto p = h.sensor();
    ASSERT_TRUE(p);
    if (last_seq) {
      EXPECT_EQ(p->header.seq, last_seq + 1);
    }
    last_seq = p->header.seq;
    EXPECT_TRUE(armed(*p));
    EXPECT_GE(p->sensor.command_seq, last_echo);
    EXPECT_LE(p->sensor.command_seq, h.seq);
    if (p->sensor.command_seq == h.seq) ++echoed;  // our answer to the packet before
    last_echo = p->sensor.command_seq;
    EXPECT_NEAR(p->sensor.values[0], kQ0, 0.5 * std::numbers::pi / 180);
    EXPECT_NEAR(p->sensor.applied[0], tau_e, 1e-12);
    h.command(kCommandArm, tau_e);
  }
  EXPECT_GT(echoed, 0);
  const double q_start = emu.stats().last_values[0];
  for (int i = 0; i < 150; ++i) {
    auto p = h.sensor();
    ASSERT_TRUE(p);
    h.command(kCommandArm, tau_e + 1.0);
  }
  auto p = h.sensor();
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->sensor.applied[0], tau_e + 1.0, 1e-12);
  EXPECT_GT(p->sensor.values[0], q_start + 10 * kQuantum);
  EXPECT_GT(emu.stats().plant_time, 0.25);
}

TEST(RigEmulator, WatchdogTripsAndLatchesUntilClear) {
  RigEmulator emu(config());
  emu.start();
  Host h(emu.port());
  const int W = 10;
  h.connect(W);
  const double tau_e = equilibrium_torque();
  ASSERT_TRUE(answer_until(h, kCommandArm, tau_e, 100, armed));
  const std::uint32_t last = h.command(kCommandArm, tau_e);
  // The host falls silent. From the first packet echoing its last command, the
  // W-th is the trip.
  std::optional<SensorPacket> p;
  do {
    p = h.sensor();
    ASSERT_TRUE(p);
  } while (p->sensor.command_seq != last);
  int after = 0;
  while (!(p->sensor.status & kStatusWatchdog)) {
    EXPECT_TRUE(armed(*p));
    p = h.sensor();
    ASSERT_TRUE(p);
    ++after;
    ASSERT_LE(after, W + 2);
  }
  EXPECT_GE(after, W - 1);
  EXPECT_FALSE(armed(*p));
  EXPECT_EQ(p->sensor.applied[0], 0.0);
  EXPECT_EQ(emu.stats().watchdog_trips, 1);
  // ARM without CLEAR does not re-arm.
  for (int i = 0; i < 20; ++i) {
    h.command(kCommandArm, tau_e);
    p = h.sensor();
    ASSERT_TRUE(p);
    EXPECT_FALSE(armed(*p));
    EXPECT_TRUE(p->sensor.status & kStatusWatchdog);
  }
  // CLEAR (stays disarmed), then ARM.
  const std::uint32_t clear = h.command(kCommandClear | kCommandArm, tau_e);
  do {
    p = h.sensor();
    ASSERT_TRUE(p);
  } while (p->sensor.command_seq < clear);
  EXPECT_FALSE(p->sensor.status & kStatusWatchdog);
  EXPECT_FALSE(armed(*p));
  ASSERT_TRUE(answer_until(h, kCommandArm, tau_e, 100, armed));
}

TEST(RigEmulator, EstopLatchesWithinOnePeriodAndAcrossSessions) {
  RigEmulator emu(config());
  emu.start();
  Host h(emu.port());
  h.connect(500);
  const double tau_e = equilibrium_torque();
  ASSERT_TRUE(answer_until(h, kCommandArm, tau_e, 100, armed));
  const std::uint32_t estop = h.command(kCommandEstop | kCommandArm, tau_e);
  std::optional<SensorPacket> p;
  do {
    p = h.sensor();
    ASSERT_TRUE(p);
    if (p->sensor.command_seq < estop) {
      EXPECT_TRUE(armed(*p));
    }
  } while (p->sensor.command_seq < estop);
  EXPECT_TRUE(p->sensor.status & kStatusEstop);
  EXPECT_FALSE(armed(*p));
  EXPECT_EQ(p->sensor.applied[0], 0.0);
  EXPECT_EQ(emu.stats().estops, 1);
  // A new session: still latched, and ARM does nothing.
  h.nonce += 1;
  h.connect(500);
  for (int i = 0; i < 10; ++i) {
    h.command(kCommandArm, tau_e);
    p = h.sensor();
    ASSERT_TRUE(p);
    EXPECT_TRUE(p->sensor.status & kStatusEstop);
    EXPECT_FALSE(armed(*p));
  }
  h.command(kCommandClear, 0.0);
  ASSERT_TRUE(answer_until(h, kCommandArm, tau_e, 100, armed));
  EXPECT_FALSE(h.sensor()->sensor.status & kStatusEstop);
}

TEST(RigEmulator, ReplayedCorruptedAndForeignCommandsAreRefused) {
  RigEmulator emu(config());
  emu.start();
  Host h(emu.port());
  h.connect(1000);
  const double tau_e = equilibrium_torque();
  ASSERT_TRUE(answer_until(h, kCommandArm, tau_e, 100, armed));
  const std::uint32_t good = h.seq + 1;
  h.seq = good;
  const std::vector<std::uint8_t> bytes = h.command_bytes(kCommandArm, tau_e, good, h.session);
  h.socket.send_to(h.rig, bytes);
  std::optional<SensorPacket> p;
  do {
    p = h.sensor();
    ASSERT_TRUE(p);
  } while (p->sensor.command_seq != good);
  const RigEmulatorStats before = emu.stats();
  h.socket.send_to(h.rig, bytes);                                                    // replayed
  h.socket.send_to(h.rig, h.command_bytes(kCommandArm, tau_e + 3, good - 1, h.session));  // older
  std::vector<std::uint8_t> corrupt = h.command_bytes(kCommandArm, tau_e + 3, good + 1, h.session);
  corrupt[kHeaderBytes + 6] ^= 0x40;  // a torque byte
  h.socket.send_to(h.rig, corrupt);
  h.socket.send_to(h.rig, h.command_bytes(kCommandArm, tau_e + 3, good + 2, h.session + 1));  // foreign
  ASSERT_TRUE(wait_for([&] {
    const RigEmulatorStats s = emu.stats();
    return s.refused_replay >= before.refused_replay + 2 && s.refused_mac > before.refused_mac &&
           s.refused_session > before.refused_session;
  }));
  const RigEmulatorStats after = emu.stats();
  EXPECT_EQ(after.refused_replay, before.refused_replay + 2);
  EXPECT_EQ(after.refused_mac, before.refused_mac + 1);
  EXPECT_EQ(after.refused_session, before.refused_session + 1);
  EXPECT_EQ(after.commands_accepted, before.commands_accepted);
  h.drain();
  p = h.sensor();
  ASSERT_TRUE(p);
  EXPECT_TRUE(armed(*p));
  EXPECT_EQ(p->sensor.command_seq, good);
  EXPECT_EQ(p->sensor.applied[0], tau_e);
  // The refused seqs were not taken: good + 1 is still fresh.
  h.seq = good + 1;
  h.socket.send_to(h.rig, h.command_bytes(kCommandArm, tau_e + 0.5, good + 1, h.session));
  do {
    p = h.sensor();
    ASSERT_TRUE(p);
  } while (p->sensor.command_seq != good + 1);
  EXPECT_EQ(p->sensor.applied[0], tau_e + 0.5);
  // A HELLO retry of the session does not reopen old seqs.
  const long replays = emu.stats().refused_replay;
  h.hello(1000, true);
  ASSERT_TRUE(h.wait_description(1.0));
  h.socket.send_to(h.rig, bytes);
  ASSERT_TRUE(wait_for([&] { return emu.stats().refused_replay == replays + 1; }));
  EXPECT_EQ(emu.stats().commands_accepted, after.commands_accepted + 1);
}

TEST(RigEmulator, LossDropsTheSeededFraction) {
  RigFaults f;
  f.loss = 0.5;
  f.seed = 42;
  RigEmulatorConfig rc = config(experiment(), f);
  rc.clock = std::make_shared<RealTimeClock>(5.0);  // 1000 periods in 0.2 s
  RigEmulator emu(rc);
  emu.start();
  Host h(emu.port());
  h.connect();
  const RigEmulatorStats s0 = emu.stats();
  std::uint32_t first = 0, last = 0;
  long received = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (emu.stats().periods < s0.periods + 1000 && std::chrono::steady_clock::now() < end) {
    if (auto p = h.sensor(0.05)) {
      if (!first) first = p->header.seq;
      last = p->header.seq;
      ++received;
    }
  }
  const RigEmulatorStats s = emu.stats();
  ASSERT_GE(s.periods, s0.periods + 1000);
  const double sent = s.sensor_sent - s0.sensor_sent, dropped = s.sensor_dropped - s0.sensor_dropped;
  EXPECT_GE(sent + dropped, 1000);
  EXPECT_GT(dropped / (sent + dropped), 0.4);
  EXPECT_LT(dropped / (sent + dropped), 0.6);
  EXPECT_GT(received, 100);
  EXPECT_GT(last - first + 1, received);  // the host sees gaps in the seqs
}

TEST(RigEmulator, LatencyDelaysSensorPackets) {
  RigFaults f;
  f.latency_s = 0.005;
  RigEmulator emu(config(experiment(), f));
  emu.start();
  Host h(emu.port());
  h.connect();
  double age_sum = 0;
  const int n = 100;
  for (int i = 0; i < n; ++i) {
    auto p = h.sensor();
    ASSERT_TRUE(p);
    EXPECT_GE(p->rx_ns, p->sensor.t_sample_ns + 4'000'000) << i;  // each one is held ≥ 5 ms
    age_sum += static_cast<double>(p->rx_ns - p->sensor.t_sample_ns) * 1e-9;
  }
  EXPECT_GE(age_sum / n, 0.004);
}

TEST(RigEmulator, DeadStaysDeadAndFrozenSendsNothing) {
  {
    RigEmulator emu(config());
    emu.start();
    Host h(emu.port());
    h.connect(500);
    const double tau_e = equilibrium_torque();
    ASSERT_TRUE(answer_until(h, kCommandArm, tau_e, 100, armed));
    RigFaults f;
    f.frozen = true;
    emu.set_faults(f);
    // Armed and frozen, the plant keeps its torque and runs.
    const double t0 = emu.stats().plant_time;
    ASSERT_TRUE(wait_for([&] { return emu.stats().plant_time > t0 + 0.01; }));
    h.drain();  // what was in flight when it froze
    h.command(kCommandArm, tau_e);
    const long accepted = emu.stats().commands_accepted;
    EXPECT_FALSE(h.sensor(0.05));
    EXPECT_EQ(emu.stats().commands_accepted, accepted);
    EXPECT_TRUE(emu.stats().armed);
    f.frozen = false;
    emu.set_faults(f);
    auto p = h.sensor();
    ASSERT_TRUE(p);
    EXPECT_TRUE(armed(*p));
  }
  RigEmulator emu(config());
  emu.start();
  Host h(emu.port());
  h.connect();
  ASSERT_TRUE(h.sensor());
  RigFaults f;
  f.dead = true;
  emu.set_faults(f);
  ASSERT_TRUE(wait_for([&] { return emu.stats().dead; }));
  f.dead = false;
  emu.set_faults(f);  // stays dead
  h.drain();
  h.nonce += 1;
  h.hello(20);
  EXPECT_FALSE(h.wait_challenge(0.1));
  EXPECT_TRUE(emu.stats().dead);
}

TEST(RigEmulator, StuckSensorRepeatsItsValue) {
  RigEmulator emu(config());
  emu.start();
  Host h(emu.port());
  h.connect(500);
  const double tau_e = equilibrium_torque();
  ASSERT_TRUE(answer_until(h, kCommandArm, tau_e + 1.0, 100, armed));
  RigFaults f;
  f.stuck_sensor = 0;
  emu.set_faults(f);
  // Packets sampled after the fault repeat one q while the plant moves on.
  const long k = emu.stats().periods;
  ASSERT_TRUE(wait_for([&] { return emu.stats().periods > k + 2; }));
  h.drain();
  h.command(kCommandArm, tau_e + 1.0);
  auto p = h.sensor();
  ASSERT_TRUE(p);
  const double stuck = p->sensor.values[0];
  const double t0 = emu.stats().plant_time;
  for (int i = 0; i < 100; ++i) {
    p = h.sensor();
    ASSERT_TRUE(p);
    EXPECT_EQ(p->sensor.values[0], stuck);
    h.command(kCommandArm, tau_e + 1.0);
  }
  EXPECT_GT(emu.stats().plant_time, t0 + 0.05);
}

// Every state (no "sensors": 50 on the L-shape) is served: its DESCRIPTION (2104
// bytes) is the one packet allowed beyond the 1400-byte MTU budget.
TEST(RigEmulator, FullStateSensorsAreDescribed) {
  json c = experiment();
  c.erase("sensors");
  RigEmulator emu(config(c));
  ASSERT_EQ(emu.description().sensors.size(), 50u);
  EXPECT_EQ(emu.description().sensors[24].name, "dq");  // du7 … du30, dq, u7 … u30, q
  EXPECT_EQ(emu.description().sensors[49].name, "q");
  std::vector<std::uint8_t> out;
  rigproto::encode_description(kKey, {}, emu.description(), out);
  EXPECT_GT(out.size(), rigproto::kMaxPacketBytes);
  Description back;
  ASSERT_EQ(rigproto::decode_description(rigproto::decode_frame(kKey, out), back), rigproto::DecodeError::kNone);
  EXPECT_EQ(back.sensors.size(), 50u);
}

TEST(RigEmulator, RunsWithoutAKeyOnlyWhenToldInsecureNoKey) {
  RigEmulatorConfig rc = config();
  rc.key = {};
  try {
    RigEmulator emu(rc);
    ADD_FAILURE() << "started without a key";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rig_emulator.key: no key"), std::string::npos) << e.what();
  }
  rc.key = kKey;
  rc.insecure_no_key = true;
  EXPECT_THROW(RigEmulator{rc}, std::invalid_argument);  // both: which one was meant?
  rc.key = insecure_rig_key();
  RigEmulator emu(rc);
  emu.start();
  Host stranger(emu.port());  // our key: the insecure rig answers nothing
  stranger.hello(20);
  EXPECT_FALSE(stranger.wait_challenge(0.1));
  Host h(emu.port());
  h.key = insecure_rig_key();
  EXPECT_EQ(h.connect().sensors.size(), 2u);
  EXPECT_EQ(emu.stats().refused_mac, 1);
}

TEST(RigEmulator, BadFaultValuesAreRefusedWithTheField) {
  RigEmulator emu(config());
  auto refused = [&](RigFaults f, const std::string& field) {
    try {
      emu.set_faults(f);
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("rig_emulator.faults." + field + ":"), std::string::npos)
          << e.what();
    }
  };
  RigFaults f;
  f.loss = 1.5;
  refused(f, "loss");
  f = {};
  f.loss = -0.1;
  refused(f, "loss");
  f = {};
  f.latency_s = -0.001;
  refused(f, "latency_s");
  f = {};
  f.jitter_s = std::numeric_limits<double>::quiet_NaN();
  refused(f, "jitter_s");
  f = {};
  f.stuck_sensor = 2;  // two sensors
  refused(f, "stuck_sensor");
  EXPECT_EQ(emu.faults().loss, 0.0);  // nothing was taken
  f = {};
  f.loss = 1.0;
  f.stuck_sensor = 1;
  emu.set_faults(f);
  EXPECT_EQ(emu.faults().loss, 1.0);
  f.loss = 2.0;
  EXPECT_THROW(RigEmulator(config(experiment(), f)), std::invalid_argument);
}

}  // namespace test_rig_emulator
}  // namespace flexlab
