#include "models/ulog/ulog.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

#include "executive/base/error.hpp"

namespace kestrel::models {
namespace {

constexpr std::uint8_t kFileMagic[7] = {'U', 'L', 'o', 'g', 0x01, 0x12, 0x35};
constexpr std::uint8_t kSyncMagic[8] = {0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12};
constexpr std::size_t kHeaderSize = 16;
constexpr std::size_t kMessageHeaderSize = 3;
// An unknown message type with a letter for its type and at most this size is taken as a
// message type newer than this reader and skipped (the specification asks readers to);
// anything else is damage.
constexpr std::size_t kMaxUnknownMessageSize = 10000;
// Nested FORMAT types deeper than this are refused (a type that contains itself).
constexpr int kMaxNesting = 32;
constexpr std::size_t kMaxKeptProblems = 20;
// Flattening a subscription visits at most this many fields (arrays of empty nested types
// would otherwise multiply without adding bytes).
constexpr std::size_t kMaxFlattenSteps = 1u << 20;

template <typename T>
T load(const std::uint8_t* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));  // the file is little endian, as is every target we build
  return value;
}

std::string message_type_name(std::uint8_t type) {
  switch (type) {
    case 'B': return "FLAG_BITS";
    case 'F': return "FORMAT";
    case 'I': return "INFO";
    case 'M': return "INFO_MULTIPLE";
    case 'P': return "PARAMETER";
    case 'Q': return "PARAMETER_DEFAULT";
    case 'A': return "ADD_LOGGED_MSG";
    case 'R': return "REMOVE_LOGGED_MSG";
    case 'D': return "DATA";
    case 'L': return "LOGGING";
    case 'C': return "LOGGING_TAGGED";
    case 'O': return "DROPOUT";
    case 'S': return "SYNC";
    default: break;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "unknown type 0x%02x", static_cast<unsigned>(type));
  return buf;
}

bool known_type(std::uint8_t type) {
  return std::strchr("BFIMPQARDLCOS", type) != nullptr && type != 0;
}

std::string trim_spaces(std::string_view s) {
  const auto first = s.find_first_not_of(' ');
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(' ');
  return std::string(s.substr(first, last - first + 1));
}

// "float[3] velocity" -> {"float", 3, "velocity"}; nullopt when malformed.
std::optional<UlogFormatField> parse_format_field(std::string_view text) {
  const std::string field = trim_spaces(text);
  const auto space = field.find(' ');
  if (space == std::string::npos || space == 0 || space + 1 >= field.size()) return std::nullopt;
  UlogFormatField out;
  std::string type = field.substr(0, space);
  out.name = trim_spaces(std::string_view(field).substr(space + 1));
  const auto open = type.find('[');
  if (open == std::string::npos) {
    out.type_name = type;
  } else {
    const auto close = type.find(']', open);
    if (close == std::string::npos || close != type.size() - 1 || close == open + 1)
      return std::nullopt;
    int size = 0;
    for (std::size_t i = open + 1; i < close; ++i) {
      if (type[i] < '0' || type[i] > '9') return std::nullopt;
      size = size * 10 + (type[i] - '0');
      if (size > 65535) return std::nullopt;
    }
    out.type_name = type.substr(0, open);
    out.array_size = size;
  }
  if (out.type_name.empty() || out.name.empty()) return std::nullopt;
  return out;
}

class Parser {
 public:
  Parser(std::string_view bytes, UlogFile& out)
      : data_(reinterpret_cast<const std::uint8_t*>(bytes.data())),
        size_(bytes.size()),
        out_(out) {}

  void run() {
    out_.file_size = size_;
    out_.version = data_[7];
    out_.start_timestamp_us = load<std::uint64_t>(data_ + 8);
    out_.last_timestamp_us = out_.start_timestamp_us;
    std::size_t pos = kHeaderSize;
    // FLAG_BITS, when present, is the first message: it says where the appended data begins.
    std::size_t main_end = size_;
    std::vector<std::size_t> appended;
    if (pos + kMessageHeaderSize <= size_ && data_[pos + 2] == 'B') {
      const std::size_t msg_size = load<std::uint16_t>(data_ + pos);
      if (pos + kMessageHeaderSize + msg_size <= size_) {
        if (!handle_flag_bits(pos, data_ + pos + kMessageHeaderSize, msg_size)) return;
        pos += kMessageHeaderSize + msg_size;
      }
    }
    if (out_.data_appended()) {
      for (std::uint64_t offset : out_.appended_offsets)
        if (offset > pos && offset <= size_) appended.push_back(static_cast<std::size_t>(offset));
      std::sort(appended.begin(), appended.end());
      appended.erase(std::unique(appended.begin(), appended.end()), appended.end());
      if (!appended.empty()) main_end = appended.front();
    }
    parse_range(pos, main_end);
    for (std::size_t i = 0; i < appended.size(); ++i)
      parse_range(appended[i], i + 1 < appended.size() ? appended[i + 1] : size_);
    finish();
  }

