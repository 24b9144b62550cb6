// NetworkRig against a scripted rig written here with the protocol's encoders: the
// handshake (HELLO, CHALLENGE, HELLO with the cookie, DESCRIPTION), the key, what it
// accepts and refuses (forged, replayed, far-jumping packets), our watchdog, limits,
// arming, e-stop and close.
#include "hardware/network_rig.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <future>
#include <optional>
#include <thread>

namespace flexlab {
namespace test_network_rig {

using namespace rigproto;

RigKey test_key(std::uint8_t salt = 0) {
  RigKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(0x33 + 11 * i + salt);
  return k;
}
const RigKey kKey = test_key();

// The rig side, by hand: answers a HELLO with a CHALLENGE (cookie kCookie), a HELLO
// carrying it with the description, sends what the test asks, and reads the commands
// that come back.
struct ScriptedRig {
  static constexpr Cookie kCookie{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
  UdpSocket socket{"127.0.0.1", 0};
  RigKey key = kKey;
  UdpPeer host{};
  std::uint64_t session = 0;
  std::uint32_t seq = 0;
  Refusal refusal = Refusal::kNone;  // what the CHALLENGE says
  int hellos = 0;
  Description description{Mechanism::kLShape, 1'000'000, 20,
                          {{"q", "rad", -0.5, 3.5}, {"u25", "m", -INFINITY, INFINITY}},
                          {{"tau", "N.m", -20, 20}}};
  std::vector<std::uint8_t> buf = std::vector<std::uint8_t>(2048);

  std::string url() const { return "udp://127.0.0.1:" + std::to_string(socket.local_port()); }

  // Waits for the handshake and answers it; true when the DESCRIPTION went out.
  bool answer_hello(double timeout = 2.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    while (std::chrono::steady_clock::now() < end) {
      UdpPeer from;
      const std::size_t n = socket.receive(buf, 0.05, &from);
      if (n == 0) continue;
      const Frame f = decode_frame(key, {buf.data(), n});
      Hello h;
      if (decode_hello(f, h) != DecodeError::kNone) continue;
      ++hellos;
      std::vector<std::uint8_t> out;
      if (h.cookie != kCookie || refusal != Refusal::kNone) {
        encode_challenge(key, {PacketType::kChallenge, 7, f.header.session, 0, monotonic_ns()},
                         {refusal == Refusal::kNone ? kCookie : Cookie{}, refusal}, out);
        socket.send_to(from, out);
        continue;
      }
      host = from;
      session = session_id(host_nonce(f.header.session), 0xABCD0123);
      encode_description(key, {PacketType::kDescription, 7, session, ++seq, monotonic_ns()}, description, out);
      socket.send_to(host, out);
      return true;
    }
    return false;
  }

  std::vector<std::uint8_t> sensor_packet(double q, std::uint32_t status = 0, std::optional<std::uint32_t> s = {},
                                          std::uint64_t sess = 0) {
    std::vector<std::uint8_t> out;
    encode_sensor(key, {PacketType::kSensor, 7, sess ? sess : session, s ? *s : ++seq, monotonic_ns()},
                  {monotonic_ns(), 0, status, {q, 1e-4}, {0.0}}, out);
    return out;
  }
  void send(const std::vector<std::uint8_t>& p) { socket.send_to(host, p); }

  // The next command from the host (nullopt after timeout).
  std::optional<Command> next_command(double timeout = 1.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    while (std::chrono::steady_clock::now() < end) {
      const std::size_t n = socket.receive(buf, 0.05);
      if (n == 0) continue;
      Command c;
      const int na = static_cast<int>(description.actuators.size());
      if (decode_command(decode_frame(key, {buf.data(), n}), na, c) == DecodeError::kNone) return c;
    }
    return std::nullopt;
  }
  // The last of the commands waiting now.
  std::optional<Command> last_command() {
    std::optional<Command> last;
    while (auto c = next_command(0.02)) last = c;
    return last;
  }
};

NetworkRigConfig keyed() {
  NetworkRigConfig cfg;
  cfg.key = kKey;
  return cfg;
}

std::unique_ptr<NetworkRig> connect(ScriptedRig& fake, NetworkRigConfig cfg = keyed()) {
  cfg.url = fake.url();
  auto answered = std::async(std::launch::async, [&] { return fake.answer_hello(); });
  auto rig = std::make_unique<NetworkRig>(cfg);
  EXPECT_TRUE(answered.get());
  return rig;
}

void settle() { std::this_thread::sleep_for(std::chrono::milliseconds(20)); }

TEST(NetworkRig, HandshakeGivesTheRigsChannels) {
  ScriptedRig fake;
  auto rig = connect(fake);
  EXPECT_EQ(rig->measurement_labels(), (std::vector<std::string>{"q", "u25"}));
  EXPECT_EQ(rig->num_actuators(), 1);
  EXPECT_NE(host_nonce(fake.session), 0u);
  EXPECT_EQ(fake.hellos, 2);  // the first for the CHALLENGE, the second with its cookie, at once
  // Its commands carry the whole session id (our nonce and the rig's).
  rig->write(Eigen::VectorXd::Zero(1), {});
  ASSERT_TRUE(fake.next_command());
}

TEST(NetworkRig, NoKeyIsRefusedUnlessInsecureNoKeyIsSaid) {
  NetworkRigConfig cfg;
  cfg.url = "udp://127.0.0.1:9";
  try {
    NetworkRig rig(cfg);
    FAIL() << "connected without a key";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("network_rig.key: no key"), std::string::npos) << e.what();
  }
  cfg.key = kKey;
  cfg.insecure_no_key = true;
  EXPECT_THROW(NetworkRig{cfg}, std::invalid_argument);
  ScriptedRig fake;
  fake.key = insecure_rig_key();
  cfg.key = {};
  auto rig = connect(fake, cfg);
  EXPECT_EQ(rig->num_actuators(), 1);
}

// A rig with another key (or a forger without ours): its answers fail our MAC, and
// ours fail its, so it looks like no rig at all.
TEST(NetworkRig, ARigWithAnotherKeyIsNoRig) {
  ScriptedRig fake;
  fake.key = test_key(1);
  NetworkRigConfig cfg = keyed();
  cfg.url = fake.url();
  cfg.connect_timeout = 0.3;
  auto answered = std::async(std::launch::async, [&] { return fake.answer_hello(0.6); });
  try {
    NetworkRig rig(cfg);
    FAIL() << "connected under another key";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no answer to HELLO"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("key"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(answered.get());
  EXPECT_EQ(fake.hellos, 0);  // it could not read ours either
}

TEST(NetworkRig, ABusyRigAndARefusedWatchdogAreClearErrors) {
  ScriptedRig fake;
  fake.refusal = Refusal::kBusy;
  NetworkRigConfig cfg = keyed();
  cfg.url = fake.url();
  cfg.connect_timeout = 0.35;
  auto answered = std::async(std::launch::async, [&] { return fake.answer_hello(0.5); });
  try {
    NetworkRig rig(cfg);
    FAIL() << "connected to a busy rig";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("busy"), std::string::npos) << e.what();
  }
  answered.get();
  EXPECT_GE(fake.hellos, 3);  // it asked again every 100 ms
  fake.refusal = Refusal::kWatchdog;
  answered = std::async(std::launch::async, [&] { return fake.answer_hello(0.5); });
  try {
    NetworkRig rig(cfg);
    FAIL() << "the rig's refusal was ignored";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("network_rig.rig_watchdog_periods"), std::string::npos) << e.what();
  }
  answered.get();
  cfg.rig_watchdog_periods = kMaxWatchdogPeriods + 1;  // refused before asking
  EXPECT_THROW(NetworkRig{cfg}, std::invalid_argument);
}

TEST(NetworkRig, ForgedAndFarJumpingSensorPacketsAreRefused) {
  ScriptedRig fake;
  NetworkRigConfig cfg = keyed();
  cfg.stale_periods = 1000;
  auto rig = connect(fake, cfg);
  fake.send(fake.sensor_packet(1.0));
  settle();
  EXPECT_DOUBLE_EQ(rig->read().y[0], 1.0);
  // A forger who saw the session: right ids, its own key.
  const RigKey ours = fake.key;
  fake.key = test_key(1);
  fake.send(fake.sensor_packet(3.0));
  fake.key = ours;
  // seq 0xffffffff would lock out every later packet of the rig: it jumps the window.
  fake.send(fake.sensor_packet(3.1, 0, 0xffffffffu));
  fake.send(fake.sensor_packet(3.2, 0, fake.seq + kSeqWindow + 1));
  settle();
  EXPECT_DOUBLE_EQ(rig->read().y[0], 1.0);
  fake.send(fake.sensor_packet(1.1));
  settle();
  EXPECT_DOUBLE_EQ(rig->read().y[0], 1.1);  // the rig's next packet still counts
  const NetworkRigStats s = rig->stats();
  EXPECT_EQ(s.refused_mac, 1);
  EXPECT_EQ(s.refused_window, 2);
  EXPECT_EQ(s.sensor_accepted, 2);
}

TEST(NetworkRig, CloseEndsTheSessionAndTheDestructorCloses) {
  ScriptedRig fake;
  auto rig = connect(fake);
  rig->arm();
  fake.last_command();
  rig->close();
  auto c = fake.next_command();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->flags, std::uint32_t{kCommandClose});
  EXPECT_EQ(c->torque[0], 0.0);
  try {
    rig->read();
    FAIL() << "read after close";
  } catch (const RigFault& e) {
    EXPECT_NE(std::string(e.what()).find("session closed"), std::string::npos) << e.what();
  }
  fake.last_command();
  rig->write(Eigen::VectorXd::Constant(1, 3.0), {});
  EXPECT_FALSE(fake.next_command(0.05));  // nothing more is sent
  rig->close();
  EXPECT_FALSE(fake.next_command(0.05));  // once
  // A NetworkRig that replaces another closes it before its first HELLO.
  NetworkRigConfig next = keyed();
  int hellos_at_close = -1;
  std::shared_ptr<NetworkRig> old = connect(fake);
  next.before_connect = [&] {
    hellos_at_close = fake.hellos;
    old->close();
  };
  fake.hellos = 0;
  fake.last_command();
  auto replacement = connect(fake, next);
  EXPECT_EQ(hellos_at_close, 0);
  EXPECT_EQ(fake.hellos, 2);
  ScriptedRig other;
  auto second = connect(other);
  second->estop();
  other.last_command();
  second.reset();
  c = other.next_command();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->flags, std::uint32_t{kCommandClose | kCommandEstop});
}

