// The MAVLink codec against the specification: CRC-16/MCRF4XX check value, CRC_EXTRA
// recomputed from each message's field list, wire offsets, zero trimming / extension,
// v1 input, and a streaming parser fed split reads, junk, bad checksums and unknown ids.
#include "plugins/mavlink/codec.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace kestrel::mavlink {
namespace {

std::uint16_t crc_of(const std::string& s, std::uint16_t crc = kCrcInit) {
  return crc_accumulate(reinterpret_cast<const std::uint8_t*>(s.data()), s.size(), crc);
}

TEST(MavlinkCrc, CheckValueOfMcrf4xx) {
  // The catalogue check value of CRC-16/MCRF4XX: crc("123456789") = 0x6F91.
  EXPECT_EQ(crc_of("123456789"), 0x6F91);
}

TEST(MavlinkCrc, TableDrivenEqualsBytewise) {
  std::mt19937 rng(5);
  std::vector<std::uint8_t> data(300);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng());
  for (std::size_t n = 0; n <= data.size(); n += 7) {
    std::uint16_t bytewise = kCrcInit;
    for (std::size_t i = 0; i < n; ++i) bytewise = crc_accumulate(data[i], bytewise);
    EXPECT_EQ(crc_accumulate(data.data(), n, kCrcInit), bytewise) << n;
  }
}

// CRC_EXTRA as the specification defines it: the CRC of "NAME " and, for each non-extension
// field in wire order, "type name " plus the array length byte for arrays, folded to 8 bits.
struct FieldDef {
  const char* type;
  const char* name;
  int array_length;  // 0: not an array
};
std::uint8_t crc_extra_of(const char* message, const std::vector<FieldDef>& fields) {
  std::uint16_t crc = crc_of(std::string(message) + " ");
  for (const FieldDef& f : fields) {
    crc = crc_of(std::string(f.type) + " ", crc);
    crc = crc_of(std::string(f.name) + " ", crc);
    if (f.array_length > 0) crc = crc_accumulate(static_cast<std::uint8_t>(f.array_length), crc);
  }
  return static_cast<std::uint8_t>((crc & 0xFF) ^ (crc >> 8));
}

