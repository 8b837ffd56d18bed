#include "models/ulog/px4_events.hpp"

#include <lzma.h>

#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "executive/base/error.hpp"
#include "models/ulog/python_format.hpp"

namespace kestrel::models {
namespace {

using Json = nlohmann::ordered_json;
constexpr std::size_t kMaxDecompressedBytes = 64u << 20;

struct BaseType {
  const char* name;
  std::size_t size;
  bool is_signed;
  bool is_float;
};
constexpr BaseType kBaseTypes[] = {
    {"uint8_t", 1, false, false},  {"int8_t", 1, true, false},    {"uint16_t", 2, false, false},
    {"int16_t", 2, true, false},   {"uint32_t", 4, false, false}, {"int32_t", 4, true, false},
    {"uint64_t", 8, false, false}, {"int64_t", 8, true, false},   {"float", 4, true, true}};

const BaseType* find_base(const std::string& name) {
  for (const auto& b : kBaseTypes)
    if (name == b.name) return &b;
  return nullptr;
}

// One unpacked argument: an integer (exact) or a float.
struct Value {
  bool is_float = false;
  long double integer = 0;  // holds any int64 / uint64 exactly
  double real = 0.0;
  std::string text() const {
    if (is_float) return python::float_repr(real);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0Lf", integer);
    return buf;
  }
};

Value unpack(const BaseType& type, const std::uint8_t* p, std::size_t available) {
  Value v;
  std::uint8_t bytes[8] = {0};
  std::memcpy(bytes, p, std::min(available, type.size));
  if (type.is_float) {
    float f;
    std::memcpy(&f, bytes, 4);
    v.is_float = true;
    v.real = f;
    return v;
  }
  std::uint64_t u = 0;
  std::memcpy(&u, bytes, 8);
  if (type.size < 8) u &= (std::uint64_t{1} << (8 * type.size)) - 1;
  if (type.is_signed && type.size < 8 && (u >> (8 * type.size - 1)) != 0)
    u |= ~((std::uint64_t{1} << (8 * type.size)) - 1);
  v.integer = type.is_signed ? static_cast<long double>(static_cast<std::int64_t>(u))
                             : static_cast<long double>(u);
  return v;
}

std::string strip_whitespace(const std::string& s) {
  const char* ws = " \t\n\r\x0b\x0c";
  const auto first = s.find_first_not_of(ws);
  if (first == std::string::npos) return {};
  return s.substr(first, s.find_last_not_of(ws) - first + 1);
}

}  // namespace

struct Px4EventDefinitions::Impl {
  Json json;
};

Px4EventDefinitions::Px4EventDefinitions() : impl_(std::make_unique<Impl>()) {}
Px4EventDefinitions::~Px4EventDefinitions() = default;
Px4EventDefinitions::Px4EventDefinitions(Px4EventDefinitions&&) noexcept = default;
Px4EventDefinitions& Px4EventDefinitions::operator=(Px4EventDefinitions&&) noexcept = default;

Px4EventDefinitions Px4EventDefinitions::from_json(const std::string& json_text,
                                                   const std::string& origin) {
  Px4EventDefinitions out;
  try {
    out.impl_->json = Json::parse(json_text);
  } catch (const std::exception& e) {
    throw ConfigError(origin + ": event definitions are not valid JSON (" + e.what() + ")");
  }
  const Json& j = out.impl_->json;
  if (!j.is_object() || !j.contains("version") || !j["version"].is_number_integer() ||
      j["version"].get<int>() < 1)
    throw ConfigError(origin + ": event definitions have no 'version' >= 1");
  return out;
}

Px4EventDefinitions Px4EventDefinitions::from_xz(const std::vector<std::uint8_t>& xz,
                                                 const std::string& origin) {
  lzma_stream stream = LZMA_STREAM_INIT;
  if (lzma_stream_decoder(&stream, 256u << 20, 0) != LZMA_OK)
    throw ConfigError(origin + ": cannot start the xz decoder");
  std::string text;
  std::vector<std::uint8_t> chunk(1u << 16);
  stream.next_in = xz.data();
  stream.avail_in = xz.size();
  lzma_ret ret = LZMA_OK;
  while (ret == LZMA_OK) {
    stream.next_out = chunk.data();
    stream.avail_out = chunk.size();
    ret = lzma_code(&stream, LZMA_FINISH);
    text.append(reinterpret_cast<const char*>(chunk.data()), chunk.size() - stream.avail_out);
    if (text.size() > kMaxDecompressedBytes) ret = LZMA_MEMLIMIT_ERROR;
  }
  lzma_end(&stream);
  if (ret != LZMA_STREAM_END)
    throw ConfigError(origin + ": event definitions are not a whole xz stream (liblzma code " +
                      std::to_string(static_cast<int>(ret)) + ")");
  return from_json(text, origin);
}

std::optional<Px4EventDefinitions> Px4EventDefinitions::from_log(const UlogFile& log) {
  const auto chunks = log.info_multiple.find("metadata_events");
  const auto hash = log.info.find("metadata_events_sha256");
  if (chunks == log.info_multiple.end() || chunks->second.empty() || hash == log.info.end())
    return std::nullopt;
  const std::string digest = hash->second.text();
  if (digest.size() > 64 || digest.empty()) return std::nullopt;
  for (char c : digest)
    if (!std::isalnum(static_cast<unsigned char>(c))) return std::nullopt;
  std::vector<std::uint8_t> xz;
  for (const auto& part : chunks->second.front())
    xz.insert(xz.end(), part.raw.begin(), part.raw.end());
  return from_xz(xz, log.path + " (metadata_events)");
}

Px4EventDefinitions Px4EventDefinitions::from_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the event definitions file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string bytes = buffer.str();
  if (is_ulog(bytes)) {
    auto definitions = from_log(parse_ulog(bytes, path));
    if (!definitions) throw ConfigError(path + ": this ULog embeds no event definitions");
    return std::move(*definitions);
  }
  if (bytes.size() >= 6 && std::memcmp(bytes.data(),
                                       "\xfd"
                                       "7zXZ",
                                       6) == 0)
    return from_xz(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), path);
  return from_json(bytes, path);
}

