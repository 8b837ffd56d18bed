#pragma once
// Text reports of a ULog in the layout of PX4's reference reader (pyulog), so our reader can
// be checked against pyulog's published outputs line for line (docs/logs.md):
//   ulog_info_report      = `ulog_info [-v] FILE`: start and duration, dropouts, info
//                           messages (INFO_MULTIPLE with -v), every topic with multi id,
//                           message size, number of samples and bytes
//   ulog_messages_report  = `ulog_messages FILE`: the logged text messages, and for a PX4 log
//                           its decoded events, in time order
// Not for the real-time path.
#include <string>

#include "models/ulog/px4_events.hpp"
#include "models/ulog/ulog.hpp"

namespace kestrel::models {

std::string ulog_info_report(const UlogFile& log, bool verbose);

struct UlogMessagesOptions {
  // Print message text exactly as logged (pyulog does). Default: control characters and
  // malformed UTF-8 are escaped (\x1b ...), so a log cannot drive the terminal.
  bool raw = false;
  // Event definitions for a PX4 log that embeds none (pyulog downloads PX4's current ones;
  // we never go online). nullptr: such events are not decoded, see `undecoded_events`.
  const Px4EventDefinitions* fallback_events = nullptr;
};

struct UlogMessagesReport {
  std::string text;
  std::size_t undecoded_events = 0;  // events left out for want of definitions
};

UlogMessagesReport ulog_messages_report(const UlogFile& log, const UlogMessagesOptions& options);

}  // namespace kestrel::models