TEST(NetworkRig, NoRigThereIsAClearError) {
  UdpSocket silent("127.0.0.1", 0);  // bound, never answers
  NetworkRigConfig cfg = keyed();
  cfg.url = "udp://127.0.0.1:" + std::to_string(silent.local_port());
  cfg.connect_timeout = 0.3;
  try {
    NetworkRig rig(cfg);
    FAIL() << "connected to nothing";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no answer to HELLO"), std::string::npos) << e.what();
  }
}

TEST(NetworkRig, RefusesARigThatMeasuresOtherThings) {
  ScriptedRig fake;
  NetworkRigConfig cfg = keyed();
  cfg.expect_sensors = {"q"};
  cfg.url = fake.url();
  auto answered = std::async(std::launch::async, [&] { return fake.answer_hello(); });
  EXPECT_THROW(NetworkRig rig(cfg), std::invalid_argument);
  answered.get();
}

TEST(NetworkRig, BadConfigNamesTheField) {
  NetworkRigConfig cfg = keyed();
  cfg.url = "udp://127.0.0.1:9";
  cfg.stale_periods = 0;
  try {
    NetworkRig rig(cfg);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("network_rig.stale_periods"), std::string::npos) << e.what();
  }
  cfg.url = "http://x:1";
  EXPECT_THROW(NetworkRig rig(cfg), std::invalid_argument);
}

