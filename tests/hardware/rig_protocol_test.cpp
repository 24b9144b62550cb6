// The rig protocol's encoder and decoder: the byte layout of docs/rig-protocol.md,
// checked byte by byte where the document fixes it, and every refusal.
#include "hardware/rig_protocol.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

namespace flexlab::rigproto {
namespace {

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(RigProtocol, Crc32IsZlibs) {
  // The standard check value of CRC-32/ISO-HDLC (zlib's crc32).
  EXPECT_EQ(crc32(bytes("123456789")), 0xCBF43926u);
  EXPECT_EQ(crc32(bytes("")), 0u);
}

TEST(RigProtocol, HeaderLayoutIsLittleEndianAsDocumented) {
  std::vector<std::uint8_t> out;
  encode_command({PacketType::kCommand, 0x01020304, 0xA0B0C0D0, 7, 0x1122334455667788ull},
                 {kCommandArm, {1.5}}, out);
  ASSERT_EQ(out.size(), kHeaderBytes + 4 + 8 + kCrcBytes);
  EXPECT_EQ(std::string(out.begin(), out.begin() + 4), "FLXR");
  EXPECT_EQ(out[4], 1);  // version 1, little-endian
  EXPECT_EQ(out[5], 0);
  EXPECT_EQ(out[6], 4);  // COMMAND
  EXPECT_EQ(out[8], 0x04);
  EXPECT_EQ(out[11], 0x01);
  EXPECT_EQ(out[12], 0xD0);
  EXPECT_EQ(out[16], 7);
  EXPECT_EQ(out[20], 0x88);
  EXPECT_EQ(out[27], 0x11);
  EXPECT_EQ(out[28], 12);  // payload_len
  EXPECT_EQ(out[32], 1);   // flags = ARM
  double tau;
  std::memcpy(&tau, out.data() + 36, 8);  // IEEE 754 binary64, little-endian on x86
  EXPECT_EQ(tau, 1.5);
  const std::uint32_t crc = crc32({out.data(), out.size() - 4});
  EXPECT_EQ(out[out.size() - 4], crc & 0xFF);
  EXPECT_EQ(out[out.size() - 1], crc >> 24);
}

TEST(RigProtocol, EveryTypeRoundTrips) {
  std::vector<std::uint8_t> out;
  const Header h{PacketType::kHello, 3, 99, 5, 123456789};

  encode_hello(h, {2'000'000, 7}, out);
  Frame f = decode_frame(out);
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

  Description d{Mechanism::kLShape, 1'000'000, 20,
                {{"q", "rad", -1.0, 4.0}, {"u25", "m", -INFINITY, INFINITY}},
                {{"tau", "N.m", -20, 20}}};
  encode_description(h, d, out);
  Description back;
  ASSERT_EQ(decode_description(decode_frame(out), back), DecodeError::kNone);
  ASSERT_EQ(back.sensors.size(), 2u);
  EXPECT_EQ(back.sensors[1].name, "u25");
  EXPECT_EQ(back.sensors[0].unit, "rad");
  EXPECT_EQ(back.sensors[0].max, 4.0);
  EXPECT_TRUE(std::isinf(back.sensors[1].min));
  EXPECT_EQ(back.actuators[0].name, "tau");
  EXPECT_EQ(back.actuators[0].min, -20);
  EXPECT_EQ(back.period_ns, 1'000'000u);

  Sensor s{42, 17, kStatusArmed | kStatusSaturated, {1.25, -3e-5}, {19.5}};
  encode_sensor(h, s, out);
  Sensor sb;
  ASSERT_EQ(decode_sensor(decode_frame(out), 2, 1, sb), DecodeError::kNone);
  EXPECT_EQ(sb.t_sample_ns, 42u);
  EXPECT_EQ(sb.command_seq, 17u);
  EXPECT_EQ(sb.status, s.status);
  EXPECT_EQ(sb.values, s.values);
  EXPECT_EQ(sb.applied, s.applied);
  // The counts come from the description: another count is a payload error.
  EXPECT_EQ(decode_sensor(decode_frame(out), 3, 1, sb), DecodeError::kPayload);
  Command c;
  EXPECT_EQ(decode_command(decode_frame(out), 1, c), DecodeError::kType);
}

TEST(RigProtocol, RefusesWhatIsNotAValidPacket) {
  std::vector<std::uint8_t> out;
  encode_command({PacketType::kCommand, 1, 2, 3, 4}, {0, {0.0}}, out);
  ASSERT_EQ(decode_frame(out).error, DecodeError::kNone);
  for (std::size_t i = 0; i < out.size(); ++i) {  // every single flipped bit is caught
    auto bad = out;
    bad[i] ^= 0x10;
    EXPECT_NE(decode_frame(bad).error, DecodeError::kNone) << "byte " << i;
  }
  auto shorter = out;
  shorter.pop_back();
  EXPECT_EQ(decode_frame(shorter).error, DecodeError::kShort);
  EXPECT_EQ(decode_frame({out.data(), 10}).error, DecodeError::kShort);
  auto longer = out;
  longer.push_back(0);
  EXPECT_EQ(decode_frame(longer).error, DecodeError::kShort);
  auto magic = out;
  magic[0] = 'X';
  EXPECT_EQ(decode_frame(magic).error, DecodeError::kMagic);
  auto version = out;
  version[4] = 2;
  EXPECT_EQ(decode_frame(version).error, DecodeError::kVersion);
}

TEST(RigProtocol, EncodersRefuseWhatDoesNotFit) {
  std::vector<std::uint8_t> out;
  Description d;
  d.sensors.push_back({"a_name_longer_than_16", "rad", 0, 1});
  EXPECT_THROW(encode_description({}, d, out), std::invalid_argument);
  Sensor s;
  s.values.assign(kMaxChannels + 1, 0.0);
  EXPECT_THROW(encode_sensor({}, s, out), std::invalid_argument);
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

}  // namespace
}  // namespace flexlab::rigproto
