#pragma once
// PX4 events: the `event` topic of a ULog holds an event id, up to 25 bytes of arguments and
// a log level; the text comes from event definitions (libevents JSON, xz-compressed), which
// a PX4 log embeds as the INFO_MULTIPLE `metadata_events` (with `metadata_events_sha256`).
//
// Message templates (libevents rules): '\' escapes the next character; tags
// <profile name="[!]dev">..</profile> (kept for the "dev" profile), <a [href="URL"]>..</a>
// (replaced by the URL), <param>NAME</param> (replaced by NAME), any other tag dropped with
// its content; arguments {N[:.D][UNIT]}, N 1-based, D decimals, UNIT m|m_v|m/s|m^2|C
// (m_v printed as m); enum arguments print their entry's description, bitfields join their
// bits with '|'. Not for the real-time path.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "models/ulog/ulog.hpp"

namespace kestrel::models {

struct Px4Event {
  std::uint64_t timestamp_us = 0;
  int log_level = 0;    // 0 EMERGENCY .. 7 DEBUG (internal level: the high nibble)
  std::string message;  // formatted; "[Unknown event with ID N]" when not defined
  std::string group;    // "default", "arming_check", ... ("" when not defined)
  bool known = false;
};

class Px4EventDefinitions {
 public:
  // From libevents JSON text. Throws ConfigError (naming `origin`) on bad JSON or version.
  static Px4EventDefinitions from_json(const std::string& json_text, const std::string& origin);
  // From xz-compressed JSON (at most 64 MiB decompressed). Throws ConfigError.
  static Px4EventDefinitions from_xz(const std::vector<std::uint8_t>& xz,
                                     const std::string& origin);
  // The definitions a log embeds; nullopt when it carries none.
  static std::optional<Px4EventDefinitions> from_log(const UlogFile& log);
  // A definitions file: .json, .json.xz or a .ulg that embeds them. Throws ConfigError.
  static Px4EventDefinitions from_file(const std::string& path);

  Px4EventDefinitions();
  ~Px4EventDefinitions();
  Px4EventDefinitions(Px4EventDefinitions&&) noexcept;
  Px4EventDefinitions& operator=(Px4EventDefinitions&&) noexcept;

  // Formats one event; known = false when the id is not defined.
  Px4Event decode(std::uint32_t id, const std::uint8_t* arguments,
                  std::size_t argument_bytes) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Every record of the log's `event` topic (instance 0), decoded; events with an internal log
// level >= 8 (protocol) are left out. Without definitions every event is unknown.
std::vector<Px4Event> px4_logged_events(const UlogFile& log,
                                        const Px4EventDefinitions* definitions);

}  // namespace kestrel::models
