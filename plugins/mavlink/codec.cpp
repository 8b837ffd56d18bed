#include "plugins/mavlink/codec.hpp"

#include <algorithm>

namespace kestrel::mavlink {
namespace {

// CRC_EXTRA and lengths from the message definitions (codec_test.cpp recomputes every
// CRC_EXTRA from the field list, node-mavlink cross-checks them on the wire).
constexpr MessageInfo kMessages[] = {
    {kHeartbeat, "HEARTBEAT", 50, 9, 9},
    {kAttitudeQuaternion, "ATTITUDE_QUATERNION", 246, 32, 48},
    {kLocalPositionNed, "LOCAL_POSITION_NED", 185, 28, 28},
    {kCommandLong, "COMMAND_LONG", 152, 33, 33},
    {kSetAttitudeTarget, "SET_ATTITUDE_TARGET", 49, 39, 51},
    {kSetPositionTargetLocalNed, "SET_POSITION_TARGET_LOCAL_NED", 143, 53, 53},
    {kOdometry, "ODOMETRY", 91, 230, 233},
};

template <typename T>
void put(std::uint8_t* p, std::size_t offset, const T& value) {
  std::memcpy(p + offset, &value, sizeof(T));
}
template <typename T, std::size_t N>
void put(std::uint8_t* p, std::size_t offset, const std::array<T, N>& value) {
  std::memcpy(p + offset, value.data(), sizeof(T) * N);
}
template <typename T>
void get(const std::uint8_t* p, std::size_t offset, T& value) {
  std::memcpy(&value, p + offset, sizeof(T));
}
template <typename T, std::size_t N>
void get(const std::uint8_t* p, std::size_t offset, std::array<T, N>& value) {
  std::memcpy(value.data(), p + offset, sizeof(T) * N);
}

// Slice-by-4 tables of CRC-16/MCRF4XX: kCrcTable[0] is the byte-wise table, kCrcTable[k]
// advances a byte through k more zero bytes.
struct CrcTables {
  std::uint16_t t[4][256];
  constexpr CrcTables() : t{} {
    for (int i = 0; i < 256; ++i) t[0][i] = crc_accumulate(static_cast<std::uint8_t>(i), 0);
    for (int k = 1; k < 4; ++k)
      for (int i = 0; i < 256; ++i)
        t[k][i] = static_cast<std::uint16_t>((t[k - 1][i] >> 8) ^ t[0][t[k - 1][i] & 0xFF]);
  }
};
constexpr CrcTables kCrcTables;

}  // namespace

std::uint16_t crc_accumulate(const std::uint8_t* data, std::size_t n, std::uint16_t crc) {
  const auto& t = kCrcTables.t;
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    crc = static_cast<std::uint16_t>(t[3][(crc ^ data[i]) & 0xFF] ^
                                     t[2][((crc >> 8) ^ data[i + 1]) & 0xFF] ^ t[1][data[i + 2]] ^
                                     t[0][data[i + 3]]);
  }
  for (; i < n; ++i) crc = static_cast<std::uint16_t>((crc >> 8) ^ t[0][(crc ^ data[i]) & 0xFF]);
  return crc;
}

const MessageInfo* find_message(std::uint32_t id) {
  for (const MessageInfo& m : kMessages)
    if (m.id == id) return &m;
  return nullptr;
}

const MessageInfo* known_messages(std::size_t& count) {
  count = sizeof(kMessages) / sizeof(kMessages[0]);
  return kMessages;
}

// ---- payloads: offsets are the wire order (by type size, extensions last) --------------
std::size_t encode_payload(const Heartbeat& m, std::uint8_t* p) {
  put(p, 0, m.custom_mode);
  put(p, 4, m.type);
  put(p, 5, m.autopilot);
  put(p, 6, m.base_mode);
  put(p, 7, m.system_status);
  put(p, 8, m.mavlink_version);
  return 9;
}
bool decode(const Frame& f, Heartbeat& m) {
  if (f.msgid != kHeartbeat) return false;
  const std::uint8_t* p = f.payload.data();
  get(p, 0, m.custom_mode);
  get(p, 4, m.type);
  get(p, 5, m.autopilot);
  get(p, 6, m.base_mode);
  get(p, 7, m.system_status);
  get(p, 8, m.mavlink_version);
  return true;
}