Px4Event Px4EventDefinitions::decode(std::uint32_t id, const std::uint8_t* arguments,
                                     std::size_t argument_bytes) const {
  Px4Event out;
  out.message = "[Unknown event with ID " + std::to_string(id) + "]";
  const Json& j = impl_->json;
  const std::string component_key = std::to_string((id >> 24) & 0xff);
  const std::string sub_key = std::to_string(id & 0xffffff);
  if (!j.contains("components") || !j["components"].is_object() ||
      !j["components"].contains(component_key))
    return out;
  const Json& component = j["components"][component_key];
  if (!component.is_object() || !component.contains("event_groups")) return out;
  const Json* event = nullptr;
  for (const auto& [group_name, group] : component["event_groups"].items()) {
    if (group.is_object() && group.contains("events") && group["events"].contains(sub_key)) {
      event = &group["events"][sub_key];
      out.group = group_name;
      break;
    }
  }
  if (event == nullptr || !event->is_object() || !event->contains("message") ||
      !(*event)["message"].is_string())
    return out;
  const std::string space = component.contains("namespace") && component["namespace"].is_string()
                                ? component["namespace"].get<std::string>()
                                : "";

  // Unpack the arguments; an enum argument keeps a pointer to its definition.
  struct Argument {
    Value value;
    const Json* enumeration = nullptr;
  };
  std::vector<Argument> values;
  std::size_t offset = 0;
  if (event->contains("arguments") && (*event)["arguments"].is_array()) {
    for (const auto& arg : (*event)["arguments"]) {
      const std::string type = arg.value("type", "");
      Argument a;
      const BaseType* base = find_base(type);
      if (base == nullptr) {
        const std::string full = type.find("::") != std::string::npos ? type : space + "::" + type;
        const auto sep = full.find("::");
        const std::string enum_space = full.substr(0, sep);
        const std::string enum_name = full.substr(sep + 2);
        for (const auto& [cid, comp] : j["components"].items()) {
          if (comp.value("namespace", "") == enum_space && comp.contains("enums") &&
              comp["enums"].contains(enum_name)) {
            a.enumeration = &comp["enums"][enum_name];
            break;
          }
        }
        if (a.enumeration != nullptr) base = find_base(a.enumeration->value("type", ""));
        if (base == nullptr) return out;  // a type we cannot size: the rest cannot be read
      }
      a.value = unpack(*base, arguments + std::min(offset, argument_bytes),
                       offset < argument_bytes ? argument_bytes - offset : 0);
      offset += base->size;
      values.push_back(a);
    }
  }
  auto display = [&](const Argument& a) -> std::string {
    if (a.enumeration == nullptr) return a.value.text();
    const Json& e = *a.enumeration;
    const auto integer = static_cast<std::uint64_t>(a.value.integer < 0 ? 0 : a.value.integer);
    const bool has_entries = e.contains("entries") && e["entries"].is_object();
    auto description_of = [&](std::uint64_t v) -> std::optional<std::string> {
      if (!has_entries) return std::nullopt;
      const std::string key = std::to_string(v);
      if (!e["entries"].contains(key)) return std::nullopt;
      return e["entries"][key].value("description", "");
    };
    if (e.value("is_bitfield", false)) {
      const BaseType* base = find_base(e.value("type", ""));
      std::string text;
      bool had = false;
      for (std::size_t bit = 0; base != nullptr && bit < base->size * 8; ++bit) {
        const std::uint64_t mask = std::uint64_t{1} << bit;
        if ((integer & mask) == 0) continue;
        if (had) text += "|";
        const auto d = description_of(mask);
        text += d ? *d : "(unknown: " + a.value.text() + ")";
        had = true;
      }
      return text;
    }
    const auto d = description_of(integer);
    return d ? *d : "(unknown: " + a.value.text() + ")";
  };

  std::string msg = (*event)["message"].get<std::string>();
  std::size_t i = 0;
  while (i < msg.size()) {
    if (msg[i] == '\\') {
      msg.erase(i, 1);
      ++i;
      continue;
    }
    if (msg[i] == '<') {
      // <name[ attr="value"]>content</name>
      std::size_t k = i + 1;
      while (k < msg.size() && msg[k] >= 'a' && msg[k] <= 'z') ++k;
      const std::string tag = msg.substr(i + 1, k - i - 1);
      std::string attr_value;
      bool has_attr = false;
      bool ok = !tag.empty();
      if (ok && k < msg.size() && msg[k] == ' ') {
        std::size_t a = k + 1;
        while (a < msg.size() && msg[a] >= 'a' && msg[a] <= 'z') ++a;
        if (a > k + 1 && a + 1 < msg.size() && msg[a] == '=' && msg[a + 1] == '"') {
          const auto close = msg.find('"', a + 2);
          if (close == std::string::npos) {
            ok = false;
          } else {
            attr_value = msg.substr(a + 2, close - a - 2);
            has_attr = true;
            k = close + 1;
          }
        } else {
          ok = false;
        }
      }
      ok = ok && k < msg.size() && msg[k] == '>' && k + 1 < msg.size();
      const std::size_t content_start = k + 1;
      const std::size_t end_tag =
          ok ? msg.find("</" + tag + ">", content_start) : std::string::npos;
      if (!ok || end_tag == std::string::npos) {
        ++i;
        continue;
      }
      std::string content = msg.substr(content_start, end_tag - content_start);
      std::size_t skip = 0;
      if (tag == "profile") {
        const std::string profile = has_attr ? attr_value : "";
        const bool remove =
            !profile.empty() && profile[0] == '!' ? profile.substr(1) == "dev" : profile != "dev";
        if (remove) content.clear();
      } else if (tag == "a") {
        content = has_attr ? attr_value : content;
        skip = content.size();
      } else if (tag == "param") {
        skip = content.size();
      } else {
        content.clear();
      }
      msg = msg.substr(0, i) + content + msg.substr(end_tag + tag.size() + 3);
      i += skip;
      continue;
    }
    if (msg[i] == '{') {
      const auto close = msg.find('}', i);
      if (close == std::string::npos) {
        ++i;
        continue;
      }
      const std::string spec = msg.substr(i + 1, close - i - 1);
      std::size_t p = 0;
      while (p < spec.size() && std::isdigit(static_cast<unsigned char>(spec[p]))) ++p;
      std::string decimals;
      bool has_decimals = false;
      bool valid = p > 0;
      std::size_t q = p;
      if (valid && q < spec.size() && spec[q] == ':') {
        ++q;
        if (q < spec.size() && spec[q] == '.') {
          std::size_t d = q + 1;
          while (d < spec.size() && std::isdigit(static_cast<unsigned char>(spec[d]))) ++d;
          if (d > q + 1) {
            decimals = spec.substr(q + 1, d - q - 1);
            has_decimals = true;
            q = d;
          }
        }
      }
      const std::string unit = valid ? spec.substr(q) : "";
      valid = valid && (unit.empty() || unit == "m" || unit == "m_v" || unit == "m/s" ||
                        unit == "m^2" || unit == "C");
      const int index = valid && p < 9 ? std::atoi(spec.substr(0, p).c_str()) - 1 : -1;
      if (!valid || index < 0 || index >= static_cast<int>(values.size())) {
        ++i;
        continue;
      }
      const Argument& a = values[static_cast<std::size_t>(index)];
      std::string text;
      if (has_decimals && a.enumeration == nullptr) {
        char buf[64];
        const double number =
            a.value.is_float ? a.value.real : static_cast<double>(a.value.integer);
        std::snprintf(buf, sizeof buf, "%.*f", std::min(std::atoi(decimals.c_str()), 30), number);
        text = buf;
      } else {
        text = display(a);
      }
      if (!unit.empty()) text += " " + (unit == "m_v" ? std::string("m") : unit);
      msg = msg.substr(0, i) + text + msg.substr(close + 1);
      i += text.size();
      continue;
    }
    ++i;
  }
  out.message = strip_whitespace(msg);
  out.known = true;
  return out;
}