TEST(NetworkRig, TakesTheNewestPacketAndRefusesReplaysCorruptionAndStrangers) {
  ScriptedRig fake;
  NetworkRigConfig cfg = keyed();
  cfg.stale_periods = 1000;  // this test reads slowly
  auto rig = connect(fake, cfg);
  fake.send(fake.sensor_packet(1.0));
  const auto p2 = fake.sensor_packet(1.1);
  const std::uint32_t seq2 = fake.seq;
  fake.send(p2);
  settle();
  EXPECT_DOUBLE_EQ(rig->read().y[0], 1.1);  // the newest of the two

  fake.send(p2);  // replayed
  auto corrupt = fake.sensor_packet(2.0);
  corrupt[40] ^= 1;
  fake.send(corrupt);
  fake.send(fake.sensor_packet(2.5, 0, {}, fake.session + 1));  // another session's
  fake.send(fake.sensor_packet(2.6, 0, 1));                      // an old seq
  settle();
  EXPECT_DOUBLE_EQ(rig->read().y[0], 1.1);  // none of them taken
  NetworkRigStats s = rig->stats();
  EXPECT_EQ(s.sensor_accepted, 2);
  EXPECT_EQ(s.refused_replay, 2);
  EXPECT_EQ(s.refused_mac, 1);
  EXPECT_EQ(s.refused_other, 1);
  EXPECT_EQ(s.repeats, 1);

  fake.seq += 3;  // three packets lost on the way (the corrupted one was lost too)
  fake.send(fake.sensor_packet(1.2));
  settle();
  EXPECT_DOUBLE_EQ(rig->read().y[0], 1.2);
  EXPECT_EQ(rig->stats().lost, static_cast<long>(fake.seq - seq2 - 1));
  EXPECT_GE(rig->stats().lost, 4);
}

