#pragma once
// Errors a user can fix (a bad schedule, scene or parameter) are ConfigError: the message
// says what and where ("file.yaml:12: tasks[1].rate_hz: must be > 0 (got -3)").
// The command line turns them into exit code 2.
#include <stdexcept>
#include <string>

namespace kestrel {

class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace kestrel