TEST(MavlinkCodec, CrcExtraMatchesTheFieldLists) {
  // Wire order: fields sorted by type size (stable), extensions excluded.
  EXPECT_EQ(find_message(kHeartbeat)->crc_extra,
            crc_extra_of("HEARTBEAT", {{"uint32_t", "custom_mode", 0},
                                       {"uint8_t", "type", 0},
                                       {"uint8_t", "autopilot", 0},
                                       {"uint8_t", "base_mode", 0},
                                       {"uint8_t", "system_status", 0},
                                       {"uint8_t", "mavlink_version", 0}}));
  EXPECT_EQ(find_message(kAttitudeQuaternion)->crc_extra,
            crc_extra_of("ATTITUDE_QUATERNION", {{"uint32_t", "time_boot_ms", 0},
                                                 {"float", "q1", 0},
                                                 {"float", "q2", 0},
                                                 {"float", "q3", 0},
                                                 {"float", "q4", 0},
                                                 {"float", "rollspeed", 0},
                                                 {"float", "pitchspeed", 0},
                                                 {"float", "yawspeed", 0}}));
  EXPECT_EQ(find_message(kLocalPositionNed)->crc_extra,
            crc_extra_of("LOCAL_POSITION_NED", {{"uint32_t", "time_boot_ms", 0},
                                                {"float", "x", 0},
                                                {"float", "y", 0},
                                                {"float", "z", 0},
                                                {"float", "vx", 0},
                                                {"float", "vy", 0},
                                                {"float", "vz", 0}}));
  EXPECT_EQ(find_message(kCommandLong)->crc_extra,
            crc_extra_of("COMMAND_LONG", {{"float", "param1", 0},
                                          {"float", "param2", 0},
                                          {"float", "param3", 0},
                                          {"float", "param4", 0},
                                          {"float", "param5", 0},
                                          {"float", "param6", 0},
                                          {"float", "param7", 0},
                                          {"uint16_t", "command", 0},
                                          {"uint8_t", "target_system", 0},
                                          {"uint8_t", "target_component", 0},
                                          {"uint8_t", "confirmation", 0}}));
  EXPECT_EQ(find_message(kSetAttitudeTarget)->crc_extra,
            crc_extra_of("SET_ATTITUDE_TARGET", {{"uint32_t", "time_boot_ms", 0},
                                                 {"float", "q", 4},
                                                 {"float", "body_roll_rate", 0},
                                                 {"float", "body_pitch_rate", 0},
                                                 {"float", "body_yaw_rate", 0},
                                                 {"float", "thrust", 0},
                                                 {"uint8_t", "target_system", 0},
                                                 {"uint8_t", "target_component", 0},
                                                 {"uint8_t", "type_mask", 0}}));
  EXPECT_EQ(find_message(kSetPositionTargetLocalNed)->crc_extra,
            crc_extra_of("SET_POSITION_TARGET_LOCAL_NED", {{"uint32_t", "time_boot_ms", 0},
                                                           {"float", "x", 0},
                                                           {"float", "y", 0},
                                                           {"float", "z", 0},
                                                           {"float", "vx", 0},
                                                           {"float", "vy", 0},
                                                           {"float", "vz", 0},
                                                           {"float", "afx", 0},
                                                           {"float", "afy", 0},
                                                           {"float", "afz", 0},
                                                           {"float", "yaw", 0},
                                                           {"float", "yaw_rate", 0},
                                                           {"uint16_t", "type_mask", 0},
                                                           {"uint8_t", "target_system", 0},
                                                           {"uint8_t", "target_component", 0},
                                                           {"uint8_t", "coordinate_frame", 0}}));
  EXPECT_EQ(find_message(kOdometry)->crc_extra,
            crc_extra_of("ODOMETRY", {{"uint64_t", "time_usec", 0},
                                      {"float", "x", 0},
                                      {"float", "y", 0},
                                      {"float", "z", 0},
                                      {"float", "q", 4},
                                      {"float", "vx", 0},
                                      {"float", "vy", 0},
                                      {"float", "vz", 0},
                                      {"float", "rollspeed", 0},
                                      {"float", "pitchspeed", 0},
                                      {"float", "yawspeed", 0},
                                      {"float", "pose_covariance", 21},
                                      {"float", "velocity_covariance", 21},
                                      {"uint8_t", "frame_id", 0},
                                      {"uint8_t", "child_frame_id", 0}}));
}

TEST(MavlinkCodec, PayloadLengthsMatchTheTable) {
  std::uint8_t p[kMaxPayloadBytes];
  EXPECT_EQ(encode_payload(Heartbeat{}, p), find_message(kHeartbeat)->max_length);
  EXPECT_EQ(encode_payload(AttitudeQuaternion{}, p), find_message(kAttitudeQuaternion)->max_length);
  EXPECT_EQ(encode_payload(LocalPositionNed{}, p), find_message(kLocalPositionNed)->max_length);
  EXPECT_EQ(encode_payload(CommandLong{}, p), find_message(kCommandLong)->max_length);
  EXPECT_EQ(encode_payload(SetAttitudeTarget{}, p), find_message(kSetAttitudeTarget)->max_length);
  EXPECT_EQ(encode_payload(SetPositionTargetLocalNed{}, p),
            find_message(kSetPositionTargetLocalNed)->max_length);
  EXPECT_EQ(encode_payload(Odometry{}, p), find_message(kOdometry)->max_length);
}