// The Feriba-3's four cable motors, each with its own limit: clamped one by one.
TEST(NetworkRig, FourMotorsOfACableRobotAreClampedEach) {
  ScriptedRig fake;
  fake.description.mechanism = Mechanism::kFeriba3;
  fake.description.sensors = {{"theta1", "rad", -INFINITY, INFINITY}, {"theta2", "rad", -INFINITY, INFINITY},
                              {"theta3", "rad", -INFINITY, INFINITY}, {"theta4", "rad", -INFINITY, INFINITY}};
  fake.description.actuators = {{"tau1", "N.m", -0.1, 0.1}, {"tau2", "N.m", -0.2, 0.2},
                                {"tau3", "N.m", -0.3, 0.3}, {"tau4", "N.m", -0.4, 0.4}};
  auto rig = connect(fake);
  EXPECT_EQ(rig->num_actuators(), 4);
  EXPECT_EQ(rig->description().mechanism, Mechanism::kFeriba3);
  fake.last_command();
  rig->arm();
  rig->write(Eigen::Vector4d(1.0, -1.0, 0.25, -0.05), {});
  const auto c = fake.next_command();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->torque, (std::vector<double>{0.1, -0.2, 0.25, -0.05}));
}

TEST(NetworkRig, NothingMovesBeforeArmingAndTorqueIsClampedOnOurSide) {
  ScriptedRig fake;
  NetworkRigConfig cfg = keyed();
  cfg.torque_limit = Eigen::VectorXd::Constant(1, 5.0);  // below the rig's 20
  auto rig = connect(fake, cfg);
  fake.last_command();
  rig->write(Eigen::VectorXd::Constant(1, 3.0), {});
  auto c = fake.next_command();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->flags & kCommandArm, 0u);
  EXPECT_EQ(c->torque[0], 0.0);
  EXPECT_EQ(rig->applied_torque()[0], 0.0);

  rig->arm();
  rig->write(Eigen::VectorXd::Constant(1, 3.0), {});
  c = fake.next_command();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->flags, std::uint32_t{kCommandArm});
  EXPECT_EQ(c->torque[0], 3.0);
  rig->write(Eigen::VectorXd::Constant(1, -9.0), {});
  c = fake.next_command();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->torque[0], -5.0);
  EXPECT_EQ(rig->applied_torque()[0], -5.0);

  rig->disarm();
  rig->write(Eigen::VectorXd::Constant(1, 3.0), {});
  c = fake.next_command();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->flags & kCommandArm, 0u);
  EXPECT_EQ(c->torque[0], 0.0);
}

