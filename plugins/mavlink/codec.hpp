#pragma once
// A MAVLink 2 codec of our own, written from the MAVLink specification (serialization,
// message definitions of common.xml / minimal.xml). No Debian package carries a MAVLink
// library; node-mavlink checks this one in tests/plugins/mavlink/.
//
// Wire format (little-endian):
//   v2: 0xFD len incompat compat seq sysid compid msgid(3) payload[len] crc(2) [signature(13)]
//   v1: 0xFE len seq sysid compid msgid(1) payload[len] crc(2)
// crc = CRC-16/MCRF4XX (X.25: poly 0x1021 reflected, init 0xFFFF) over every byte after the
// start byte up to the payload's end, then the message's CRC_EXTRA byte (a hash of its
// definition, so two ends with different definitions reject each other's frames).
// Payload fields are sent sorted by type size (8-byte first, stable), extension fields
// after them in definition order. v2 senders trim trailing zero bytes of the payload (never
// the first byte); receivers zero-extend a short payload to the message's full length, so
// a v2 frame from an older definition (no extensions) decodes with them zero.
//
//   Encoder enc(/*sysid=*/1, /*compid=*/191);
//   std::uint8_t buf[kMaxFrameBytes];
//   std::size_t n = enc.encode(heartbeat, buf);        // one frame, seq incremented
//
//   Parser parser;
//   parser.feed(bytes, count, [&](const Frame& f) {     // any split, junk in between
//     Odometry o; if (decode(f, o)) use(o);
//   });
//
// Unknown message ids, bad checksums, unsupported incompatibility flags and junk bytes are
// skipped and counted (ParserCounters); after a bad frame the parser resumes scanning at
// the byte after its start byte, so a valid frame hidden behind junk is never lost.
// Signed frames are accepted and their signature skipped (not verified).
// No allocation anywhere: fixed buffers, the callback is a template parameter.
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace kestrel::mavlink {

static_assert(std::endian::native == std::endian::little,
              "the codec copies little-endian fields with memcpy");

constexpr std::uint8_t kStxV2 = 0xFD;
constexpr std::uint8_t kStxV1 = 0xFE;
constexpr std::size_t kMaxPayloadBytes = 255;
constexpr std::size_t kV2HeaderBytes = 10;  // including the start byte
constexpr std::size_t kV1HeaderBytes = 6;
constexpr std::size_t kChecksumBytes = 2;
constexpr std::size_t kSignatureBytes = 13;
constexpr std::size_t kMaxFrameBytes =
    kV2HeaderBytes + kMaxPayloadBytes + kChecksumBytes + kSignatureBytes;
constexpr std::uint8_t kIncompatSigned = 0x01;

// ---- CRC-16/MCRF4XX -------------------------------------------------------------------
constexpr std::uint16_t kCrcInit = 0xFFFF;
constexpr std::uint16_t crc_accumulate(std::uint8_t byte, std::uint16_t crc) {
  std::uint8_t tmp = byte ^ static_cast<std::uint8_t>(crc & 0xFF);
  tmp ^= static_cast<std::uint8_t>(tmp << 4);
  return static_cast<std::uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
}
// Many bytes at once: slice-by-4 tables (the same CRC, four table lookups per four bytes).
std::uint16_t crc_accumulate(const std::uint8_t* data, std::size_t n, std::uint16_t crc);

// ---- message ids and enum values we use ------------------------------------------------
enum MessageId : std::uint32_t {
  kHeartbeat = 0,
  kAttitudeQuaternion = 31,
  kLocalPositionNed = 32,
  kCommandLong = 76,
  kSetAttitudeTarget = 82,
  kSetPositionTargetLocalNed = 84,
  kOdometry = 331,
};

constexpr std::uint8_t kMavTypeQuadrotor = 2;
constexpr std::uint8_t kMavTypeOnboardController = 18;
constexpr std::uint8_t kMavAutopilotInvalid = 8;
constexpr std::uint8_t kMavAutopilotPx4 = 12;
constexpr std::uint8_t kMavModeFlagSafetyArmed = 0x80;
constexpr std::uint8_t kMavModeFlagCustomModeEnabled = 0x01;
constexpr std::uint8_t kMavStateActive = 4;
constexpr std::uint8_t kMavFrameLocalNed = 1;
constexpr std::uint8_t kMavFrameBodyFrd = 12;
constexpr std::uint8_t kMavFrameLocalFrd = 20;
constexpr std::uint16_t kMavCmdDoSetMode = 176;
constexpr std::uint8_t kMavCompIdOnboardComputer = 191;
constexpr std::uint8_t kMavCompIdAutopilot1 = 1;

// ---- messages (field names as in the definitions; units in the comments) ---------------
// Each message lists its fields once, in `fields(m, v)`: in wire order (sorted by type
// size, 8-byte first, stable; the extension fields last, after v.extensions()). Encoding,
// decoding and the payload lengths (MessageInfo) are all made from that one list, so they
// cannot disagree. A visitor is called as v(field) for each field in turn.
struct Heartbeat {  // 0
  std::uint32_t custom_mode = 0;
  std::uint8_t type = 0;       // MAV_TYPE
  std::uint8_t autopilot = 0;  // MAV_AUTOPILOT
  std::uint8_t base_mode = 0;  // MAV_MODE_FLAG bits
  std::uint8_t system_status = 0;
  std::uint8_t mavlink_version = 3;
  template <typename Self, typename V>
  static constexpr void fields(Self& m, V& v) {
    v(m.custom_mode);
    v(m.type);
    v(m.autopilot);
    v(m.base_mode);
    v(m.system_status);
    v(m.mavlink_version);
  }
};

struct AttitudeQuaternion {  // 31
  std::uint32_t time_boot_ms = 0;
  float q1 = 1, q2 = 0, q3 = 0, q4 = 0;               // w x y z, body FRD -> local NED
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;  // rad/s, body FRD
  std::array<float, 4> repr_offset_q{};               // extension
  template <typename Self, typename V>
  static constexpr void fields(Self& m, V& v) {
    v(m.time_boot_ms);
    v(m.q1);
    v(m.q2);
    v(m.q3);
    v(m.q4);
    v(m.rollspeed);
    v(m.pitchspeed);
    v(m.yawspeed);
    v.extensions();
    v(m.repr_offset_q);
  }
};

struct LocalPositionNed {  // 32
  std::uint32_t time_boot_ms = 0;
  float x = 0, y = 0, z = 0;     // m, local NED
  float vx = 0, vy = 0, vz = 0;  // m/s, local NED
  template <typename Self, typename V>
  static constexpr void fields(Self& m, V& v) {
    v(m.time_boot_ms);
    v(m.x);
    v(m.y);
    v(m.z);
    v(m.vx);
    v(m.vy);
    v(m.vz);
  }
};

struct CommandLong {  // 76
  float param1 = 0, param2 = 0, param3 = 0, param4 = 0, param5 = 0, param6 = 0, param7 = 0;
  std::uint16_t command = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint8_t confirmation = 0;
  template <typename Self, typename V>
  static constexpr void fields(Self& m, V& v) {
    v(m.param1);
    v(m.param2);
    v(m.param3);
    v(m.param4);
    v(m.param5);
    v(m.param6);
    v(m.param7);
    v(m.command);
    v(m.target_system);
    v(m.target_component);
    v(m.confirmation);
  }
};

struct SetAttitudeTarget {  // 82
  std::uint32_t time_boot_ms = 0;
  std::array<float, 4> q{1, 0, 0, 0};  // w x y z, body FRD -> local NED
  float body_roll_rate = 0, body_pitch_rate = 0, body_yaw_rate = 0;  // rad/s
  float thrust = 0;                                                  // normalized 0..1
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint8_t type_mask = 0;          // bit 0/1/2: ignore body roll/pitch/yaw rate
  std::array<float, 3> thrust_body{};  // extension
  template <typename Self, typename V>
  static constexpr void fields(Self& m, V& v) {
    v(m.time_boot_ms);
    v(m.q);
    v(m.body_roll_rate);
    v(m.body_pitch_rate);
    v(m.body_yaw_rate);
    v(m.thrust);
    v(m.target_system);
    v(m.target_component);
    v(m.type_mask);
    v.extensions();
    v(m.thrust_body);
  }
};

struct SetPositionTargetLocalNed {  // 84
  std::uint32_t time_boot_ms = 0;
  float x = 0, y = 0, z = 0;        // m
  float vx = 0, vy = 0, vz = 0;     // m/s
  float afx = 0, afy = 0, afz = 0;  // m/s^2
  float yaw = 0;                    // rad
  float yaw_rate = 0;               // rad/s
  std::uint16_t type_mask = 0;      // POSITION_TARGET_TYPEMASK: a set bit ignores that field
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint8_t coordinate_frame = kMavFrameLocalNed;
  template <typename Self, typename V>
  static constexpr void fields(Self& m, V& v) {
    v(m.time_boot_ms);
    v(m.x);
    v(m.y);
    v(m.z);
    v(m.vx);
    v(m.vy);
    v(m.vz);
    v(m.afx);
    v(m.afy);
    v(m.afz);
    v(m.yaw);
    v(m.yaw_rate);
    v(m.type_mask);
    v(m.target_system);
    v(m.target_component);
    v(m.coordinate_frame);
  }
};
// POSITION_TARGET_TYPEMASK bits.
constexpr std::uint16_t kIgnorePosition = 0x0007;
constexpr std::uint16_t kIgnoreVelocity = 0x0038;
constexpr std::uint16_t kIgnoreAcceleration = 0x01C0;
constexpr std::uint16_t kIgnoreYaw = 0x0400;
constexpr std::uint16_t kIgnoreYawRate = 0x0800;

struct Odometry {  // 331
  std::uint64_t time_usec = 0;
  float x = 0, y = 0, z = 0;                          // m, in frame_id
  std::array<float, 4> q{1, 0, 0, 0};                 // w x y z
  float vx = 0, vy = 0, vz = 0;                       // m/s, in child_frame_id
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;  // rad/s, body
  std::array<float, 21> pose_covariance{};
  std::array<float, 21> velocity_covariance{};
  std::uint8_t frame_id = kMavFrameLocalNed;
  std::uint8_t child_frame_id = kMavFrameBodyFrd;
  std::uint8_t reset_counter = 0;   // extension
  std::uint8_t estimator_type = 0;  // extension
  std::int8_t quality = 0;          // extension, %
  template <typename Self, typename V>
  static constexpr void fields(Self& m, V& v) {
    v(m.time_usec);
    v(m.x);
    v(m.y);
    v(m.z);
    v(m.q);
    v(m.vx);
    v(m.vy);
    v(m.vz);
    v(m.rollspeed);
    v(m.pitchspeed);
    v(m.yawspeed);
    v(m.pose_covariance);
    v(m.velocity_covariance);
    v(m.frame_id);
    v(m.child_frame_id);
    v.extensions();
    v(m.reset_counter);
    v(m.estimator_type);
    v(m.quality);
  }
};

// A message's payload lengths from its fields(): without and with the extension fields.
struct PayloadLengths {
  std::size_t min = 0;
  std::size_t max = 0;
};
// The visitor payload_lengths() runs over a message's fields.
struct FieldCounter {
  std::size_t bytes = 0, before_extensions = 0;
  bool extended = false;
  template <typename T>
  constexpr void operator()(const T&) {
    bytes += sizeof(T);
  }
  constexpr void extensions() {
    before_extensions = bytes;
    extended = true;
  }
};
template <typename M>
constexpr PayloadLengths payload_lengths() {
  FieldCounter count;
  const M m{};
  M::fields(m, count);
  return {count.extended ? count.before_extensions : count.bytes, count.bytes};
}

// What the codec knows of a message: its id, CRC_EXTRA and payload lengths (without and
// with the extension fields).
struct MessageInfo {
  std::uint32_t id;
  const char* name;
  std::uint8_t crc_extra;
  std::uint8_t min_length;
  std::uint8_t max_length;
};
// nullptr for an id the codec does not know.
const MessageInfo* find_message(std::uint32_t id);
// Every message the codec knows (for tests and the docs).
const MessageInfo* known_messages(std::size_t& count);

// A frame as received: header fields and the payload zero-extended to 255 bytes.
struct Frame {
  std::uint8_t version = 2;  // 1 or 2
  std::uint8_t incompat_flags = 0;
  std::uint8_t compat_flags = 0;
  std::uint8_t seq = 0;
  std::uint8_t sysid = 0;
  std::uint8_t compid = 0;
  std::uint32_t msgid = 0;
  std::uint8_t length = 0;  // payload bytes on the wire
  std::array<std::uint8_t, kMaxPayloadBytes> payload{};
};

// Payload (de)serialization, both from the message's fields(): encode_payload writes the
// full (untrimmed) payload and returns its length; decode reads a received frame (false
// when the id differs).
std::size_t encode_payload(const Heartbeat& m, std::uint8_t* p);
std::size_t encode_payload(const AttitudeQuaternion& m, std::uint8_t* p);
std::size_t encode_payload(const LocalPositionNed& m, std::uint8_t* p);
std::size_t encode_payload(const CommandLong& m, std::uint8_t* p);
std::size_t encode_payload(const SetAttitudeTarget& m, std::uint8_t* p);
std::size_t encode_payload(const SetPositionTargetLocalNed& m, std::uint8_t* p);
std::size_t encode_payload(const Odometry& m, std::uint8_t* p);
bool decode(const Frame& f, Heartbeat& m);
bool decode(const Frame& f, AttitudeQuaternion& m);
bool decode(const Frame& f, LocalPositionNed& m);
bool decode(const Frame& f, CommandLong& m);
bool decode(const Frame& f, SetAttitudeTarget& m);
bool decode(const Frame& f, SetPositionTargetLocalNed& m);
bool decode(const Frame& f, Odometry& m);

template <typename T>
constexpr std::uint32_t message_id();
template <>
constexpr std::uint32_t message_id<Heartbeat>() {
  return kHeartbeat;
}
template <>
constexpr std::uint32_t message_id<AttitudeQuaternion>() {
  return kAttitudeQuaternion;
}
template <>
constexpr std::uint32_t message_id<LocalPositionNed>() {
  return kLocalPositionNed;
}
template <>
constexpr std::uint32_t message_id<CommandLong>() {
  return kCommandLong;
}
template <>
constexpr std::uint32_t message_id<SetAttitudeTarget>() {
  return kSetAttitudeTarget;
}
template <>
constexpr std::uint32_t message_id<SetPositionTargetLocalNed>() {
  return kSetPositionTargetLocalNed;
}
template <>
constexpr std::uint32_t message_id<Odometry>() {
  return kOdometry;
}

// Frames a payload: v2 with the payload zero-trimmed. Returns the frame length.
std::size_t frame_v2(std::uint32_t msgid, const std::uint8_t* payload, std::size_t length,
                     std::uint8_t seq, std::uint8_t sysid, std::uint8_t compid, std::uint8_t* out);
// Frames a payload as v1 (msgid < 256, payload not trimmed), for tests of the v1 input path.
std::size_t frame_v1(std::uint32_t msgid, const std::uint8_t* payload, std::size_t length,
                     std::uint8_t seq, std::uint8_t sysid, std::uint8_t compid, std::uint8_t* out);

// Encodes messages as one MAVLink 2 system/component, counting the sequence number.
class Encoder {
 public:
  Encoder(std::uint8_t sysid, std::uint8_t compid) : sysid_(sysid), compid_(compid) {}
  // Writes one frame into `out` (kMaxFrameBytes) and returns its length.
  template <typename T>
  std::size_t encode(const T& message, std::uint8_t* out) {
    std::uint8_t payload[kMaxPayloadBytes];
    const std::size_t n = encode_payload(message, payload);
    return frame_v2(message_id<T>(), payload, n, seq_++, sysid_, compid_, out);
  }
  std::uint8_t next_seq() const { return seq_; }
  std::uint8_t sysid() const { return sysid_; }
  std::uint8_t compid() const { return compid_; }

 private:
  std::uint8_t sysid_;
  std::uint8_t compid_;
  std::uint8_t seq_ = 0;
};

struct ParserCounters {
  std::uint64_t frames = 0;        // good frames of known messages delivered
  std::uint64_t unknown = 0;       // frames of message ids we do not know (skipped)
  std::uint64_t bad_crc = 0;       // checksum mismatch (dropped)
  std::uint64_t incompatible = 0;  // unsupported incompatibility flags (dropped)
  std::uint64_t junk_bytes = 0;    // bytes skipped while looking for a start byte
};

// A streaming parser: bytes in any split, frames out through the callback.
class Parser {
 public:
  template <typename OnFrame>
  void feed(const std::uint8_t* data, std::size_t n, OnFrame&& on_frame) {
    while (n > 0) {
      const std::size_t room = buffer_.size() - length_;
      const std::size_t take = n < room ? n : room;
      std::memcpy(buffer_.data() + length_, data, take);
      length_ += take;
      data += take;
      n -= take;
      while (Frame* frame = next_frame()) on_frame(static_cast<const Frame&>(*frame));
    }
  }
  const ParserCounters& counters() const { return counters_; }
  // Bytes held waiting for the rest of a frame.
  std::size_t pending_bytes() const { return length_; }

 private:
  // The next complete good frame in the buffer (consumed), or nullptr when more bytes are
  // needed. Bad frames and junk are dropped on the way.
  Frame* next_frame();
  void drop_front(std::size_t n);

  std::array<std::uint8_t, 2 * kMaxFrameBytes> buffer_{};
  std::size_t length_ = 0;
  Frame frame_;
  ParserCounters counters_;
};

}  // namespace kestrel::mavlink