TEST(MavlinkCodec, HeartbeatFrameByteForByte) {
  // Worked by hand from the specification: custom_mode first (4 bytes), then the uint8s.
  Heartbeat hb;
  hb.custom_mode = 0x01020304;
  hb.type = kMavTypeOnboardController;
  hb.autopilot = kMavAutopilotInvalid;
  hb.base_mode = 0;
  hb.system_status = kMavStateActive;
  hb.mavlink_version = 3;
  Encoder enc(42, 191);
  std::uint8_t buf[kMaxFrameBytes];
  const std::size_t n = enc.encode(hb, buf);
  ASSERT_EQ(n, 10u + 9u + 2u);
  const std::uint8_t header[] = {0xFD, 9, 0, 0, 0, 42, 191, 0, 0, 0};
  EXPECT_EQ(std::memcmp(buf, header, sizeof header), 0);
  const std::uint8_t payload[] = {0x04, 0x03, 0x02, 0x01, 18, 8, 0, 4, 3};
  EXPECT_EQ(std::memcmp(buf + 10, payload, sizeof payload), 0);
  std::uint16_t crc = crc_accumulate(buf + 1, 9 + 9, kCrcInit);
  crc = crc_accumulate(50, crc);
  EXPECT_EQ(buf[19], crc & 0xFF);
  EXPECT_EQ(buf[20], crc >> 8);
  EXPECT_EQ(enc.next_seq(), 1);  // the sequence number counts frames
  enc.encode(hb, buf);
  EXPECT_EQ(buf[4], 1);
}

std::vector<Frame> parse_all(Parser& parser, const std::vector<std::uint8_t>& bytes,
                             std::size_t chunk) {
  std::vector<Frame> frames;
  for (std::size_t i = 0; i < bytes.size(); i += chunk) {
    const std::size_t n = std::min(chunk, bytes.size() - i);
    parser.feed(bytes.data() + i, n, [&](const Frame& f) { frames.push_back(f); });
  }
  return frames;
}

template <typename T>
std::vector<std::uint8_t> frame_of(const T& m, Encoder& enc) {
  std::uint8_t buf[kMaxFrameBytes];
  const std::size_t n = enc.encode(m, buf);
  return std::vector<std::uint8_t>(buf, buf + n);
}

TEST(MavlinkCodec, ZeroTrimmedOnTheWireAndZeroExtendedOnDecode) {
  Encoder enc(1, 1);
  Odometry o;  // covariances and the extensions are zero: trimmed
  o.time_usec = 123456789012345ull;
  o.x = 1.5f;
  o.vz = -2.25f;
  o.frame_id = kMavFrameLocalNed;
  o.child_frame_id = kMavFrameBodyFrd;
  const auto bytes = frame_of(o, enc);
  EXPECT_EQ(bytes[1], 230u);  // child_frame_id at 229 is the last non-zero byte
  Parser parser;
  const auto frames = parse_all(parser, bytes, bytes.size());
  ASSERT_EQ(frames.size(), 1u);
  Odometry d;
  d.reset_counter = 7;  // must be overwritten by the zero-extension
  ASSERT_TRUE(decode(frames[0], d));
  EXPECT_EQ(d.time_usec, o.time_usec);
  EXPECT_EQ(d.x, 1.5f);
  EXPECT_EQ(d.vz, -2.25f);
  EXPECT_EQ(d.child_frame_id, kMavFrameBodyFrd);
  EXPECT_EQ(d.reset_counter, 0);
  EXPECT_EQ(d.quality, 0);

  // An all-zero payload still sends its first byte.
  const auto empty = frame_of(LocalPositionNed{}, enc);
  EXPECT_EQ(empty[1], 1u);
  EXPECT_EQ(empty.size(), 10u + 1u + 2u);
}