TEST(NetworkRig, OurWatchdogZeroesTheCommandAndFaults) {
  ScriptedRig fake;
  NetworkRigConfig cfg = keyed();
  cfg.stale_periods = 5;  // 5 ms at 1 kHz
  auto rig = connect(fake, cfg);
  rig->arm();
  fake.send(fake.sensor_packet(1.0));
  settle();
  rig->read();  // fresh: the age counts from its arrival here
  // The next read, 10 ms (10 periods) later with nothing new, is stale.
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  fake.last_command();
  try {
    rig->read();
    FAIL() << "a stale rig was read";
  } catch (const RigFault& e) {
    EXPECT_NE(std::string(e.what()).find("rig.watchdog"), std::string::npos) << e.what();
  }
  auto c = fake.next_command();
  ASSERT_TRUE(c) << "no zero command on the fault";
  EXPECT_EQ(c->torque[0], 0.0);
  EXPECT_EQ(c->flags & kCommandArm, 0u);
  NetworkRigStats s = rig->stats();
  EXPECT_TRUE(s.faulted);
  EXPECT_FALSE(s.armed);
  EXPECT_NE(s.fault.find("rig.watchdog"), std::string::npos);
  // Faulted: commands stay zero; arming is refused until cleared.
  rig->write(Eigen::VectorXd::Constant(1, 3.0), {});
  c = fake.next_command();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->torque[0], 0.0);
  EXPECT_THROW(rig->arm(), std::invalid_argument);
  rig->clear();
  c = fake.next_command();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->flags, std::uint32_t{kCommandClear});
  EXPECT_NO_THROW(rig->arm());
}

TEST(NetworkRig, PositionOutsideTheDescribedRangeFaults) {
  ScriptedRig fake;
  auto rig = connect(fake);
  rig->arm();
  fake.send(fake.sensor_packet(3.6));  // q's range is [−0.5, 3.5]
  settle();
  try {
    rig->read();
    FAIL();
  } catch (const RigFault& e) {
    EXPECT_NE(std::string(e.what()).find("rig.limits: q = 3.6 rad"), std::string::npos) << e.what();
  }
}

TEST(NetworkRig, RigReportingItsWatchdogWhileArmedFaults) {
  ScriptedRig fake;
  auto rig = connect(fake);
  rig->arm();
  fake.send(fake.sensor_packet(1.0, kStatusWatchdog));
  settle();
  EXPECT_THROW(rig->read(), RigFault);
}

TEST(NetworkRig, EstopIsSentAtOnceFromTheCallingThreadAndLatches) {
  ScriptedRig fake;
  auto rig = connect(fake);
  rig->arm();
  fake.last_command();
  std::thread([&] { rig->estop(); }).join();  // e.g. the REST thread, while the Loop waits
  auto c = fake.next_command(0.2);
  ASSERT_TRUE(c) << "no e-stop packet";
  EXPECT_EQ(c->flags, std::uint32_t{kCommandEstop});
  EXPECT_EQ(c->torque[0], 0.0);
  rig->write(Eigen::VectorXd::Constant(1, 3.0), {});  // the Loop's next period
  c = fake.last_command();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->flags, std::uint32_t{kCommandEstop});
  EXPECT_EQ(c->torque[0], 0.0);
  EXPECT_THROW(rig->read(), RigFault);
  EXPECT_THROW(rig->arm(), std::invalid_argument);
}

}  // namespace test_network_rig
}  // namespace flexlab