 private:
  void problem(std::size_t offset, const std::string& what) {
    ++out_.problem_count;
    if (out_.problems.size() < kMaxKeptProblems)
      out_.problems.push_back("offset " + std::to_string(offset) + ": " + what);
  }

  // Parses the messages in [pos, end). Returns at the end or at damage it cannot pass.
  void parse_range(std::size_t pos, std::size_t end) {
    while (pos < end) {
      if (end - pos < kMessageHeaderSize) {
        damage(pos, "message header (3 bytes) runs past " + end_text(end) + " with " +
                        std::to_string(end - pos) + " byte(s) left; reading stopped there");
        return;
      }
      const std::size_t msg_size = load<std::uint16_t>(data_ + pos);
      const std::uint8_t type = data_[pos + 2];
      const bool letter = (type >= 'A' && type <= 'Z') || (type >= 'a' && type <= 'z');
      if (msg_size == 0 || !known_type(type)) {
        if (msg_size > 0 && letter && msg_size <= kMaxUnknownMessageSize &&
            pos + kMessageHeaderSize + msg_size <= end) {
          problem(pos, "message type '" + std::string(1, static_cast<char>(type)) + "' (" +
                           std::to_string(msg_size) +
                           " bytes) is not in the specification; skipped");
          pos += kMessageHeaderSize + msg_size;
          continue;
        }
        const std::string what = message_type_name(type) + " with " + std::to_string(msg_size) +
                                 " byte(s) is not a valid message";
        const std::size_t resume = find_sync(pos + 1, end);
        if (resume == 0) {
          damage(pos, what + "; no SYNC message follows, reading stopped" + where_end(end));
          return;
        }
        damage(pos, what + "; skipped " + std::to_string(resume - pos) +
                        " bytes to the SYNC message ending at offset " + std::to_string(resume));
        ++out_.sync_messages;
        pos = resume;
        continue;
      }
      if (pos + kMessageHeaderSize + msg_size > end) {
        damage(pos, message_type_name(type) + " message of " + std::to_string(msg_size) +
                        " bytes runs past " + end_text(end) + "; reading stopped there");
        return;
      }
      handle(pos, type, data_ + pos + kMessageHeaderSize, msg_size);
      pos += kMessageHeaderSize + msg_size;
    }
  }

  std::string where_end(std::size_t end) const { return " (at " + end_text(end) + ")"; }
  std::string end_text(std::size_t end) const {
    return end == size_ ? "the end of the file (" + std::to_string(size_) + " bytes)"
                        : "the appended data at offset " + std::to_string(end);
  }

  void damage(std::size_t offset, const std::string& what) {
    out_.damage.push_back({offset, what});
  }

  // The offset just after the next SYNC message (header + magic) in [from, end); 0 if none.
  std::size_t find_sync(std::size_t from, std::size_t end) const {
    if (end < from + sizeof kSyncMagic) return 0;
    const std::uint8_t* hit =
        std::search(data_ + from, data_ + end, std::begin(kSyncMagic), std::end(kSyncMagic));
    if (hit == data_ + end) return 0;
    return static_cast<std::size_t>(hit - data_) + sizeof kSyncMagic;
  }

