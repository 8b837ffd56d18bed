#pragma once
// PX4 ULog (.ulg) reader, written from the ULog file-format specification (PX4 user guide,
// "ULog File Format"); docs/logs.md describes what it supports.
//
// The whole file is read into memory and parsed in one pass:
//   header      magic "ULog" 01 12 35, version, start timestamp [us]
//   definitions FLAG_BITS 'B' (compat / incompat flags, appended-data offsets), FORMAT 'F'
//               (nested types and fixed arrays), INFO 'I', INFO_MULTIPLE 'M', PARAMETER 'P',
//               PARAMETER_DEFAULT 'Q'
//   data        ADD_LOGGED_MSG 'A', REMOVE_LOGGED_MSG 'R', DATA 'D' (multi-instance topics),
//               LOGGING 'L', LOGGING_TAGGED 'C', DROPOUT 'O', SYNC 'S', and I/M/P/Q again
//   appended    the sections at the FLAG_BITS offsets (crash dumps), read after the data
//
// Damage never throws: a message that runs past the end of the file, a message type that is
// not in the specification or a size of 0 stops the reading (or, when a SYNC magic follows,
// resumes after it); the samples before the damage are kept and `damage` says where and
// why. Bad content inside a well-framed message (unknown format, DATA for no subscription,
// a payload of the wrong size) skips that message and is counted in `problems`. Every
// allocation is bounded by the file size: one message is at most 65535 bytes.
// Only a file that is not a ULog at all (unreadable, no magic) throws ConfigError.
// Not for the real-time path.
#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace kestrel::models {

enum class UlogBaseType {
  kInt8,
  kUint8,
  kInt16,
  kUint16,
  kInt32,
  kUint32,
  kInt64,
  kUint64,
  kFloat,
  kDouble,
  kBool,
  kChar
};

// "int8_t" ... "double", "bool", "char"; nullopt for anything else (a nested type).
std::optional<UlogBaseType> ulog_base_type(std::string_view name);
std::size_t ulog_base_size(UlogBaseType type);

// One field of a FORMAT message as written: "float[3] velocity" -> {"float", 3, "velocity"}.
// array_size is 0 for a plain field (written without brackets).
struct UlogFormatField {
  std::string type_name;
  int array_size = 0;
  std::string name;
};

struct UlogFormat {
  std::string name;
  std::vector<UlogFormatField> fields;
};

// A basic value inside a topic's message, nested types and arrays flattened:
// "esc[2].esc_rpm", "q[0]", "timestamp". Arrays of size 1 are written "name" (no index).
struct UlogField {
  std::string name;
  UlogBaseType type = UlogBaseType::kUint8;
  std::size_t offset = 0;  // byte offset inside one message
};

// One subscription (ADD_LOGGED_MSG): a topic name and its instance (multi_id).
struct UlogTopic {
  std::string name;
  int multi_id = 0;
  std::vector<UlogField> fields;   // flattened; padding at the end removed
  std::size_t message_size = 0;    // bytes of one sample (sum of the fields)
  std::vector<std::uint8_t> data;  // samples back to back, message_size bytes each
  std::size_t samples() const { return message_size == 0 ? 0 : data.size() / message_size; }

  // -1 when the topic has no such field.
  int field_index(std::string_view field_name) const;
  // The value of a field of one sample, widened: integers exactly as int64 / uint64.
  double as_double(std::size_t sample, int field) const;
  std::int64_t as_int64(std::size_t sample, int field) const;
  std::uint64_t as_uint64(std::size_t sample, int field) const;
  // "timestamp" of a sample in microseconds (0 when the topic has none).
  std::uint64_t timestamp_us(std::size_t sample) const;
  int timestamp_field = -1;
};

// An INFO / PARAMETER value: its declared type ("char[5]", "int32_t", "uint8_t[1169]") and the
// raw bytes after the key.
struct UlogValue {
  std::string type;
  std::vector<std::uint8_t> raw;
  bool is_string() const { return type.rfind("char[", 0) == 0; }
  std::string text() const { return std::string(raw.begin(), raw.end()); }
  // The number for a scalar numeric type (int32_t, float, ...); nullopt otherwise.
  std::optional<double> number() const;
};

