// kestrel ulog: look inside a PX4 ULog (docs/logs.md).
//
//   kestrel ulog info FILE [-v]                       pyulog's `ulog_info` layout
//   kestrel ulog messages FILE [--raw] [--events DEFS] pyulog's `ulog_messages` layout
//   kestrel ulog dump FILE --topic NAME [--multi-id N] [--fields a,b,...]   CSV of one topic
//
// Damage in the file (truncation, bad bytes) is reported on stderr with its byte offset; the
// output covers what was read before it. Exit 0, or 2 for a file that is not a ULog.
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "executive/base/error.hpp"
#include "executive/cli/commands.hpp"
#include "models/ulog/px4_events.hpp"
#include "models/ulog/ulog.hpp"
#include "models/ulog/ulog_report.hpp"

namespace kestrel::cli {
namespace {

namespace km = kestrel::models;

struct UlogOptions {
  std::string file;
  bool verbose = false;
  bool raw = false;
  std::string events;
  std::string topic;
  int multi_id = 0;
  std::string fields;
};

void report_damage(const km::UlogFile& log) {
  for (const auto& d : log.damage)
    std::fprintf(stderr, "kestrel: %s: damaged at byte %zu: %s\n", log.path.c_str(), d.offset,
                 d.what.c_str());
  if (log.problem_count > 0) {
    std::fprintf(stderr, "kestrel: %s: %zu message(s) skipped for bad content, first:\n",
                 log.path.c_str(), log.problem_count);
    for (const auto& p : log.problems) std::fprintf(stderr, "  %s\n", p.c_str());
  }
}

int run_info(const UlogOptions& o) {
  const km::UlogFile log = km::read_ulog(o.file);
  std::fputs(km::ulog_info_report(log, o.verbose).c_str(), stdout);
  report_damage(log);
  return 0;
}

int run_messages(const UlogOptions& o) {
  const km::UlogFile log = km::read_ulog(o.file);
  std::unique_ptr<km::Px4EventDefinitions> fallback;
  if (!o.events.empty())
    fallback =
        std::make_unique<km::Px4EventDefinitions>(km::Px4EventDefinitions::from_file(o.events));
  km::UlogMessagesOptions options;
  options.raw = o.raw;
  options.fallback_events = fallback.get();
  const km::UlogMessagesReport report = km::ulog_messages_report(log, options);
  std::fputs(report.text.c_str(), stdout);
  if (report.undecoded_events > 0)
    std::fprintf(stderr,
                 "kestrel: %s: %zu PX4 event(s) not decoded: the log embeds no event definitions "
                 "(give a definitions file or a ULog that has them with --events)\n",
                 log.path.c_str(), report.undecoded_events);
  report_damage(log);
  return 0;
}

int run_dump(const UlogOptions& o) {
  const km::UlogFile log = km::read_ulog(o.file);
  const km::UlogTopic* topic = log.find_topic(o.topic, o.multi_id);
  if (topic == nullptr) {
    std::string names;
    for (const auto& t : log.topics) names += (names.empty() ? "" : ", ") + t.name;
    throw ConfigError(o.file + ": no topic '" + km::ulog_escape(o.topic) + "' instance " +
                      std::to_string(o.multi_id) + " (topics: " + names + ")");
  }
  std::vector<int> columns;
  if (o.fields.empty()) {
    for (std::size_t i = 0; i < topic->fields.size(); ++i)
      if (topic->fields[i].name.rfind("_padding", 0) != 0 &&
          topic->fields[i].name.find("._padding") == std::string::npos)
        columns.push_back(static_cast<int>(i));
  } else {
    std::stringstream list(o.fields);
    std::string name;
    while (std::getline(list, name, ',')) {
      const int index = topic->field_index(name);
      if (index < 0)
        throw ConfigError(o.file + ": topic " + o.topic + " has no field '" +
                          km::ulog_escape(name) + "'");
      columns.push_back(index);
    }
  }
  std::string line;
  for (std::size_t c = 0; c < columns.size(); ++c)
    line += (c ? "," : "") + topic->fields[static_cast<std::size_t>(columns[c])].name;
  std::printf("%s\n", line.c_str());
  char buf[40];
  for (std::size_t s = 0; s < topic->samples(); ++s) {
    line.clear();
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const auto& f = topic->fields[static_cast<std::size_t>(columns[c])];
      if (f.type == km::UlogBaseType::kFloat || f.type == km::UlogBaseType::kDouble)
        std::snprintf(buf, sizeof buf, "%.17g", topic->as_double(s, columns[c]));
      else if (f.type == km::UlogBaseType::kUint64)
        std::snprintf(buf, sizeof buf, "%llu",
                      static_cast<unsigned long long>(topic->as_uint64(s, columns[c])));
      else
        std::snprintf(buf, sizeof buf, "%lld",
                      static_cast<long long>(topic->as_int64(s, columns[c])));
      line += (c ? "," : "") + std::string(buf);
    }
    std::printf("%s\n", line.c_str());
  }
  report_damage(log);
  return 0;
}

}  // namespace

Command add_ulog_command(CLI::App& app) {
  auto options = std::make_shared<UlogOptions>();
  CLI::App* sub = app.add_subcommand("ulog", "Look inside a PX4 ULog flight log (.ulg)");
  sub->require_subcommand(1);
  CLI::App* info = sub->add_subcommand("info", "Topics, sizes, info messages (pyulog's ulog_info)");
  info->add_option("file", options->file, "ULog file")->required();
  info->add_flag("-v,--verbose", options->verbose, "Also perf counters and INFO_MULTIPLE values");
  CLI::App* messages = sub->add_subcommand(
      "messages", "Logged text messages and PX4 events (pyulog's ulog_messages)");
  messages->add_option("file", options->file, "ULog file")->required();
  messages->add_flag("--raw", options->raw,
                     "Print message text exactly as logged (default: control characters escaped)");
  messages->add_option("--events", options->events,
                       "Event definitions (.json, .json.xz, or a .ulg that embeds them) for a log "
                       "that embeds none");
  CLI::App* dump = sub->add_subcommand("dump", "One topic's samples as CSV (exact values)");
  dump->add_option("file", options->file, "ULog file")->required();
  dump->add_option("--topic", options->topic, "Topic name")->required();
  dump->add_option("--multi-id", options->multi_id, "Topic instance (default 0)");
  dump->add_option("--fields", options->fields, "Comma-separated fields (default all)");
  return [options, info, messages, dump] {
    if (info->parsed()) return run_info(*options);
    if (messages->parsed()) return run_messages(*options);
    if (dump->parsed()) return run_dump(*options);
    return 2;
  };
}

}  // namespace kestrel::cli