std::size_t encode_payload(const AttitudeQuaternion& m, std::uint8_t* p) {
  put(p, 0, m.time_boot_ms);
  put(p, 4, m.q1);
  put(p, 8, m.q2);
  put(p, 12, m.q3);
  put(p, 16, m.q4);
  put(p, 20, m.rollspeed);
  put(p, 24, m.pitchspeed);
  put(p, 28, m.yawspeed);
  put(p, 32, m.repr_offset_q);
  return 48;
}
bool decode(const Frame& f, AttitudeQuaternion& m) {
  if (f.msgid != kAttitudeQuaternion) return false;
  const std::uint8_t* p = f.payload.data();
  get(p, 0, m.time_boot_ms);
  get(p, 4, m.q1);
  get(p, 8, m.q2);
  get(p, 12, m.q3);
  get(p, 16, m.q4);
  get(p, 20, m.rollspeed);
  get(p, 24, m.pitchspeed);
  get(p, 28, m.yawspeed);
  get(p, 32, m.repr_offset_q);
  return true;
}

std::size_t encode_payload(const LocalPositionNed& m, std::uint8_t* p) {
  put(p, 0, m.time_boot_ms);
  put(p, 4, m.x);
  put(p, 8, m.y);
  put(p, 12, m.z);
  put(p, 16, m.vx);
  put(p, 20, m.vy);
  put(p, 24, m.vz);
  return 28;
}
bool decode(const Frame& f, LocalPositionNed& m) {
  if (f.msgid != kLocalPositionNed) return false;
  const std::uint8_t* p = f.payload.data();
  get(p, 0, m.time_boot_ms);
  get(p, 4, m.x);
  get(p, 8, m.y);
  get(p, 12, m.z);
  get(p, 16, m.vx);
  get(p, 20, m.vy);
  get(p, 24, m.vz);
  return true;
}

std::size_t encode_payload(const CommandLong& m, std::uint8_t* p) {
  put(p, 0, m.param1);
  put(p, 4, m.param2);
  put(p, 8, m.param3);
  put(p, 12, m.param4);
  put(p, 16, m.param5);
  put(p, 20, m.param6);
  put(p, 24, m.param7);
  put(p, 28, m.command);
  put(p, 30, m.target_system);
  put(p, 31, m.target_component);
  put(p, 32, m.confirmation);
  return 33;
}
bool decode(const Frame& f, CommandLong& m) {
  if (f.msgid != kCommandLong) return false;
  const std::uint8_t* p = f.payload.data();
  get(p, 0, m.param1);
  get(p, 4, m.param2);
  get(p, 8, m.param3);
  get(p, 12, m.param4);
  get(p, 16, m.param5);
  get(p, 20, m.param6);
  get(p, 24, m.param7);
  get(p, 28, m.command);
  get(p, 30, m.target_system);
  get(p, 31, m.target_component);
  get(p, 32, m.confirmation);
  return true;
}

std::size_t encode_payload(const SetAttitudeTarget& m, std::uint8_t* p) {
  put(p, 0, m.time_boot_ms);
  put(p, 4, m.q);
  put(p, 20, m.body_roll_rate);
  put(p, 24, m.body_pitch_rate);
  put(p, 28, m.body_yaw_rate);
  put(p, 32, m.thrust);
  put(p, 36, m.target_system);
  put(p, 37, m.target_component);
  put(p, 38, m.type_mask);
  put(p, 39, m.thrust_body);
  return 51;
}
bool decode(const Frame& f, SetAttitudeTarget& m) {
  if (f.msgid != kSetAttitudeTarget) return false;
  const std::uint8_t* p = f.payload.data();
  get(p, 0, m.time_boot_ms);
  get(p, 4, m.q);
  get(p, 20, m.body_roll_rate);
  get(p, 24, m.body_pitch_rate);
  get(p, 28, m.body_yaw_rate);
  get(p, 32, m.thrust);
  get(p, 36, m.target_system);
  get(p, 37, m.target_component);
  get(p, 38, m.type_mask);
  get(p, 39, m.thrust_body);
  return true;
}

