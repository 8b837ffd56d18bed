// The fuzz targets without libFuzzer (any compiler): runs LLVMFuzzerTestOneInput on every
// file given (folders recursively; a missing path is noted and skipped), then on a fixed
// number of deterministic mutations of each, so `make test` exercises every reader on
// its corpus, the real data and every crash reproducer in tests/fuzz/regressions/.
//
//   fuzz_<reader>_replay [--mutations N] PATH...
//
// Mutations (xoshiro-like generator, fixed seed: the same runs every time): flip a byte,
// insert a token that broke a reader before ("1e300", "[", "<x>", ...), delete or repeat
// a range, cut the input short. Exit 0 when every run returns; a crash is the failure.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

namespace fs = std::filesystem;

struct Rng {
  std::uint64_t s = 0x9E3779B97F4A7C15ull;
  std::uint64_t next() {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return s;
  }
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(next() % n); }
};

const char* const kTokens[] = {
    "1e300", "-1e308", "1e155", "1e20", "9e9", "nan",   "inf", "0",  "-0", "[",
    "]",     "{",      "}",     ":",    "- ",  ",",     "\n",  "#",  "'",  "\"",
    "<x>",   "</x>",   "<",     ">",    "=",   "&amp;", "/",   "//", "-1", "99999999999999999999",
    " ",     "\t",     "\0",    "e",    "."};

std::string mutate(const std::string& base, Rng& rng) {
  std::string s = base;
  const int edits = 1 + static_cast<int>(rng.below(4));
  for (int e = 0; e < edits; ++e) {
    const std::size_t at = rng.below(s.size() + 1);
    switch (rng.below(5)) {
      case 0:
        if (!s.empty()) s[std::min(at, s.size() - 1)] ^= static_cast<char>(1 + rng.below(255));
        break;
      case 1: {
        const char* t = kTokens[rng.below(std::size(kTokens))];
        s.insert(at, t[0] == '\0' ? std::string(1, '\0') : std::string(t));
        break;
      }
      case 2: s.erase(at, rng.below(16)); break;
      case 3:
        if (at < s.size()) {
          const std::string piece = s.substr(at, 1 + rng.below(32));
          s.insert(at, piece + piece);
        }
        break;
      default: s.resize(at); break;
    }
  }
  return s;
}

void collect(const fs::path& p, std::vector<fs::path>* files) {
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    for (const auto& e : fs::recursive_directory_iterator(p, ec))
      if (e.is_regular_file()) files->push_back(e.path());
  } else if (fs::is_regular_file(p, ec)) {
    files->push_back(p);
  } else {
    std::printf("note: %s: not found, skipped\n", p.string().c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  long mutations = 0;
  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--mutations" && i + 1 < argc) {
      mutations = std::strtol(argv[++i], nullptr, 10);
    } else {
      collect(a, &files);
    }
  }
  std::sort(files.begin(), files.end());
  Rng rng;
  long runs = 0;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    ++runs;
    // Mutate at most the first 64 KiB (the large real files only set the start).
    const std::string base = bytes.substr(0, 64 * 1024);
    for (long m = 0; m < mutations; ++m) {
      const std::string x = mutate(base, rng);
      LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(x.data()), x.size());
      ++runs;
    }
  }
  std::printf("%zu inputs, %ld runs, no crash\n", files.size(), runs);
  return 0;
}
