#include "plugins/mavlink/codec.hpp"

#include <algorithm>

namespace kestrel::mavlink {
namespace {

// CRC_EXTRA from the message definitions (codec_test.cpp recomputes every CRC_EXTRA from
// the definitions' field lists, node-mavlink cross-checks them on the wire); the lengths
// from each message's fields().
template <typename M>
constexpr MessageInfo info(const char* name, std::uint8_t crc_extra) {
  constexpr PayloadLengths l = payload_lengths<M>();
  static_assert(l.max <= kMaxPayloadBytes);
  return {message_id<M>(), name, crc_extra, static_cast<std::uint8_t>(l.min),
          static_cast<std::uint8_t>(l.max)};
}
constexpr MessageInfo kMessages[] = {
    info<Heartbeat>("HEARTBEAT", 50),
    info<AttitudeQuaternion>("ATTITUDE_QUATERNION", 246),
    info<LocalPositionNed>("LOCAL_POSITION_NED", 185),
    info<CommandLong>("COMMAND_LONG", 152),
    info<SetAttitudeTarget>("SET_ATTITUDE_TARGET", 49),
    info<SetPositionTargetLocalNed>("SET_POSITION_TARGET_LOCAL_NED", 143),
    info<Odometry>("ODOMETRY", 91),
};
// The lengths the definitions give (common.xml / minimal.xml): the field lists add up.
static_assert(kMessages[0].min_length == 9 && kMessages[0].max_length == 9);
static_assert(kMessages[1].min_length == 32 && kMessages[1].max_length == 48);
static_assert(kMessages[2].min_length == 28 && kMessages[2].max_length == 28);
static_assert(kMessages[3].min_length == 33 && kMessages[3].max_length == 33);
static_assert(kMessages[4].min_length == 39 && kMessages[4].max_length == 51);
static_assert(kMessages[5].min_length == 53 && kMessages[5].max_length == 53);
static_assert(kMessages[6].min_length == 230 && kMessages[6].max_length == 233);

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

// ---- payloads: every message's fields() in wire order -----------------------------------
namespace {

// Writes the fields one after another (the full payload, extensions included).
struct FieldWriter {
  std::uint8_t* p;
  std::size_t at = 0;
  template <typename T>
  void operator()(const T& field) {
    std::memcpy(p + at, &field, sizeof(T));
    at += sizeof(T);
  }
  void extensions() {}
};

// Reads them back from a received, zero-extended payload.
struct FieldReader {
  const std::uint8_t* p;
  std::size_t at = 0;
  template <typename T>
  void operator()(T& field) {
    std::memcpy(&field, p + at, sizeof(T));
    at += sizeof(T);
  }
  void extensions() {}
};

template <typename M>
std::size_t write_fields(const M& m, std::uint8_t* p) {
  FieldWriter w{p};
  M::fields(m, w);
  return w.at;
}

template <typename M>
bool read_fields(const Frame& f, M& m) {
  if (f.msgid != message_id<M>()) return false;
  FieldReader r{f.payload.data()};
  M::fields(m, r);
  return true;
}

}  // namespace

std::size_t encode_payload(const Heartbeat& m, std::uint8_t* p) { return write_fields(m, p); }
std::size_t encode_payload(const AttitudeQuaternion& m, std::uint8_t* p) {
  return write_fields(m, p);
}
std::size_t encode_payload(const LocalPositionNed& m, std::uint8_t* p) {
  return write_fields(m, p);
}
std::size_t encode_payload(const CommandLong& m, std::uint8_t* p) { return write_fields(m, p); }
std::size_t encode_payload(const SetAttitudeTarget& m, std::uint8_t* p) {
  return write_fields(m, p);
}
std::size_t encode_payload(const SetPositionTargetLocalNed& m, std::uint8_t* p) {
  return write_fields(m, p);
}
std::size_t encode_payload(const Odometry& m, std::uint8_t* p) { return write_fields(m, p); }

bool decode(const Frame& f, Heartbeat& m) { return read_fields(f, m); }
bool decode(const Frame& f, AttitudeQuaternion& m) { return read_fields(f, m); }
bool decode(const Frame& f, LocalPositionNed& m) { return read_fields(f, m); }
bool decode(const Frame& f, CommandLong& m) { return read_fields(f, m); }
bool decode(const Frame& f, SetAttitudeTarget& m) { return read_fields(f, m); }
bool decode(const Frame& f, SetPositionTargetLocalNed& m) { return read_fields(f, m); }
bool decode(const Frame& f, Odometry& m) { return read_fields(f, m); }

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
