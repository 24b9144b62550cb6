// The rig protocol's encoder and decoder (version 2): the byte layout of
// docs/rig-protocol.md, checked byte by byte where the document fixes it; the MAC
// (HMAC-SHA-256 against RFC 4231's published vectors, through the function the packets
// use), and every refusal: any flipped bit, another key, another version.
#include "hardware/rig_protocol.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

namespace flexlab::rigproto {
namespace test_rig_protocol {

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::string hex(std::span<const std::uint8_t> b) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (std::uint8_t x : b) {
    s.push_back(d[x >> 4]);
    s.push_back(d[x & 15]);
  }
  return s;
}

RigKey key_of(std::uint8_t first) {
  RigKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(first + i);
  return k;
}

const RigKey kKey = key_of(1);

// RFC 4231, "Identifiers and Test Vectors for HMAC-SHA-224, -256, -384, and -512", §4.
TEST(RigProtocol, HmacSha256IsRfc4231s) {
  const std::vector<std::uint8_t> key1(20, 0x0b);
  EXPECT_EQ(hex(hmac_sha256(key1, bytes("Hi There"))),
            "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");  // test case 1
  EXPECT_EQ(hex(hmac_sha256(bytes("Jefe"), bytes("what do ya want for nothing?"))),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");  // test case 2
  const std::vector<std::uint8_t> key5(20, 0x0c);
  EXPECT_EQ(hex(hmac_sha256(key5, bytes("Test With Truncation"))).substr(0, 32),
            "a3b6167473100ee06e0c796c2955552b");  // test case 5: truncated to 128 bits, as our MAC
  const std::vector<std::uint8_t> key6(131, 0xaa);  // longer than SHA-256's block: hashed first
  EXPECT_EQ(hex(hmac_sha256(key6, bytes("Test Using Larger Than Block-Size Key - Hash Key First"))),
            "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54");  // test case 6
  // A packet's MAC is that HMAC under the 32-byte key, its first 16 bytes.
  const auto full = hmac_sha256(kKey.bytes, bytes("123456789"));
  const Mac mac = packet_mac(kKey, bytes("123456789"));
  EXPECT_EQ(hex(mac), hex(full).substr(0, 32));
}

TEST(RigProtocol, HeaderLayoutIsLittleEndianAsDocumented) {
  std::vector<std::uint8_t> out;
  encode_command(kKey, {PacketType::kCommand, 0x01020304, 0x0A0B0C0DA0B0C0D0ull, 7, 0x1122334455667788ull},
                 {kCommandArm, {1.5}}, out);
  ASSERT_EQ(out.size(), kHeaderBytes + 4 + 8 + kMacBytes);
  EXPECT_EQ(kHeaderBytes, 36u);
  EXPECT_EQ(std::string(out.begin(), out.begin() + 4), "FLXR");
  EXPECT_EQ(out[4], 2);  // version 2, little-endian
  EXPECT_EQ(out[5], 0);
  EXPECT_EQ(out[6], 4);  // COMMAND
  EXPECT_EQ(out[7], 0);
  EXPECT_EQ(out[8], 0x04);
  EXPECT_EQ(out[11], 0x01);
  EXPECT_EQ(out[12], 0xD0);  // session u64: the host's nonce A0B0C0D0 low, the rig's 0A0B0C0D high
  EXPECT_EQ(out[15], 0xA0);
  EXPECT_EQ(out[16], 0x0D);
  EXPECT_EQ(out[19], 0x0A);
  EXPECT_EQ(out[20], 7);  // seq
  EXPECT_EQ(out[24], 0x88);
  EXPECT_EQ(out[31], 0x11);
  EXPECT_EQ(out[32], 12);  // payload_len
  EXPECT_EQ(out[33], 0);
  EXPECT_EQ(out[36], 1);  // flags = ARM
  double tau;
  std::memcpy(&tau, out.data() + 40, 8);  // IEEE 754 binary64, little-endian on x86
  EXPECT_EQ(tau, 1.5);
  const Mac mac = packet_mac(kKey, {out.data(), out.size() - kMacBytes});
  EXPECT_TRUE(std::equal(mac.begin(), mac.end(), out.end() - kMacBytes));
  EXPECT_EQ(host_nonce(0x0A0B0C0DA0B0C0D0ull), 0xA0B0C0D0u);
  EXPECT_EQ(rig_nonce(0x0A0B0C0DA0B0C0D0ull), 0x0A0B0C0Du);
  EXPECT_EQ(session_id(0xA0B0C0D0u, 0x0A0B0C0Du), 0x0A0B0C0DA0B0C0D0ull);
}

TEST(RigProtocol, EveryTypeRoundTrips) {
  std::vector<std::uint8_t> out;
  const Header h{PacketType::kHello, 3, 99, 5, 123456789};

  Cookie cookie{};
  for (std::size_t i = 0; i < cookie.size(); ++i) cookie[i] = static_cast<std::uint8_t>(0xC0 + i);
  encode_hello(kKey, h, {2'000'000, 7, cookie}, out);
  EXPECT_EQ(out.size(), kHelloBytes);
  Frame f = decode_frame(kKey, out);
  ASSERT_EQ(f.error, DecodeError::kNone);
  EXPECT_EQ(f.header.type, PacketType::kHello);
  EXPECT_EQ(f.header.rig_id, 3u);
  EXPECT_EQ(f.header.session, 99u);
  EXPECT_EQ(f.header.seq, 5u);
  EXPECT_EQ(f.header.t_send_ns, 123456789u);
  Hello hello;
  ASSERT_EQ(decode_hello(f, hello), DecodeError::kNone);
  EXPECT_EQ(hello.period_ns, 2'000'000u);
  EXPECT_EQ(hello.watchdog_periods, 7);
  EXPECT_EQ(hello.cookie, cookie);

  encode_challenge(kKey, {PacketType::kChallenge, 3, 99, 0, 1}, {cookie, Refusal::kBusy}, out);
  EXPECT_EQ(out.size(), kChallengeBytes);
  EXPECT_LE(out.size(), kHelloBytes);  // an answer to an unproven HELLO amplifies nothing
  Challenge ch;
  ASSERT_EQ(decode_challenge(decode_frame(kKey, out), ch), DecodeError::kNone);
  EXPECT_EQ(ch.cookie, cookie);
  EXPECT_EQ(ch.refusal, Refusal::kBusy);
  EXPECT_EQ(decode_hello(decode_frame(kKey, out), hello), DecodeError::kType);

  Description d{Mechanism::kLShape, 1'000'000, 20,
                {{"q", "rad", -1.0, 4.0}, {"u25", "m", -INFINITY, INFINITY}},
                {{"tau", "N.m", -20, 20}}};
  encode_description(kKey, h, d, out);
  Description back;
  ASSERT_EQ(decode_description(decode_frame(kKey, out), back), DecodeError::kNone);
  ASSERT_EQ(back.sensors.size(), 2u);
  EXPECT_EQ(back.sensors[1].name, "u25");
  EXPECT_EQ(back.sensors[0].unit, "rad");
  EXPECT_EQ(back.sensors[0].max, 4.0);
  EXPECT_TRUE(std::isinf(back.sensors[1].min));
  EXPECT_EQ(back.actuators[0].name, "tau");
  EXPECT_EQ(back.actuators[0].min, -20);
  EXPECT_EQ(back.period_ns, 1'000'000u);

  Sensor s{42, 17, kStatusArmed | kStatusSaturated, {1.25, -3e-5}, {19.5}};
  encode_sensor(kKey, h, s, out);
  Sensor sb;
  ASSERT_EQ(decode_sensor(decode_frame(kKey, out), 2, 1, sb), DecodeError::kNone);
  EXPECT_EQ(sb.t_sample_ns, 42u);
  EXPECT_EQ(sb.command_seq, 17u);
  EXPECT_EQ(sb.status, s.status);
  EXPECT_EQ(sb.values, s.values);
  EXPECT_EQ(sb.applied, s.applied);
  // The counts come from the description: another count is a payload error.
  EXPECT_EQ(decode_sensor(decode_frame(kKey, out), 3, 1, sb), DecodeError::kPayload);
  Command c;
  EXPECT_EQ(decode_command(decode_frame(kKey, out), 1, c), DecodeError::kType);

  encode_command(kKey, h, {kCommandEstop | kCommandClose, {-2.5}}, out);
  ASSERT_EQ(decode_command(decode_frame(kKey, out), 1, c), DecodeError::kNone);
  EXPECT_EQ(c.flags, std::uint32_t{kCommandEstop | kCommandClose});
  EXPECT_EQ(c.torque, std::vector<double>{-2.5});
}

TEST(RigProtocol, AnyFlippedBitAndAnotherKeyAreRefused) {
  std::vector<std::uint8_t> out;
  encode_command(kKey, {PacketType::kCommand, 1, 2, 3, 4}, {kCommandArm, {1e308}}, out);
  ASSERT_EQ(decode_frame(kKey, out).error, DecodeError::kNone);
  for (std::size_t i = 0; i < out.size(); ++i) {  // every single flipped bit, anywhere, is caught
    for (int bit = 0; bit < 8; ++bit) {
      auto bad = out;
      bad[i] ^= static_cast<std::uint8_t>(1u << bit);
      const DecodeError e = decode_frame(kKey, bad).error;
      EXPECT_NE(e, DecodeError::kNone) << "byte " << i << " bit " << bit;
      // Past the fields checked before it (magic, version, payload_len), the MAC catches it.
      if ((i >= 6 && i < 32) || i >= 34) {
        EXPECT_EQ(e, DecodeError::kMac) << "byte " << i << " bit " << bit;
      }
    }
  }
  // The same packet under another key, and the all-zero key, is a forgery.
  EXPECT_EQ(decode_frame(key_of(2), out).error, DecodeError::kMac);
  EXPECT_EQ(decode_frame(insecure_rig_key(), out).error, DecodeError::kMac);
  // A forger who rewrites the fields cannot fix the MAC: here the torque, the MAC kept.
  auto forged = out;
  const double small = 1.0;
  std::memcpy(forged.data() + kHeaderBytes + 4, &small, 8);
  EXPECT_EQ(decode_frame(kKey, forged).error, DecodeError::kMac);

  auto shorter = out;
  shorter.pop_back();
  EXPECT_EQ(decode_frame(kKey, shorter).error, DecodeError::kShort);
  EXPECT_EQ(decode_frame(kKey, {out.data(), 10}).error, DecodeError::kShort);
  auto longer = out;
  longer.push_back(0);
  EXPECT_EQ(decode_frame(kKey, longer).error, DecodeError::kShort);
  auto magic = out;
  magic[0] = 'X';
  EXPECT_EQ(decode_frame(kKey, magic).error, DecodeError::kMagic);
  auto version = out;
  version[4] = 1;  // version 1 had a CRC, no MAC: refused, not misread
  EXPECT_EQ(decode_frame(kKey, version).error, DecodeError::kVersion);
}

TEST(RigProtocol, UnknownTypesAndBadPayloadsAreRefusedEvenWithAValidMac) {
  std::vector<std::uint8_t> out;
  encode_hello(kKey, {PacketType::kHello, 0, 1, 1, 0}, {1'000'000, 0, {}}, out);  // watchdog 0
  Hello h;
  EXPECT_EQ(decode_hello(decode_frame(kKey, out), h), DecodeError::kPayload);
  // A refusal code the protocol does not define.
  encode_challenge(kKey, {PacketType::kChallenge, 0, 1, 0, 0}, {{}, static_cast<Refusal>(9)}, out);
  Challenge c;
  EXPECT_EQ(decode_challenge(decode_frame(kKey, out), c), DecodeError::kPayload);
  // Type 6 under a valid MAC: the type is checked after the MAC, and refused.
  encode_challenge(kKey, {PacketType::kChallenge, 0, 1, 0, 0}, {}, out);
  out[6] = 6;
  out.resize(out.size() - kMacBytes);
  const Mac mac = packet_mac(kKey, out);
  out.insert(out.end(), mac.begin(), mac.end());
  EXPECT_EQ(decode_frame(kKey, out).error, DecodeError::kType);
}

TEST(RigProtocol, SequenceNumbersMayNotJumpTheWindow) {
  EXPECT_TRUE(seq_fresh(1, 0));
  EXPECT_TRUE(seq_fresh(kSeqWindow, 0));
  EXPECT_FALSE(seq_fresh(kSeqWindow + 1, 0));
  EXPECT_FALSE(seq_fresh(0xffffffffu, 5));  // the lock-out of version 1
  EXPECT_FALSE(seq_fresh(5, 5));            // a replay
  EXPECT_FALSE(seq_fresh(4, 5));            // reordered
  EXPECT_TRUE(seq_fresh(0xffffffffu, 0xffffffffu - 1));
}

TEST(RigProtocol, EncodersRefuseWhatDoesNotFit) {
  std::vector<std::uint8_t> out;
  Description d;
  d.sensors.push_back({"a_name_longer_than_16", "rad", 0, 1});
  EXPECT_THROW(encode_description(kKey, {}, d, out), std::invalid_argument);
  Sensor s;
  s.values.assign(kMaxChannels + 1, 0.0);
  EXPECT_THROW(encode_sensor(kKey, {}, s, out), std::invalid_argument);
}

TEST(RigProtocol, RandomNoncesAreNonZeroAndVary) {
  const std::uint32_t a = random_nonce(), b = random_nonce(), c = random_nonce();
  EXPECT_NE(a, 0u);
  EXPECT_FALSE(a == b && b == c);
}

TEST(RigProtocol, ParsesUdpUrls) {
  const UdpAddress a = parse_udp_url("udp://127.0.0.1:9000");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 9000);
  EXPECT_EQ(parse_udp_url("udp://rig.local:1").host, "rig.local");
  for (const char* bad : {"tcp://a:1", "udp://a", "udp://:9000", "udp://a:0", "udp://a:70000", "udp://a:9x"}) {
    EXPECT_THROW(parse_udp_url(bad), std::invalid_argument) << bad;
  }
}

}  // namespace test_rig_protocol
}  // namespace flexlab::rigproto
