#include "executive/cli/run_extensions.hpp"

namespace kestrel::cli {

std::vector<RunExtension>& run_extensions() {
  static std::vector<RunExtension> extensions;  // function-local: safe from static-init order
  return extensions;
}

}  // namespace kestrel::cli
