#include "models/ulog/ulog_report.hpp"

#include <algorithm>
#include <cstdio>
#include <numeric>

#include "models/ulog/python_format.hpp"

namespace kestrel::models {
namespace {

// pyulog's rendering of a value: str(value) for a top-level info, repr(value) inside a list.
std::string value_text(const UlogValue& v, bool repr) {
  const std::string raw(v.raw.begin(), v.raw.end());
  if (v.is_string()) return repr ? python::str_repr(raw) : raw;
  const auto base = ulog_base_type(v.type);
  if (!base || v.raw.size() != ulog_base_size(*base)) return python::bytes_repr(raw);
  switch (*base) {
    case UlogBaseType::kChar: return python::bytes_repr(raw);
    case UlogBaseType::kBool: return v.raw[0] != 0 ? "True" : "False";
    case UlogBaseType::kFloat:
    case UlogBaseType::kDouble: return python::float_repr(*v.number());
    default: break;
  }
  UlogTopic one;
  one.fields.push_back({"v", *base, 0});
  one.message_size = v.raw.size();
  one.data = v.raw;
  char buf[32];
  if (*base == UlogBaseType::kUint64)
    std::snprintf(buf, sizeof buf, "%llu", static_cast<unsigned long long>(one.as_uint64(0, 0)));
  else
    std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(one.as_int64(0, 0)));
  return buf;
}

// h:mm:ss of int(microseconds / 1e6), computed in double as pyulog does.
std::string clock_text(double microseconds) {
  const auto seconds = static_cast<long long>(microseconds / 1e6);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", seconds / 3600, (seconds / 60) % 60,
                seconds % 60);
  return buf;
}

std::string level_name(int level) {
  static const char* kNames[] = {"EMERGENCY", "ALERT", "CRITICAL", "ERROR",    "WARNING",
                                 "NOTICE",    "INFO",  "DEBUG",    "PROTOCOL", "DISABLED"};
  return level >= 0 && level < 10 ? kNames[level] : "UNKNOWN";
}

}  // namespace