std::size_t encode_payload(const SetPositionTargetLocalNed& m, std::uint8_t* p) {
  put(p, 0, m.time_boot_ms);
  put(p, 4, m.x);
  put(p, 8, m.y);
  put(p, 12, m.z);
  put(p, 16, m.vx);
  put(p, 20, m.vy);
  put(p, 24, m.vz);
  put(p, 28, m.afx);
  put(p, 32, m.afy);
  put(p, 36, m.afz);
  put(p, 40, m.yaw);
  put(p, 44, m.yaw_rate);
  put(p, 48, m.type_mask);
  put(p, 50, m.target_system);
  put(p, 51, m.target_component);
  put(p, 52, m.coordinate_frame);
  return 53;
}
bool decode(const Frame& f, SetPositionTargetLocalNed& m) {
  if (f.msgid != kSetPositionTargetLocalNed) return false;
  const std::uint8_t* p = f.payload.data();
  get(p, 0, m.time_boot_ms);
  get(p, 4, m.x);
  get(p, 8, m.y);
  get(p, 12, m.z);
  get(p, 16, m.vx);
  get(p, 20, m.vy);
  get(p, 24, m.vz);
  get(p, 28, m.afx);
  get(p, 32, m.afy);
  get(p, 36, m.afz);
  get(p, 40, m.yaw);
  get(p, 44, m.yaw_rate);
  get(p, 48, m.type_mask);
  get(p, 50, m.target_system);
  get(p, 51, m.target_component);
  get(p, 52, m.coordinate_frame);
  return true;
}

std::size_t encode_payload(const Odometry& m, std::uint8_t* p) {
  put(p, 0, m.time_usec);
  put(p, 8, m.x);
  put(p, 12, m.y);
  put(p, 16, m.z);
  put(p, 20, m.q);
  put(p, 36, m.vx);
  put(p, 40, m.vy);
  put(p, 44, m.vz);
  put(p, 48, m.rollspeed);
  put(p, 52, m.pitchspeed);
  put(p, 56, m.yawspeed);
  put(p, 60, m.pose_covariance);
  put(p, 144, m.velocity_covariance);
  put(p, 228, m.frame_id);
  put(p, 229, m.child_frame_id);
  put(p, 230, m.reset_counter);
  put(p, 231, m.estimator_type);
  put(p, 232, m.quality);
  return 233;
}
bool decode(const Frame& f, Odometry& m) {
  if (f.msgid != kOdometry) return false;
  const std::uint8_t* p = f.payload.data();
  get(p, 0, m.time_usec);
  get(p, 8, m.x);
  get(p, 12, m.y);
  get(p, 16, m.z);
  get(p, 20, m.q);
  get(p, 36, m.vx);
  get(p, 40, m.vy);
  get(p, 44, m.vz);
  get(p, 48, m.rollspeed);
  get(p, 52, m.pitchspeed);
  get(p, 56, m.yawspeed);
  get(p, 60, m.pose_covariance);
  get(p, 144, m.velocity_covariance);
  get(p, 228, m.frame_id);
  get(p, 229, m.child_frame_id);
  get(p, 230, m.reset_counter);
  get(p, 231, m.estimator_type);
  get(p, 232, m.quality);
  return true;
}

// ---- framing ---------------------------------------------------------------------------
std::size_t frame_v2(std::uint32_t msgid, const std::uint8_t* payload, std::size_t length,
                     std::uint8_t seq, std::uint8_t sysid, std::uint8_t compid, std::uint8_t* out) {
  // Trailing zeros are trimmed, but the first payload byte is always sent.
  while (length > 1 && payload[length - 1] == 0) --length;
  out[0] = kStxV2;
  out[1] = static_cast<std::uint8_t>(length);
  out[2] = 0;  // incompatibility flags: unsigned
  out[3] = 0;  // compatibility flags
  out[4] = seq;
  out[5] = sysid;
  out[6] = compid;
  out[7] = static_cast<std::uint8_t>(msgid & 0xFF);
  out[8] = static_cast<std::uint8_t>((msgid >> 8) & 0xFF);
  out[9] = static_cast<std::uint8_t>((msgid >> 16) & 0xFF);
  std::memcpy(out + kV2HeaderBytes, payload, length);
  const MessageInfo* info = find_message(msgid);
  std::uint16_t crc = crc_accumulate(out + 1, kV2HeaderBytes - 1 + length, kCrcInit);
  crc = crc_accumulate(info ? info->crc_extra : 0, crc);
  out[kV2HeaderBytes + length] = static_cast<std::uint8_t>(crc & 0xFF);
  out[kV2HeaderBytes + length + 1] = static_cast<std::uint8_t>(crc >> 8);
  return kV2HeaderBytes + length + kChecksumBytes;
}