TEST(MavlinkCodec, EveryMessageRoundTrips) {
  Encoder enc(7, 8);
  std::vector<std::uint8_t> stream;
  SetPositionTargetLocalNed sp;
  sp.time_boot_ms = 99;
  sp.x = 1;
  sp.y = -2;
  sp.z = -3;
  sp.vx = 4;
  sp.afz = -0.5f;
  sp.yaw = 1.25f;
  sp.type_mask = kIgnoreYawRate;
  sp.target_system = 1;
  sp.target_component = 1;
  SetAttitudeTarget at;
  at.q = {0.5f, 0.5f, -0.5f, 0.5f};
  at.thrust = 0.42f;
  at.type_mask = 7;
  at.thrust_body = {0, 0, -0.42f};
  CommandLong cl;
  cl.command = kMavCmdDoSetMode;
  cl.param1 = 1;
  cl.param2 = 6;
  cl.confirmation = 2;
  AttitudeQuaternion aq;
  aq.q1 = 0.9f;
  aq.q4 = 0.1f;
  aq.yawspeed = 0.3f;
  aq.repr_offset_q = {1, 0, 0, 0};
  for (const auto& f : {frame_of(sp, enc), frame_of(at, enc), frame_of(cl, enc), frame_of(aq, enc)})
    stream.insert(stream.end(), f.begin(), f.end());
  Parser parser;
  const auto frames = parse_all(parser, stream, 3);
  ASSERT_EQ(frames.size(), 4u);
  SetPositionTargetLocalNed sp2;
  ASSERT_TRUE(decode(frames[0], sp2));
  EXPECT_EQ(sp2.time_boot_ms, 99u);
  EXPECT_EQ(sp2.y, -2.0f);
  EXPECT_EQ(sp2.afz, -0.5f);
  EXPECT_EQ(sp2.yaw, 1.25f);
  EXPECT_EQ(sp2.type_mask, kIgnoreYawRate);
  EXPECT_EQ(sp2.coordinate_frame, kMavFrameLocalNed);
  SetAttitudeTarget at2;
  ASSERT_TRUE(decode(frames[1], at2));
  EXPECT_EQ(at2.q, at.q);
  EXPECT_EQ(at2.thrust, 0.42f);
  EXPECT_EQ(at2.thrust_body[2], -0.42f);
  CommandLong cl2;
  ASSERT_TRUE(decode(frames[2], cl2));
  EXPECT_EQ(cl2.command, kMavCmdDoSetMode);
  EXPECT_EQ(cl2.param2, 6.0f);
  EXPECT_EQ(cl2.confirmation, 2);
  AttitudeQuaternion aq2;
  ASSERT_TRUE(decode(frames[3], aq2));
  EXPECT_EQ(aq2.q1, 0.9f);
  EXPECT_EQ(aq2.repr_offset_q[0], 1.0f);
  EXPECT_FALSE(decode(frames[3], cl2));  // wrong id
  EXPECT_EQ(frames[0].seq, 0);
  EXPECT_EQ(frames[3].seq, 3);
  EXPECT_EQ(frames[3].sysid, 7);
  EXPECT_EQ(frames[3].compid, 8);
}

TEST(MavlinkCodec, V1FramesAreAccepted) {
  Heartbeat hb;
  hb.type = kMavTypeQuadrotor;
  hb.autopilot = kMavAutopilotPx4;
  hb.base_mode = kMavModeFlagSafetyArmed;
  hb.custom_mode = 6 << 16;
  std::uint8_t payload[kMaxPayloadBytes];
  const std::size_t len = encode_payload(hb, payload);
  std::uint8_t buf[kMaxFrameBytes];
  const std::size_t n = frame_v1(kHeartbeat, payload, len, 5, 1, 1, buf);
  EXPECT_EQ(n, 6u + 9u + 2u);
  Parser parser;
  std::vector<Frame> frames = parse_all(parser, std::vector<std::uint8_t>(buf, buf + n), 1);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].version, 1);
  EXPECT_EQ(frames[0].seq, 5);
  Heartbeat d;
  ASSERT_TRUE(decode(frames[0], d));
  EXPECT_EQ(d.custom_mode, 6u << 16);
  EXPECT_EQ(d.base_mode, kMavModeFlagSafetyArmed);
}

