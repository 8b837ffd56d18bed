// The PX4 ULog reader: parse_ulog on arbitrary bytes (it throws only for a missing magic;
// damage is reported, never thrown), then everything that reads what it accepts: the
// pyulog-layout reports, the embedded event definitions (xz + JSON) and their decoding, and
// the trajectory made from the log (verify on a .ulg).
#include "models/trajectory/trajectory_ulog.hpp"
#include "models/ulog/px4_events.hpp"
#include "models/ulog/ulog.hpp"
#include "models/ulog/ulog_report.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace km = kestrel::models;
  // The magic is what the reader checks first; prefixing it half the time keeps the fuzzer
  // inside the message parser instead of spending most runs on the "not a ULog" refusal.
  std::string bytes(reinterpret_cast<const char*>(data), size);
  if (!bytes.empty() && (bytes[0] & 1) && !km::is_ulog(bytes))
    bytes.insert(0, std::string("ULog\x01\x12\x35\x01", 8));
  return kestrel_fuzz_one(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(),
                          [](const std::string& text) {
                            const km::UlogFile log = km::parse_ulog(text, "fuzz.ulg");
                            km::ulog_info_report(log, true);
                            std::optional<km::Px4EventDefinitions> events;
                            try {
                              events = km::Px4EventDefinitions::from_log(log);
                            } catch (const kestrel::ConfigError&) {}
                            km::UlogMessagesOptions options;
                            options.fallback_events = events ? &*events : nullptr;
                            km::ulog_messages_report(log, options);
                            km::px4_logged_events(log, events ? &*events : nullptr);
                            km::ulog_trajectory(log, {});
                          });
}