  bool handle_flag_bits(std::size_t offset, const std::uint8_t* p, std::size_t n) {
    if (n < 40) {
      problem(offset, "FLAG_BITS message has " + std::to_string(n) + " bytes, expected 40");
      return true;
    }
    std::memcpy(out_.compat_flags.data(), p, 8);
    std::memcpy(out_.incompat_flags.data(), p + 8, 8);
    for (int i = 0; i < 3; ++i) out_.appended_offsets[i] = load<std::uint64_t>(p + 16 + 8 * i);
    bool unknown = (out_.incompat_flags[0] & ~1u) != 0;
    for (int i = 1; i < 8; ++i) unknown = unknown || out_.incompat_flags[i] != 0;
    if (unknown) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "FLAG_BITS sets incompatible flags this reader does not know "
                    "(incompat_flags[0] = 0x%02x); the log cannot be read",
                    static_cast<unsigned>(out_.incompat_flags[0]));
      damage(offset, buf);
      return false;
    }
    return true;
  }

  // "uint8_t key_len, char key[key_len] ('type name'), value[]" from p.
  bool key_and_value(std::size_t offset, const std::uint8_t* p, std::size_t n, std::string& key,
                     UlogValue& value, const char* what) {
    if (n < 1 || static_cast<std::size_t>(p[0]) + 1 > n) {
      problem(offset, std::string(what) + " message: key length exceeds the message");
      return false;
    }
    const std::string type_and_key(reinterpret_cast<const char*>(p + 1), p[0]);
    const auto space = type_and_key.find(' ');
    if (space == std::string::npos || space == 0 || space + 1 == type_and_key.size()) {
      problem(offset, std::string(what) + " message: key is not 'type name' ('" +
                          ulog_escape(type_and_key) + "')");
      return false;
    }
    value.type = type_and_key.substr(0, space);
    key = type_and_key.substr(space + 1);
    value.raw.assign(p + 1 + p[0], p + n);
    return true;
  }

  void handle(std::size_t offset, std::uint8_t type, const std::uint8_t* p, std::size_t n) {
    if (in_definitions_ && std::strchr("BFIMPQ", type) == nullptr) {
      in_definitions_ = false;
      out_.definitions_end = offset;
    }
    switch (type) {
      case 'B': problem(offset, "FLAG_BITS message is not the first message; ignored"); break;
      case 'F': handle_format(offset, p, n); break;
      case 'I': {
        std::string key;
        UlogValue value;
        if (key_and_value(offset, p, n, key, value, "INFO")) out_.info[key] = std::move(value);
        break;
      }
      case 'M': {
        std::string key;
        UlogValue value;
        if (n < 1 || !key_and_value(offset, p + 1, n - 1, key, value, "INFO_MULTIPLE")) break;
        auto& lists = out_.info_multiple[key];
        if (p[0] != 0 && !lists.empty())
          lists.back().push_back(std::move(value));
        else
          lists.push_back({std::move(value)});
        break;
      }
      case 'P': {
        UlogParameter parameter;
        if (!key_and_value(offset, p, n, parameter.key, parameter.value, "PARAMETER")) break;
        if (in_definitions_) {
          out_.initial_parameters.push_back(std::move(parameter));
        } else {
          parameter.timestamp_us = out_.last_timestamp_us;
          out_.changed_parameters.push_back(std::move(parameter));
        }
        break;
      }
      case 'Q': {
        UlogDefaultParameter parameter;
        if (n < 1) break;
        parameter.default_types = p[0];
        if (key_and_value(offset, p + 1, n - 1, parameter.key, parameter.value,
                          "PARAMETER_DEFAULT"))
          out_.default_parameters.push_back(std::move(parameter));
        break;
      }
      case 'A': handle_add(offset, p, n); break;
      case 'R':
        if (n < 2) {
          problem(offset, "REMOVE_LOGGED_MSG shorter than 2 bytes");
          break;
        }
        subscriptions_.erase(load<std::uint16_t>(p));
        break;
      case 'D': handle_data(offset, p, n); break;
      case 'L':
      case 'C': {
        const std::size_t head = type == 'L' ? 9 : 11;
        if (n < head) {
          problem(offset,
                  message_type_name(type) + " shorter than " + std::to_string(head) + " bytes");
          break;
        }
        UlogLoggedMessage m;
        m.level = p[0];
        m.tagged = type == 'C';
        if (m.tagged) m.tag = load<std::uint16_t>(p + 1);
        m.timestamp_us = load<std::uint64_t>(p + head - 8);
        m.text.assign(reinterpret_cast<const char*>(p + head), n - head);
        m.offset = offset;
        out_.logged.push_back(std::move(m));
        break;
      }
      case 'O':
        if (n < 2) {
          problem(offset, "DROPOUT shorter than 2 bytes");
          break;
        }
        out_.dropouts.push_back({out_.last_timestamp_us, load<std::uint16_t>(p), offset});
        break;
      case 'S':
        if (n < 8 || std::memcmp(p, kSyncMagic, 8) != 0)
          problem(offset, "SYNC message without the sync magic");
        ++out_.sync_messages;
        break;
      default: break;
    }
  }

  void handle_format(std::size_t offset, const std::uint8_t* p, std::size_t n) {
    const std::string text(reinterpret_cast<const char*>(p), n);
    const auto colon = text.find(':');
    if (colon == std::string::npos || colon == 0) {
      problem(offset, "FORMAT without 'name:' ('" + ulog_escape(text.substr(0, 40)) + "')");
      return;
    }
    UlogFormat format;
    format.name = text.substr(0, colon);
    std::size_t start = colon + 1;
    while (start < text.size()) {
      auto semi = text.find(';', start);
      if (semi == std::string::npos) semi = text.size();
      const std::string_view piece(text.data() + start, semi - start);
      if (!trim_spaces(piece).empty()) {
        auto field = parse_format_field(piece);
        if (!field) {
          problem(offset, "FORMAT " + ulog_escape(format.name) + ": malformed field '" +
                              ulog_escape(std::string(piece.substr(0, 40))) + "'");
          return;
        }
        format.fields.push_back(std::move(*field));
      }
      start = semi + 1;
    }
    out_.formats[format.name] = std::move(format);
  }

  // Flattens a format into basic fields. False (and a message in `error`) when a type is
  // unknown, nesting is too deep or the message would exceed 65535 bytes.
  bool flatten(const std::string& type_name, const std::string& prefix, int depth,
               std::vector<UlogField>& fields, std::size_t& size, std::string& error,
               std::size_t& steps) const {
    if (++steps > kMaxFlattenSteps) {
      error = "more than " + std::to_string(kMaxFlattenSteps) + " nested fields";
      return false;
    }
    if (depth > kMaxNesting) {
      error =
          "types nested deeper than " + std::to_string(kMaxNesting) + " (a type contains itself?)";
      return false;
    }
    const auto it = out_.formats.find(type_name);
    if (it == out_.formats.end()) {
      error = "no FORMAT for type '" + ulog_escape(type_name) + "'";
      return false;
    }
    for (const auto& f : it->second.fields) {
      const int count = std::max(1, f.array_size);
      const auto base = ulog_base_type(f.type_name);
      for (int i = 0; i < count; ++i) {
        std::string name = prefix + f.name;
        if (f.array_size > 1) name += "[" + std::to_string(i) + "]";
        if (base) {
          fields.push_back({name, *base, size});
          size += ulog_base_size(*base);
          if (size > 65535) {
            error = "message larger than 65535 bytes";
            return false;
          }
        } else if (!flatten(f.type_name, name + ".", depth + 1, fields, size, error, steps)) {
          return false;
        }
      }
    }
    return true;
  }

  void handle_add(std::size_t offset, const std::uint8_t* p, std::size_t n) {
    if (n < 4) {
      problem(offset, "ADD_LOGGED_MSG shorter than 4 bytes");
      return;
    }
    const int multi_id = p[0];
    const std::uint16_t msg_id = load<std::uint16_t>(p + 1);
    const std::string name(reinterpret_cast<const char*>(p + 3), n - 3);
    std::vector<UlogField> fields;
    std::size_t size = 0;
    std::string error;
    std::size_t steps = 0;
    if (!flatten(name, "", 0, fields, size, error, steps)) {
      problem(offset, "ADD_LOGGED_MSG " + ulog_escape(name) + ": " + error);
      subscriptions_.erase(msg_id);
      unusable_ids_.insert(msg_id);
      return;
    }
    // Padding at the end of a message is not logged.
    while (!fields.empty() && fields.back().name.rfind("_padding", 0) == 0) fields.pop_back();
    size = fields.empty() ? 0 : fields.back().offset + ulog_base_size(fields.back().type);
    std::size_t index = topics_.size();
    for (std::size_t i = 0; i < topics_.size(); ++i)
      if (topics_[i].name == name && topics_[i].multi_id == multi_id &&
          topics_[i].message_size == size)
        index = i;
    if (index == topics_.size()) {
      UlogTopic topic;
      topic.name = name;
      topic.multi_id = multi_id;
      topic.fields = std::move(fields);
      topic.message_size = size;
      topic.timestamp_field = topic.field_index("timestamp");
      topics_.push_back(std::move(topic));
    }
    subscriptions_[msg_id] = index;
    unusable_ids_.erase(msg_id);
  }

  void handle_data(std::size_t offset, const std::uint8_t* p, std::size_t n) {
    if (n < 2) {
      problem(offset, "DATA shorter than 2 bytes");
      return;
    }
    const std::uint16_t msg_id = load<std::uint16_t>(p);
    const auto it = subscriptions_.find(msg_id);
    if (it == subscriptions_.end()) {
      if (unusable_ids_.count(msg_id) == 0 && reported_ids_.insert(msg_id).second)
        problem(offset, "DATA for msg_id " + std::to_string(msg_id) +
                            ", which no ADD_LOGGED_MSG subscribed (further ones not reported)");
      else
        ++out_.problem_count;
      return;
    }
    UlogTopic& topic = topics_[it->second];
    if (n - 2 != topic.message_size) {
      problem(offset, "DATA for " + topic.name + " has " + std::to_string(n - 2) +
                          " bytes, its format says " + std::to_string(topic.message_size) +
                          "; skipped");
      return;
    }
    topic.data.insert(topic.data.end(), p + 2, p + n);
    if (topic.timestamp_field >= 0) {
      const std::size_t at = topic.fields[topic.timestamp_field].offset;
      if (at + 8 <= topic.message_size) {
        const std::uint64_t t = load<std::uint64_t>(p + 2 + at);
        if (t != 0 && t > out_.last_timestamp_us) out_.last_timestamp_us = t;
      }
    }
  }

  void finish() {
    if (in_definitions_) out_.definitions_end = size_;
    out_.topics = std::move(topics_);
    std::stable_sort(out_.topics.begin(), out_.topics.end(),
                     [](const UlogTopic& a, const UlogTopic& b) {
                       return a.name != b.name ? a.name < b.name : a.multi_id < b.multi_id;
                     });
  }

  const std::uint8_t* data_;
  std::size_t size_;
  UlogFile& out_;
  bool in_definitions_ = true;
  std::vector<UlogTopic> topics_;
  std::map<std::uint16_t, std::size_t> subscriptions_;
  std::set<std::uint16_t> unusable_ids_;
  std::set<std::uint16_t> reported_ids_;
};

}  // namespace