struct UlogLoggedMessage {
  std::uint8_t level = 0;  // '0' (EMERGENCY) .. '7' (DEBUG) as written by PX4
  std::uint64_t timestamp_us = 0;
  std::string text;  // as written (may hold any byte: escape before printing)
  bool tagged = false;
  std::uint16_t tag = 0;
  std::size_t offset = 0;  // file offset of the message header
};

struct UlogParameter {
  std::string key;
  UlogValue value;
  std::uint64_t timestamp_us = 0;  // 0 in the definitions; else the last timestamp seen
};

struct UlogDefaultParameter {
  std::uint8_t default_types = 0;  // bit 0 system default, bit 1 current-setup default
  std::string key;
  UlogValue value;
};

struct UlogDropout {
  std::uint64_t timestamp_us = 0;  // the last timestamp before the dropout
  std::uint16_t duration_ms = 0;
  std::size_t offset = 0;
};

// Where reading stopped early (or skipped bytes) and why.
struct UlogDamage {
  std::size_t offset = 0;  // file offset of the offending message header
  std::string what;        // "DATA message of 120 bytes runs past the end of the file (...)"
};

struct UlogFile {
  std::string path;
  std::uint8_t version = 0;
  std::uint64_t start_timestamp_us = 0;  // header timestamp
  std::uint64_t last_timestamp_us = 0;   // largest DATA timestamp seen (start if none)
  std::array<std::uint8_t, 8> compat_flags{};
  std::array<std::uint8_t, 8> incompat_flags{};
  std::array<std::uint64_t, 3> appended_offsets{};
  std::size_t file_size = 0;
  std::size_t definitions_end = 0;  // offset of the first data-section message

  std::map<std::string, UlogFormat> formats;
  std::map<std::string, UlogValue> info;  // key -> value (a later INFO replaces)
  // key -> list of values; each list is one message and its continuations (is_continued).
  std::map<std::string, std::vector<std::vector<UlogValue>>> info_multiple;
  std::vector<UlogParameter> initial_parameters;  // definitions section, file order
  std::vector<UlogParameter> changed_parameters;  // data section, file order
  std::vector<UlogDefaultParameter> default_parameters;
  std::vector<UlogTopic> topics;          // sorted by (name, multi_id); topics without samples kept
  std::vector<UlogLoggedMessage> logged;  // LOGGING and LOGGING_TAGGED, file order
  std::vector<UlogDropout> dropouts;
  int sync_messages = 0;

  std::vector<UlogDamage> damage;     // framing damage: reading stopped or resynchronised here
  std::size_t problem_count = 0;      // messages skipped for bad content
  std::vector<std::string> problems;  // the first few of them, for messages

  bool data_appended() const { return (incompat_flags[0] & 1) != 0; }
  // nullptr when the log has no such topic instance.
  const UlogTopic* find_topic(std::string_view name, int multi_id = 0) const;
  // The instances of a topic, lowest multi_id first.
  std::vector<const UlogTopic*> topic_instances(std::string_view name) const;
};

// True when the bytes begin with the ULog file magic ("ULog" 01 12 35).
bool is_ulog(std::string_view bytes);

// Parses a whole ULog file held in memory; `path` is used in messages only.
// Throws ConfigError only when the bytes are not a ULog (too short, wrong magic).
UlogFile parse_ulog(std::string_view bytes, const std::string& path);
// Reads and parses a file. Throws ConfigError when it cannot be read or is not a ULog.
UlogFile read_ulog(const std::string& path);

// Printable form of untrusted text: control characters and malformed UTF-8 are written as
// \n, \t, \xNN; printable ASCII and well-formed UTF-8 stay. A file's binary content never
// reaches a terminal raw.
std::string ulog_escape(std::string_view text);

}  // namespace kestrel::models
