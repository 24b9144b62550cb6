// The rig side of rig protocol v2 (hardware/rig_session.h) as plain functions on a
// virtual clock, no socket or thread: the handshake and its cookie, ownership, the
// HELLO bucket, the sequence window, E-STOP from any key holder, the clamp, CLOSE, the
// lapse of a silent owner, and that nothing unproven is answered with more bytes than
// it sent (and nothing unauthenticated is answered at all).
#include "hardware/rig_session.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace flexlab {
namespace test_rig_session {

using namespace rigproto;

RigKey key_of(std::uint8_t first) {
  RigKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(first + 3 * i);
  return k;
}
const RigKey kKey = key_of(7);
constexpr std::uint64_t kSecond = 1'000'000'000;

UdpPeer peer(std::uint32_t ip, std::uint16_t port) {
  UdpPeer p;
  p.addr.sin_family = AF_INET;
  p.addr.sin_addr.s_addr = htonl(ip);
  p.addr.sin_port = htons(port);
  return p;
}

// The rig, on a clock of our own.
struct Rig {
  RigSessionConfig config{kKey, 1,
                          Description{Mechanism::kLShape, 1'000'000, 20,
                                      {{"q", "rad", 0.5, 2.6}, {"u25", "m", -INFINITY, INFINITY}},
                                      {{"tau", "N.m", -20, 20}}}};
  std::uint64_t now = 100 * kSecond;
  RigSession s = new_rig_session(config, now);
  std::vector<std::uint8_t> reply;

  bool feed(const std::vector<std::uint8_t>& datagram, const UdpPeer& from) {
    return rig_receive(s, config, datagram, from, now, reply);
  }
  Frame reply_frame() const { return decode_frame(kKey, reply); }
  void periods(int n) {
    for (int i = 0; i < n; ++i) {
      now += config.description.period_ns;
      rig_end_period(s, config, false, now);
    }
  }
};

// A host: its address, nonce and seq; builds its datagrams.
struct Host {
  UdpPeer from;
  RigKey key = kKey;
  std::uint32_t nonce;
  std::uint64_t session;
  std::uint32_t seq = 0;
  std::vector<std::uint8_t> out;