std::optional<UlogBaseType> ulog_base_type(std::string_view name) {
  static const std::pair<const char*, UlogBaseType> kTypes[] = {
      {"int8_t", UlogBaseType::kInt8},   {"uint8_t", UlogBaseType::kUint8},
      {"int16_t", UlogBaseType::kInt16}, {"uint16_t", UlogBaseType::kUint16},
      {"int32_t", UlogBaseType::kInt32}, {"uint32_t", UlogBaseType::kUint32},
      {"int64_t", UlogBaseType::kInt64}, {"uint64_t", UlogBaseType::kUint64},
      {"float", UlogBaseType::kFloat},   {"double", UlogBaseType::kDouble},
      {"bool", UlogBaseType::kBool},     {"char", UlogBaseType::kChar}};
  for (const auto& [n, t] : kTypes)
    if (name == n) return t;
  return std::nullopt;
}

std::size_t ulog_base_size(UlogBaseType type) {
  switch (type) {
    case UlogBaseType::kInt8:
    case UlogBaseType::kUint8:
    case UlogBaseType::kBool:
    case UlogBaseType::kChar: return 1;
    case UlogBaseType::kInt16:
    case UlogBaseType::kUint16: return 2;
    case UlogBaseType::kInt32:
    case UlogBaseType::kUint32:
    case UlogBaseType::kFloat: return 4;
    case UlogBaseType::kInt64:
    case UlogBaseType::kUint64:
    case UlogBaseType::kDouble: return 8;
  }
  return 1;
}