std::size_t frame_v1(std::uint32_t msgid, const std::uint8_t* payload, std::size_t length,
                     std::uint8_t seq, std::uint8_t sysid, std::uint8_t compid, std::uint8_t* out) {
  out[0] = kStxV1;
  out[1] = static_cast<std::uint8_t>(length);
  out[2] = seq;
  out[3] = sysid;
  out[4] = compid;
  out[5] = static_cast<std::uint8_t>(msgid & 0xFF);
  std::memcpy(out + kV1HeaderBytes, payload, length);
  const MessageInfo* info = find_message(msgid);
  std::uint16_t crc = crc_accumulate(out + 1, kV1HeaderBytes - 1 + length, kCrcInit);
  crc = crc_accumulate(info ? info->crc_extra : 0, crc);
  out[kV1HeaderBytes + length] = static_cast<std::uint8_t>(crc & 0xFF);
  out[kV1HeaderBytes + length + 1] = static_cast<std::uint8_t>(crc >> 8);
  return kV1HeaderBytes + length + kChecksumBytes;
}

// ---- parsing ---------------------------------------------------------------------------
void Parser::drop_front(std::size_t n) {
  n = std::min(n, length_);
  std::memmove(buffer_.data(), buffer_.data() + n, length_ - n);
  length_ -= n;
}

Frame* Parser::next_frame() {
  for (;;) {
    // Skip to a start byte.
    std::size_t start = 0;
    while (start < length_ && buffer_[start] != kStxV2 && buffer_[start] != kStxV1) ++start;
    if (start > 0) {
      counters_.junk_bytes += start;
      drop_front(start);
    }
    if (length_ < 2) return nullptr;
    const std::uint8_t* b = buffer_.data();
    const bool v2 = b[0] == kStxV2;
    const std::size_t header = v2 ? kV2HeaderBytes : kV1HeaderBytes;
    if (length_ < header) return nullptr;
    const std::size_t payload_length = b[1];
    const std::uint8_t incompat = v2 ? b[2] : 0;
    const std::size_t signature = (incompat & kIncompatSigned) ? kSignatureBytes : 0;
    const std::size_t total = header + payload_length + kChecksumBytes + signature;
    if (length_ < total) return nullptr;

    const std::uint32_t msgid = v2 ? static_cast<std::uint32_t>(b[7]) |
                                         (static_cast<std::uint32_t>(b[8]) << 8) |
                                         (static_cast<std::uint32_t>(b[9]) << 16)
                                   : b[5];
    const MessageInfo* info = find_message(msgid);
    bool good = false;
    if ((incompat & ~kIncompatSigned) != 0) {
      ++counters_.incompatible;
    } else if (info == nullptr) {
      ++counters_.unknown;
    } else {
      std::uint16_t crc = crc_accumulate(b + 1, header - 1 + payload_length, kCrcInit);
      crc = crc_accumulate(info->crc_extra, crc);
      const std::uint16_t wire = static_cast<std::uint16_t>(b[header + payload_length] |
                                                            (b[header + payload_length + 1] << 8));
      if (crc == wire) {
        good = true;
      } else {
        ++counters_.bad_crc;
      }
    }
    if (!good) {
      // Resume at the byte after this start byte: what looked like a frame may be junk
      // that hides the start of a real one.
      drop_front(1);
      continue;
    }
    frame_.version = v2 ? 2 : 1;
    frame_.incompat_flags = incompat;
    frame_.compat_flags = v2 ? b[3] : 0;
    frame_.seq = v2 ? b[4] : b[2];
    frame_.sysid = v2 ? b[5] : b[3];
    frame_.compid = v2 ? b[6] : b[4];
    frame_.msgid = msgid;
    frame_.length = static_cast<std::uint8_t>(payload_length);
    std::memcpy(frame_.payload.data(), b + header, payload_length);
    // Zero-extend a trimmed payload up to the message's full length (decode reads no more).
    if (payload_length < info->max_length)
      std::memset(frame_.payload.data() + payload_length, 0, info->max_length - payload_length);
    ++counters_.frames;
    drop_front(total);
    return &frame_;
  }
}

}  // namespace kestrel::mavlink
