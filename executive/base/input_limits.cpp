#include "executive/base/input_limits.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "executive/base/error.hpp"

namespace kestrel {

std::string read_file_limited(const std::string& path, std::size_t max_bytes, const char* what) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw ConfigError(path + ": cannot open " + what);
  const std::streamoff size = in.tellg();
  // A pipe or a special file reports no size: read at most max_bytes + 1 and check.
  if (size > 0 && static_cast<std::uintmax_t>(size) > max_bytes)
    throw ConfigError(path + ": " + std::to_string(size) + " bytes, more than the " +
                      std::to_string(max_bytes) + " a " + what + " may have");
  in.seekg(0);
  std::string text;
  if (size > 0) text.reserve(static_cast<std::size_t>(size));
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes)
      throw ConfigError(path + ": more than the " + std::to_string(max_bytes) + " bytes a " + what +
                        " may have");
  }
  return text;
}

bool seconds_to_ns_checked(double s, double max_s, std::int64_t* ns) {
  if (!std::isfinite(s) || std::fabs(s) > max_s || max_s > 9.0e9) return false;
  *ns = static_cast<std::int64_t>(std::llround(s * 1e9));
  return true;
}

}  // namespace kestrel