std::vector<Px4Event> px4_logged_events(const UlogFile& log,
                                        const Px4EventDefinitions* definitions) {
  std::vector<Px4Event> out;
  const UlogTopic* topic = log.find_topic("event", 0);
  if (topic == nullptr) return out;
  const int id_field = topic->field_index("id");
  const int level_field = topic->field_index("log_levels");
  int first_argument = topic->field_index("arguments[0]");
  if (first_argument < 0) first_argument = topic->field_index("arguments");
  if (id_field < 0 || level_field < 0) return out;
  std::size_t argument_count = 0;
  while (first_argument >= 0 &&
         topic->field_index("arguments[" + std::to_string(argument_count) + "]") >= 0)
    ++argument_count;
  if (first_argument >= 0 && argument_count == 0) argument_count = 1;
  for (std::size_t s = 0; s < topic->samples(); ++s) {
    const int level = static_cast<int>((topic->as_uint64(s, level_field) >> 4) & 0xf);
    if (level >= 8) continue;
    std::vector<std::uint8_t> arguments(argument_count);
    for (std::size_t a = 0; a < argument_count; ++a)
      arguments[a] =
          static_cast<std::uint8_t>(topic->as_uint64(s, first_argument + static_cast<int>(a)));
    const auto id = static_cast<std::uint32_t>(topic->as_uint64(s, id_field));
    Px4Event event;
    if (definitions != nullptr) {
      event = definitions->decode(id, arguments.data(), arguments.size());
    } else {
      event.message = "[Unknown event with ID " + std::to_string(id) + "]";
    }
    event.timestamp_us = topic->timestamp_us(s);
    event.log_level = level;
    out.push_back(std::move(event));
  }
  return out;
}

}  // namespace kestrel::models