TEST(MavlinkParser, SplitReadsJunkBadCrcAndUnknownIds) {
  Encoder enc(1, 1);
  std::mt19937 rng(3);
  std::vector<std::uint8_t> stream;
  std::vector<float> sent_x;
  std::uniform_int_distribution<int> byte(0, 255);
  int corrupted = 0, unknown = 0;
  for (int i = 0; i < 200; ++i) {
    // junk, sometimes with start bytes in it
    const int junk = i % 7;
    for (int j = 0; j < junk; ++j)
      stream.push_back(j == 0 && i % 3 == 0 ? kStxV2 : static_cast<std::uint8_t>(byte(rng)));
    LocalPositionNed lp;
    lp.time_boot_ms = static_cast<std::uint32_t>(i);
    lp.x = static_cast<float>(i) * 0.5f + 0.25f;
    auto f = frame_of(lp, enc);
    if (i % 11 == 5) {  // a flipped payload bit: dropped, counted
      f[12] ^= 0x10;
      ++corrupted;
    } else if (i % 13 == 6) {  // a well-formed frame of a message we do not know
      std::uint8_t p[4] = {1, 2, 3, 4};
      std::uint8_t buf[kMaxFrameBytes];
      const std::size_t n = frame_v2(24, p, 4, 0, 1, 1, buf);  // GPS_RAW_INT
      f.assign(buf, buf + n);
      ++unknown;
    } else {
      sent_x.push_back(lp.x);
    }
    stream.insert(stream.end(), f.begin(), f.end());
  }
  // The stream goes on: a start byte in the last junk may declare a frame longer than what
  // follows; the parser waits for its bytes, rejects it, and then finds the last frames.
  stream.insert(stream.end(), kMaxFrameBytes, 0);
  for (std::size_t chunk : {std::size_t{1}, std::size_t{2}, std::size_t{5}, std::size_t{64},
                            std::size_t{1000}, stream.size()}) {
    Parser parser;
    const auto frames = parse_all(parser, stream, chunk);
    ASSERT_EQ(frames.size(), sent_x.size()) << "chunk " << chunk;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      LocalPositionNed d;
      ASSERT_TRUE(decode(frames[i], d));
      EXPECT_EQ(d.x, sent_x[i]);
    }
    EXPECT_EQ(parser.counters().frames, sent_x.size());
    EXPECT_GE(parser.counters().bad_crc, static_cast<std::uint64_t>(corrupted));
    EXPECT_GE(parser.counters().unknown, static_cast<std::uint64_t>(unknown));
    EXPECT_GT(parser.counters().junk_bytes, 0u);
  }
}

TEST(MavlinkParser, TruncatedFrameThenGoodFrame) {
  // A frame cut short (the sender died mid-frame) followed by good ones: every good one
  // is found once the parser has rejected the truncated one.
  Encoder enc(1, 1);
  Odometry o;
  o.x = 3;
  auto cut = frame_of(o, enc);
  cut.resize(cut.size() / 2);
  std::vector<std::uint8_t> stream = cut;
  for (int i = 0; i < 3; ++i) {
    o.x = static_cast<float>(10 + i);
    const auto f = frame_of(o, enc);
    stream.insert(stream.end(), f.begin(), f.end());
  }
  Parser parser;
  const auto frames = parse_all(parser, stream, 17);
  ASSERT_EQ(frames.size(), 3u);  // none lost behind the cut frame's declared length
  Odometry d;
  ASSERT_TRUE(decode(frames.front(), d));
  EXPECT_EQ(d.x, 10.0f);
  ASSERT_TRUE(decode(frames.back(), d));
  EXPECT_EQ(d.x, 12.0f);
  EXPECT_GE(parser.counters().bad_crc, 1u);
}

TEST(MavlinkParser, SignedFramesAndUnsupportedFlags) {
  Encoder enc(1, 1);
  auto f = frame_of(Heartbeat{}, enc);
  // Signed: flag set, 13 signature bytes after the checksum (the checksum covers the flag).
  auto signed_frame = f;
  signed_frame[2] = kIncompatSigned;
  std::uint16_t crc = crc_accumulate(signed_frame.data() + 1, 9 + signed_frame[1], kCrcInit);
  crc = crc_accumulate(50, crc);
  signed_frame[signed_frame.size() - 2] = crc & 0xFF;
  signed_frame[signed_frame.size() - 1] = crc >> 8;
  signed_frame.insert(signed_frame.end(), 13, 0xAB);
  auto bad_flags = signed_frame;
  bad_flags[2] = 0x02;
  std::vector<std::uint8_t> stream = signed_frame;
  stream.insert(stream.end(), bad_flags.begin(), bad_flags.end());
  stream.insert(stream.end(), f.begin(), f.end());
  Parser parser;
  const auto frames = parse_all(parser, stream, 4);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].incompat_flags, kIncompatSigned);
  EXPECT_GE(parser.counters().incompatible, 1u);
}

}  // namespace
}  // namespace kestrel::mavlink