std::string ulog_info_report(const UlogFile& log, bool verbose) {
  std::string out;
  char line[512];
  out += "Logging start time: " + clock_text(static_cast<double>(log.start_timestamp_us)) +
         ", duration: " +
         clock_text(static_cast<double>(log.last_timestamp_us - log.start_timestamp_us)) + "\n";
  if (log.dropouts.empty()) {
    out += "No Dropouts\n";
  } else {
    long long total = 0;
    int longest = 0;
    for (const auto& d : log.dropouts) {
      total += d.duration_ms;
      longest = std::max<int>(longest, d.duration_ms);
    }
    std::snprintf(line, sizeof line,
                  "Dropouts: count: %zu, total duration: %.1f s, max: %d ms, mean: %lld ms\n",
                  log.dropouts.size(), static_cast<double>(total) / 1000.0, longest,
                  static_cast<long long>(static_cast<double>(total) /
                                         static_cast<double>(log.dropouts.size())));
    out += line;
  }
  // pyulog prints "SW Version: vX.Y.Z" only for a release tag in ver_sw_release (byte 0 >= 64).
  const auto release = log.info.find("ver_sw_release");
  if (release != log.info.end() && release->second.number()) {
    const auto v = static_cast<std::uint64_t>(*release->second.number());
    const unsigned type = v & 0xff;
    if (type >= 64) {
      const char* kind = type < 128   ? " (alpha)"
                         : type < 192 ? " (beta)"
                         : type < 255 ? " (RC)"
                                      : "";
      std::snprintf(
          line, sizeof line, "SW Version: v%u.%u.%u%s\n", static_cast<unsigned>((v >> 24) & 0xff),
          static_cast<unsigned>((v >> 16) & 0xff), static_cast<unsigned>((v >> 8) & 0xff), kind);
      out += line;
    }
  }
  out += "Info Messages:\n";
  for (const auto& [key, value] : log.info)
    if (key.rfind("perf_", 0) != 0 || verbose)
      out += " " + key + ": " + ulog_escape(value_text(value, false)) + "\n";
  if (!log.info_multiple.empty()) {
    if (verbose) {
      out += "Info Multiple Messages:\n";
      for (const auto& [key, lists] : log.info_multiple) {
        out += " " + key + ": [";
        for (std::size_t i = 0; i < lists.size(); ++i) {
          out += i ? ", [" : "[";
          for (std::size_t k = 0; k < lists[i].size(); ++k)
            out += (k ? ", " : "") + value_text(lists[i][k], true);
          out += "]";
        }
        out += "]\n";
      }
    } else {
      out += "Info Multiple Messages: ";
      bool first = true;
      for (const auto& [key, lists] : log.info_multiple) {
        out += (first ? "[" : ", [") + key + ": " + std::to_string(lists.size()) + "]";
        first = false;
      }
      out += "\n";
    }
  }
  out += "\n";
  std::snprintf(line, sizeof line, "%-41s %7s, %-10s\n", "Name (multi id, message size in bytes)",
                "number of data points", "total bytes");
  out += line;
  // pyulog sorts by the name with the multi id appended as text.
  std::vector<const UlogTopic*> topics;
  for (const auto& t : log.topics)
    if (t.samples() > 0) topics.push_back(&t);
  std::stable_sort(topics.begin(), topics.end(), [](const UlogTopic* a, const UlogTopic* b) {
    return a->name + std::to_string(a->multi_id) < b->name + std::to_string(b->multi_id);
  });
  for (const UlogTopic* t : topics) {
    const std::string name_id =
        t->name + " (" + std::to_string(t->multi_id) + ", " + std::to_string(t->message_size) + ")";
    std::snprintf(line, sizeof line, " %-40s %7zu %10zu\n", name_id.c_str(), t->samples(),
                  t->samples() * t->message_size);
    out += line;
  }
  return out;
}

UlogMessagesReport ulog_messages_report(const UlogFile& log, const UlogMessagesOptions& options) {
  struct Line {
    std::uint64_t t;
    std::string level;
    std::string text;
  };
  std::vector<Line> lines;
  UlogMessagesReport report;
  const auto sys_name = log.info.find("sys_name");
  const bool px4 = sys_name != log.info.end() && sys_name->second.text() == "PX4";
  bool have_definitions = false;
  if (px4) {
    std::optional<Px4EventDefinitions> embedded = Px4EventDefinitions::from_log(log);
    const Px4EventDefinitions* definitions = embedded ? &*embedded : options.fallback_events;
    have_definitions = definitions != nullptr;
    const std::vector<Px4Event> events = px4_logged_events(log, definitions);
    if (have_definitions) {
      for (const auto& e : events)
        if (!e.known || e.group == "default")
          lines.push_back({e.timestamp_us, level_name(e.log_level), e.message});
    } else {
      report.undecoded_events = events.size();
    }
  }
  for (const auto& m : log.logged) {
    if (m.tagged) continue;
    std::string text = m.text;
    // PX4 logs a string twin, ending in a tab, of each event; the decoded event replaces it.
    if (px4 && !text.empty() && text.back() == '\t') {
      if (have_definitions) continue;
      text.pop_back();
    }
    const int level = m.level >= '0' && m.level <= '7' ? m.level - '0' : -1;
    lines.push_back({m.timestamp_us, level_name(level), std::move(text)});
  }
  if (px4)
    std::stable_sort(lines.begin(), lines.end(),
                     [](const Line& a, const Line& b) { return a.t < b.t; });
  for (const auto& l : lines)
    report.text += clock_text(static_cast<double>(l.t)) + " " + l.level + ": " +
                   (options.raw ? l.text : ulog_escape(l.text)) + "\n";
  return report;
}

}  // namespace kestrel::models