  Host(UdpPeer p, std::uint32_t n) : from(p), nonce(n), session(n) {}
  const std::vector<std::uint8_t>& hello(const Cookie& cookie = {}, std::uint16_t watchdog = 20) {
    encode_hello(key, {PacketType::kHello, 0, nonce, ++seq, 0}, {1'000'000, watchdog, cookie}, out);
    return out;
  }
  const std::vector<std::uint8_t>& command(std::uint32_t flags, double torque, std::uint32_t s = 0) {
    encode_command(key, {PacketType::kCommand, 1, session, s ? s : ++seq, 0}, {flags, {torque}}, out);
    if (s) seq = std::max(seq, s);
    return out;
  }
  // HELLO → CHALLENGE → HELLO with the cookie → DESCRIPTION; true when the session opened.
  bool connect(Rig& rig, std::uint16_t watchdog = 20) {
    rig.feed(hello({}, watchdog), from);
    Challenge c;
    if (decode_challenge(rig.reply_frame(), c) != DecodeError::kNone || c.refusal != Refusal::kNone) return false;
    rig.feed(hello(c.cookie, watchdog), from);
    const Frame f = rig.reply_frame();
    Description d;
    if (decode_description(f, d) != DecodeError::kNone) return false;
    session = f.header.session;
    return true;
  }
};

TEST(RigSession, TheSessionOpensOnlyForTheCookieOfAChallenge) {
  Rig rig;
  Host h(peer(0x0A000001, 40000), 0x1234);
  const std::vector<std::uint8_t> first = h.hello();
  rig.feed(first, h.from);
  const Frame f = rig.reply_frame();
  ASSERT_EQ(f.error, DecodeError::kNone);
  EXPECT_EQ(f.header.type, PacketType::kChallenge);
  EXPECT_EQ(f.header.session, 0x1234u);
  EXPECT_LE(rig.reply.size(), first.size());  // 72 bytes for 76: no amplification
  EXPECT_FALSE(rig.s.open);
  Challenge c;
  ASSERT_EQ(decode_challenge(f, c), DecodeError::kNone);
  EXPECT_EQ(c.refusal, Refusal::kNone);

  rig.feed(h.hello(c.cookie), h.from);
  const Frame d = rig.reply_frame();
  ASSERT_EQ(d.header.type, PacketType::kDescription);
  EXPECT_TRUE(rig.s.open);
  EXPECT_TRUE(rig.s.host == h.from);
  EXPECT_EQ(host_nonce(d.header.session), 0x1234u);
  EXPECT_NE(rig_nonce(d.header.session), 0u);  // the rig's half: a replayed session is another session
  EXPECT_EQ(d.header.seq, 1u);
  EXPECT_EQ(rig.s.stats.sessions, 1);
  EXPECT_EQ(rig.s.stats.challenges_sent, 1);
}

TEST(RigSession, NothingUnauthenticatedIsAnswered) {
  Rig rig;
  Host h(peer(0x0A000001, 40000), 1);
  h.key = key_of(8);  // another key
  rig.feed(h.hello(), h.from);
  EXPECT_TRUE(rig.reply.empty());
  std::vector<std::uint8_t> flipped = Host(h.from, 2).hello();
  flipped[40] ^= 1;
  rig.feed(flipped, h.from);
  EXPECT_TRUE(rig.reply.empty());
  rig.feed(std::vector<std::uint8_t>(76, 0), h.from);
  EXPECT_TRUE(rig.reply.empty());
  EXPECT_EQ(rig.s.stats.refused_mac, 2);
  EXPECT_EQ(rig.s.stats.refused_short, 1);
  EXPECT_EQ(rig.s.stats.challenges_sent, 0);
  EXPECT_FALSE(rig.s.open);
}

TEST(RigSession, ACookieIsGoodForItsSenderItsNonceTwoSecondsAndOnce) {
  Rig rig;
  Host h(peer(0x0A000001, 40000), 0x55);
  rig.feed(h.hello(), h.from);
  Challenge c;
  ASSERT_EQ(decode_challenge(rig.reply_frame(), c), DecodeError::kNone);
  // Another sender (a replay from elsewhere), another port, another nonce: a new CHALLENGE.
  for (Host other : {Host(peer(0x0A000002, 40000), 0x55), Host(peer(0x0A000001, 40001), 0x55),
                     Host(peer(0x0A000001, 40000), 0x56)}) {
    rig.feed(other.hello(c.cookie), other.from);
    EXPECT_EQ(rig.reply_frame().header.type, PacketType::kChallenge);
    EXPECT_FALSE(rig.s.open);
  }
  EXPECT_EQ(rig.s.stats.refused_cookie, 3);
  // Stale after two seconds.
  rig.now += 2 * kSecond + 1;
  rig.feed(h.hello(c.cookie), h.from);
  EXPECT_EQ(rig.reply_frame().header.type, PacketType::kChallenge);
  EXPECT_FALSE(rig.s.open);
  // A fresh one opens the session; the same HELLO again, once the session has closed,
  // does not open another (the cookie is spent).
  ASSERT_EQ(decode_challenge(rig.reply_frame(), c), DecodeError::kNone);
  const std::vector<std::uint8_t> proof = h.hello(c.cookie);
  rig.feed(proof, h.from);
  ASSERT_TRUE(rig.s.open);
  h.session = rig.reply_frame().header.session;
  rig.feed(h.command(kCommandClose, 0.0), h.from);
  ASSERT_FALSE(rig.s.open);
  rig.now += kSecond / 10;
  rig.feed(proof, h.from);
  EXPECT_FALSE(rig.s.open);
  EXPECT_EQ(rig.reply_frame().header.type, PacketType::kChallenge);
  EXPECT_EQ(rig.s.stats.sessions, 1);
  EXPECT_EQ(rig.s.stats.sessions_closed, 1);
}

TEST(RigSession, AnotherHostIsRefusedWhileTheSessionIsOwnedButMayEstop) {
  Rig rig;
  Host owner(peer(0x0A000001, 40000), 0x11), other(peer(0x0A000009, 50000), 0x22);
  ASSERT_TRUE(owner.connect(rig));
  EXPECT_TRUE(rig.feed(owner.command(kCommandArm, 3.0), owner.from));
  ASSERT_TRUE(rig.s.armed);
  // Its HELLO, even with a cookie it got before, is answered "busy" (small) and changes nothing.
  const std::vector<std::uint8_t> hello = other.hello({}, 65535);
  rig.feed(hello, other.from);
  Challenge c;
  ASSERT_EQ(decode_challenge(rig.reply_frame(), c), DecodeError::kNone);
  EXPECT_EQ(c.refusal, Refusal::kBusy);
  EXPECT_LE(rig.reply.size(), hello.size());
  EXPECT_EQ(rig.s.stats.refused_busy, 1);
  EXPECT_TRUE(rig.s.armed);
  EXPECT_EQ(rig.s.watchdog_periods, 20);
  // Its commands, even in the owner's session (seen on the wire), are refused…
  other.session = owner.session;
  other.seq = owner.seq + 1;
  EXPECT_FALSE(rig.feed(other.command(kCommandArm, 20.0), other.from));
  EXPECT_TRUE(rig.reply.empty());
  EXPECT_EQ(rig.s.stats.refused_session, 1);
  EXPECT_EQ(rig.s.torque[0], 3.0);
  // …and the owner's go on.
  EXPECT_TRUE(rig.feed(owner.command(kCommandArm, 4.0), owner.from));
  EXPECT_EQ(rig.s.torque[0], 4.0);
  // An E-STOP is obeyed from anyone with the key, whatever its session and seq.
  other.session = 0;
  EXPECT_FALSE(rig.feed(other.command(kCommandEstop, 0.0, 1), other.from));
  EXPECT_TRUE(rig.s.estop);
  EXPECT_FALSE(rig.s.armed);
  EXPECT_EQ(rig.s.stats.foreign_estops, 1);
  EXPECT_EQ(rig.s.stats.estops, 1);
  EXPECT_TRUE(rig.s.open);  // the session is still the owner's
  EXPECT_TRUE(rig.feed(owner.command(kCommandArm, 4.0), owner.from));
  EXPECT_FALSE(rig.s.armed);  // latched: the owner must CLEAR
}

TEST(RigSession, TheOwnersRetryIsAnsweredAgainAndItsReplayIsNot) {
  Rig rig;
  Host h(peer(0x0A000001, 40000), 0x77);
  ASSERT_TRUE(h.connect(rig, 50));
  ASSERT_TRUE(rig.feed(h.command(kCommandArm, 1.0), h.from));
  const std::vector<std::uint8_t> retry = h.hello();
  rig.feed(retry, h.from);
  Description d;
  ASSERT_EQ(decode_description(rig.reply_frame(), d), DecodeError::kNone);
  EXPECT_EQ(rig.reply_frame().header.seq, 2u);  // the rig's seq goes on
  EXPECT_TRUE(rig.s.armed);                     // a retry does not disarm
  EXPECT_EQ(rig.s.stats.sessions, 1);
  rig.feed(retry, h.from);  // the same datagram again: a replay
  EXPECT_TRUE(rig.reply.empty());
  EXPECT_EQ(rig.s.stats.refused_replay, 1);
}

TEST(RigSession, HellosAreAnsweredAtTheBucketsRate) {
  Rig rig;
  Host h(peer(0x0A000001, 40000), 1);
  long answers = 0;
  for (int i = 0; i < 100; ++i) {
    h.nonce = 1000 + i;
    rig.feed(h.hello(), h.from);
    answers += !rig.reply.empty();
  }
  EXPECT_EQ(answers, static_cast<long>(kHelloBurst));
  EXPECT_EQ(rig.s.stats.refused_rate, 100 - answers);
  rig.now += kSecond;  // one second: kHelloRate more
  answers = 0;
  for (int i = 0; i < 100; ++i) {
    h.nonce = 2000 + i;
    rig.feed(h.hello(), h.from);
    answers += !rig.reply.empty();
  }
  EXPECT_EQ(answers, static_cast<long>(kHelloBurst));  // refilled to the burst, not beyond
  rig.now += kSecond / 4;
  answers = 0;
  for (int i = 0; i < 100; ++i) {
    h.nonce = 3000 + i;
    rig.feed(h.hello(), h.from);
    answers += !rig.reply.empty();
  }
  EXPECT_EQ(answers, static_cast<long>(kHelloRate / 4));
}

TEST(RigSession, WatchdogPeriodsAreBounded) {
  Rig rig;
  Host h(peer(0x0A000001, 40000), 9);
  for (std::uint16_t w : {std::uint16_t{kMaxWatchdogPeriods + 1}, std::uint16_t{65535}}) {
    const std::vector<std::uint8_t> hello = h.hello({}, w);
    rig.feed(hello, h.from);
    Challenge c;
    ASSERT_EQ(decode_challenge(rig.reply_frame(), c), DecodeError::kNone);
    EXPECT_EQ(c.refusal, Refusal::kWatchdog) << w;
    EXPECT_LE(rig.reply.size(), hello.size());
  }
  rig.feed(h.hello({}, 0), h.from);  // 0 is malformed: no answer
  EXPECT_TRUE(rig.reply.empty());
  EXPECT_EQ(rig.s.stats.refused_watchdog, 2);
  EXPECT_FALSE(rig.s.open);
  EXPECT_TRUE(h.connect(rig, kMaxWatchdogPeriods));
  EXPECT_EQ(rig.s.watchdog_periods, kMaxWatchdogPeriods);
}

TEST(RigSession, ASeqMayNotJumpTheWindowSoNoneLocksTheHostOut) {
  Rig rig;
  Host h(peer(0x0A000001, 40000), 3);
  ASSERT_TRUE(h.connect(rig));
  ASSERT_TRUE(rig.feed(h.command(kCommandArm, 1.0), h.from));
  const std::uint32_t last = h.seq;
  EXPECT_FALSE(rig.feed(h.command(kCommandArm, 9.0, 0xffffffffu), h.from));
  EXPECT_FALSE(rig.feed(h.command(kCommandArm, 9.0, last + kSeqWindow + 1), h.from));
  EXPECT_EQ(rig.s.stats.refused_window, 2);
  EXPECT_EQ(rig.s.torque[0], 1.0);
  h.seq = last;
  EXPECT_TRUE(rig.feed(h.command(kCommandArm, 2.0), h.from));  // last + 1: still the host's
  EXPECT_TRUE(rig.feed(h.command(kCommandArm, 2.5, h.seq + kSeqWindow), h.from));  // within it
  EXPECT_EQ(rig.s.torque[0], 2.5);
  EXPECT_EQ(rig.s.last_command, last + 1 + kSeqWindow);
}

TEST(RigSession, EveryTorqueIsClampedToTheDescribedLimits) {
  Rig rig;
  Host h(peer(0x0A000001, 40000), 4);
  ASSERT_TRUE(h.connect(rig));
  EXPECT_TRUE(rig.feed(h.command(kCommandArm, 1e308), h.from));
  EXPECT_EQ(rig.s.torque[0], 20.0);
  EXPECT_TRUE(rig.s.armed);
  EXPECT_TRUE(rig.feed(h.command(kCommandArm, -std::numeric_limits<double>::max()), h.from));
  EXPECT_EQ(rig.s.torque[0], -20.0);
  EXPECT_TRUE(rig.feed(h.command(kCommandArm, 19.5), h.from));
  EXPECT_EQ(rig.s.torque[0], 19.5);
  EXPECT_EQ(rig.s.stats.commands_clamped, 2);
  // Infinite and NaN: a command fault, disarmed, no torque.
  for (double bad : {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_TRUE(rig.feed(h.command(kCommandArm, bad), h.from));
    EXPECT_TRUE(rig.s.command_fault);
    EXPECT_FALSE(rig.s.armed);
    EXPECT_EQ(rig.s.torque[0], 0.0);
    rig.feed(h.command(kCommandClear, 0.0), h.from);
    EXPECT_FALSE(rig.s.command_fault);
  }
}

TEST(RigSession, ASilentOwnersSessionLapsesAndItsWatchdogTrips) {
  Rig rig;
  Host h(peer(0x0A000001, 40000), 5), next(peer(0x0A000002, 40000), 6);
  ASSERT_TRUE(h.connect(rig, 10));
  ASSERT_TRUE(rig.feed(h.command(kCommandArm, 1.0), h.from));
  rig.periods(9);
  EXPECT_TRUE(rig.s.armed);
  rig.periods(1);
  EXPECT_FALSE(rig.s.armed);  // the 10th silent period
  EXPECT_TRUE(rig.s.watchdog);
  EXPECT_EQ(rig.s.stats.watchdog_trips, 1);
  // Still the owner's (10 periods are less than kSessionIdleNs): another host is busy…
  rig.feed(next.hello(), next.from);
  Challenge c;
  ASSERT_EQ(decode_challenge(rig.reply_frame(), c), DecodeError::kNone);
  EXPECT_EQ(c.refusal, Refusal::kBusy);
  // …until the owner has been silent for kSessionIdleNs.
  rig.periods(static_cast<int>(kSessionIdleNs / rig.config.description.period_ns));
  EXPECT_FALSE(rig.s.open);
  EXPECT_EQ(rig.s.stats.sessions_lapsed, 1);
  EXPECT_TRUE(next.connect(rig));
  EXPECT_TRUE(rig.s.host == next.from);
  EXPECT_TRUE(rig.s.watchdog);  // latches outlive sessions
  // The old owner's commands are another session's now.
  EXPECT_FALSE(rig.feed(h.command(kCommandArm, 1.0), h.from));
  EXPECT_EQ(rig.s.stats.refused_session, 1);
}

TEST(RigSession, CloseFreesTheRigAtOnce) {
  Rig rig;
  Host h(peer(0x0A000001, 40000), 5), next(peer(0x0A000001, 40001), 6);  // the same machine, a new socket
  ASSERT_TRUE(h.connect(rig));
  ASSERT_TRUE(rig.feed(h.command(kCommandArm, 1.0), h.from));
  ASSERT_TRUE(rig.feed(h.command(kCommandClose | kCommandArm, 1.0), h.from));
  EXPECT_FALSE(rig.s.open);
  EXPECT_FALSE(rig.s.armed);
  EXPECT_EQ(rig.s.torque[0], 0.0);
  EXPECT_TRUE(next.connect(rig));
}

}  // namespace test_rig_session
}  // namespace flexlab