int UlogTopic::field_index(std::string_view field_name) const {
  for (std::size_t i = 0; i < fields.size(); ++i)
    if (fields[i].name == field_name) return static_cast<int>(i);
  return -1;
}

namespace {
template <typename R>
R field_value(const UlogTopic& topic, std::size_t sample, int field) {
  const UlogField& f = topic.fields.at(static_cast<std::size_t>(field));
  const std::uint8_t* p = topic.data.data() + sample * topic.message_size + f.offset;
  switch (f.type) {
    case UlogBaseType::kInt8: return static_cast<R>(load<std::int8_t>(p));
    case UlogBaseType::kUint8:
    case UlogBaseType::kBool: return static_cast<R>(load<std::uint8_t>(p));
    case UlogBaseType::kChar: return static_cast<R>(load<char>(p));
    case UlogBaseType::kInt16: return static_cast<R>(load<std::int16_t>(p));
    case UlogBaseType::kUint16: return static_cast<R>(load<std::uint16_t>(p));
    case UlogBaseType::kInt32: return static_cast<R>(load<std::int32_t>(p));
    case UlogBaseType::kUint32: return static_cast<R>(load<std::uint32_t>(p));
    case UlogBaseType::kInt64: return static_cast<R>(load<std::int64_t>(p));
    case UlogBaseType::kUint64: return static_cast<R>(load<std::uint64_t>(p));
    case UlogBaseType::kFloat: return static_cast<R>(load<float>(p));
    case UlogBaseType::kDouble: return static_cast<R>(load<double>(p));
  }
  return R{};
}
}  // namespace

double UlogTopic::as_double(std::size_t sample, int field) const {
  return field_value<double>(*this, sample, field);
}
std::int64_t UlogTopic::as_int64(std::size_t sample, int field) const {
  return field_value<std::int64_t>(*this, sample, field);
}
std::uint64_t UlogTopic::as_uint64(std::size_t sample, int field) const {
  return field_value<std::uint64_t>(*this, sample, field);
}
std::uint64_t UlogTopic::timestamp_us(std::size_t sample) const {
  return timestamp_field < 0 ? 0 : as_uint64(sample, timestamp_field);
}

std::optional<double> UlogValue::number() const {
  const auto base = ulog_base_type(type);
  if (!base || *base == UlogBaseType::kChar || raw.size() != ulog_base_size(*base))
    return std::nullopt;
  UlogTopic one;
  one.fields.push_back({"v", *base, 0});
  one.message_size = raw.size();
  one.data = raw;
  return one.as_double(0, 0);
}

const UlogTopic* UlogFile::find_topic(std::string_view name, int multi_id) const {
  for (const auto& t : topics)
    if (t.name == name && t.multi_id == multi_id) return &t;
  return nullptr;
}

std::vector<const UlogTopic*> UlogFile::topic_instances(std::string_view name) const {
  std::vector<const UlogTopic*> out;
  for (const auto& t : topics)
    if (t.name == name) out.push_back(&t);
  return out;
}

bool is_ulog(std::string_view bytes) {
  return bytes.size() >= sizeof kFileMagic && std::memcmp(bytes.data(), kFileMagic, 7) == 0;
}

UlogFile parse_ulog(std::string_view bytes, const std::string& path) {
  if (!is_ulog(bytes))
    throw ConfigError(path + ": not a PX4 ULog file (the first bytes are not the ULog magic)");
  if (bytes.size() < kHeaderSize)
    throw ConfigError(path + ": ULog file of " + std::to_string(bytes.size()) +
                      " bytes is shorter than its 16-byte header");
  UlogFile out;
  out.path = path;
  Parser(bytes, out).run();
  return out;
}

UlogFile read_ulog(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the ULog file");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return parse_ulog(bytes.str(), path);
}

std::string ulog_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
      ++i;
      continue;
    }
    // A well-formed UTF-8 sequence of a printable character (not a C1 control) stays.
    std::size_t len = c >= 0xf0 && c < 0xf5 ? 4 : c >= 0xe0 ? 3 : c >= 0xc2 && c < 0xe0 ? 2 : 0;
    if (c >= 0xf5) len = 0;
    bool ok = len > 0 && i + len <= text.size();
    for (std::size_t k = 1; ok && k < len; ++k)
      ok = (static_cast<unsigned char>(text[i + k]) & 0xc0) == 0x80;
    if (ok && len == 2 && c == 0xc2 && static_cast<unsigned char>(text[i + 1]) < 0xa0) ok = false;
    if (ok) {
      out.append(text.substr(i, len));
      i += len;
      continue;
    }
    char buf[8];
    switch (c) {
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default: std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(c)); out += buf;
    }
    ++i;
  }
  return out;
}

}  // namespace kestrel::models
