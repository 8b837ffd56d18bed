#include "models/scene/mesh_check.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <vector>

#include "executive/base/error.hpp"
#include "executive/base/input_limits.hpp"

namespace kestrel::models {
namespace {

[[noreturn]] void fail(const std::string& path, std::size_t line, const std::string& what) {
  throw ConfigError(path + ":" + std::to_string(line) + ": " + what);
}

std::string shown(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 40))
    out +=
        (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) ? '?' : c;
  return "'" + out + "'";
}

std::vector<std::string_view> tokens(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

bool parse_number(std::string_view t, double* v) {
  const char* begin = t.data();
  const char* end = t.data() + t.size();
  if (begin != end && *begin == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, *v);
  return ec == std::errc() && ptr == end && std::isfinite(*v) &&
         std::fabs(*v) <= kMaxMeshFileCoordinate;
}

// Calls f(line_number, line) for each line; refuses control characters (binary garbage).
template <typename F>
void each_text_line(const std::string& bytes, const std::string& path, F&& f) {
  std::size_t line = 1, start = 0;
  for (std::size_t i = 0; i <= bytes.size(); ++i) {
    if (i == bytes.size() || bytes[i] == '\n') {
      std::string_view s(bytes.data() + start, i - start);
      if (!s.empty() && s.back() == '\r') s.remove_suffix(1);
      f(line, s);
      ++line;
      start = i + 1;
      continue;
    }
    const unsigned char c = static_cast<unsigned char>(bytes[i]);
    if (c < 0x20 && c != '\t' && c != '\r')
      fail(path, line, "not a text mesh file (control byte " + std::to_string(c) + ")");
  }
}

// One OBJ face/line reference "v", "v/t", "v//n" or "v/t/n": every index an integer,
// non-zero, and naming an element already declared (negative = counted from the last).
void check_obj_ref(std::string_view ref, const std::size_t counts[3], const std::string& path,
                   std::size_t line) {
  std::size_t part = 0, start = 0;
  for (std::size_t i = 0; i <= ref.size(); ++i) {
    if (i < ref.size() && ref[i] != '/') continue;
    if (part > 2)
      fail(path, line, "face reference with more than 3 parts (got " + shown(ref) + ")");
    const std::string_view t = ref.substr(start, i - start);
    if (t.empty()) {
      if (part != 1 || i == ref.size())  // only the texture index may be left out (v//n)
        fail(path, line, "face reference with an empty index (got " + shown(ref) + ")");
    } else {
      long long k = 0;
      const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), k);
      if (ec != std::errc() || ptr != t.data() + t.size() || k == 0)
        fail(path, line, "face index is not a non-zero integer (got " + shown(ref) + ")");
      const long long n = static_cast<long long>(counts[part]);
      if (k > n || k < -n)
        fail(path, line,
             "face index " + std::to_string(k) + " names no " +
                 (part == 0   ? "vertex"
                  : part == 1 ? "texture coordinate"
                              : "normal") +
                 " (" + std::to_string(n) + " declared so far)");
    }
    ++part;
    start = i + 1;
  }
}

void check_obj(const std::string& bytes, const std::string& path) {
  std::size_t counts[3] = {0, 0, 0};  // v, vt, vn
  std::size_t faces = 0;
  each_text_line(bytes, path, [&](std::size_t line, std::string_view s) {
    const auto t = tokens(s);
    if (t.empty() || t[0].front() == '#') return;
    const std::string_view k = t[0];
    auto numbers = [&](std::size_t lo, std::size_t hi) {
      if (t.size() - 1 < lo || t.size() - 1 > hi)
        fail(path, line,
             "'" + std::string(k) + "' needs " + std::to_string(lo) +
                 (lo == hi ? "" : ".." + std::to_string(hi)) + " numbers (got " +
                 std::to_string(t.size() - 1) + ")");
      for (std::size_t i = 1; i < t.size(); ++i) {
        double v = 0;
        if (!parse_number(t[i], &v))
          fail(path, line, "not a finite number within +-1e30 (got " + shown(t[i]) + ")");
      }
    };
    if (k == "v") {
      numbers(3, 7);
      ++counts[0];
    } else if (k == "vt") {
      numbers(1, 3);
      ++counts[1];
    } else if (k == "vn") {
      numbers(3, 3);
      ++counts[2];
    } else if (k == "f" || k == "l" || k == "p") {
      const std::size_t least = k == "f" ? 3 : k == "l" ? 2 : 1;
      if (t.size() - 1 < least)
        fail(path, line,
             "'" + std::string(k) + "' needs at least " + std::to_string(least) + " vertices");
      for (std::size_t i = 1; i < t.size(); ++i) check_obj_ref(t[i], counts, path, line);
      if (k == "f") ++faces;
    } else if (k == "o" || k == "g" || k == "s" || k == "usemtl" || k == "mtllib") {
      // Names only; the mesh is read from memory, so no material file is opened.
    } else {
      fail(path, line,
           "unknown OBJ statement " + shown(k) +
               " (known: v, vt, vn, f, l, p, o, g, s, usemtl, "
               "mtllib, #)");
    }
    if (counts[0] > kMaxItems || faces > kMaxItems)
      fail(path, line, "more than " + std::to_string(kMaxItems) + " vertices or faces");
  });
  if (faces == 0) throw ConfigError(path + ": the mesh has no faces ('f' lines)");
}

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

void check_stl_ascii(const std::string& bytes, const std::string& path) {
  // The grammar as a small state machine over lines:
  //   solid [name] { facet normal n n n / outer loop / vertex x y z (x3) / endloop /
  //   endfacet } endsolid [name], possibly several solids. Keywords in lower case only: assimp
  //   reads them case-sensitively, and an importer that fails leaks (docs/fuzzing.md).
  enum class Want { kSolid, kFacetOrEnd, kOuterLoop, kVertex, kEndLoop, kEndFacet };
  Want want = Want::kSolid;
  int vertices = 0;
  std::size_t facets = 0, last_line = 0;
  each_text_line(bytes, path, [&](std::size_t line, std::string_view s) {
    const auto t = tokens(s);
    if (t.empty()) return;
    last_line = line;
    auto expect = [&](bool ok, const char* what) {
      if (!ok)
        fail(path, line, std::string("ASCII STL: expected ") + what + " (got " + shown(s) + ")");
    };
    auto three_numbers = [&](std::size_t from) {
      expect(t.size() == from + 3, "three numbers");
      for (std::size_t i = from; i < t.size(); ++i) {
        double v = 0;
        expect(parse_number(t[i], &v), "finite numbers within +-1e30");
      }
    };
    switch (want) {
      case Want::kSolid:
        expect(t[0] == "solid", "'solid'");
        want = Want::kFacetOrEnd;
        break;
      case Want::kFacetOrEnd:
        if (t[0] == "endsolid") {
          want = Want::kSolid;
          break;
        }
        expect(t.size() >= 2 && t[0] == "facet" && t[1] == "normal",
               "'facet normal' or 'endsolid'");
        three_numbers(2);
        want = Want::kOuterLoop;
        break;
      case Want::kOuterLoop:
        expect(t.size() == 2 && t[0] == "outer" && t[1] == "loop", "'outer loop'");
        want = Want::kVertex;
        vertices = 0;
        break;
      case Want::kVertex:
        expect(t[0] == "vertex", "'vertex'");
        three_numbers(1);
        if (++vertices == 3) want = Want::kEndLoop;
        break;
      case Want::kEndLoop:
        expect(t.size() == 1 && t[0] == "endloop", "'endloop' after three vertices");
        want = Want::kEndFacet;
        break;
      case Want::kEndFacet:
        expect(t.size() == 1 && t[0] == "endfacet", "'endfacet'");
        if (++facets > kMaxItems) fail(path, line, "too many facets");
        want = Want::kFacetOrEnd;
        break;
    }
  });
  if (want != Want::kSolid) fail(path, last_line, "ASCII STL: the file ends inside a solid (cut?)");
  if (facets == 0) throw ConfigError(path + ": the mesh has no facets");
}

void check_stl_binary(const std::string& bytes, const std::string& path) {
  std::uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, 4);
  const std::uint64_t want = 84 + 50 * static_cast<std::uint64_t>(count);
  if (bytes.size() != want)
    throw ConfigError(path + ": binary STL of " + std::to_string(count) + " triangles must be " +
                      std::to_string(want) + " bytes (got " + std::to_string(bytes.size()) + ")");
  if (count == 0) throw ConfigError(path + ": the mesh has no triangles");
  for (std::uint32_t i = 0; i < count; ++i) {
    for (int k = 0; k < 12; ++k) {
      float f = 0;
      std::memcpy(&f, bytes.data() + 84 + 50 * static_cast<std::size_t>(i) + 4 * k, 4);
      if (!std::isfinite(f))
        throw ConfigError(path + ": binary STL triangle " + std::to_string(i) +
                          " holds a non-finite number");
    }
  }
}

}  // namespace

MeshFormat check_mesh_file(const std::string& bytes, const std::string& path) {
  const auto dot = path.find_last_of('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot);
  if (iequals(ext, ".obj")) {
    check_obj(bytes, path);
    return MeshFormat::kObj;
  }
  if (iequals(ext, ".stl")) {
    // Binary when the size matches the triangle count in the header; some binary files
    // start with "solid" too, so the size decides first.
    if (bytes.size() >= 84) {
      std::uint32_t count = 0;
      std::memcpy(&count, bytes.data() + 80, 4);
      if (bytes.size() == 84 + 50 * static_cast<std::uint64_t>(count)) {
        check_stl_binary(bytes, path);
        return MeshFormat::kStlBinary;
      }
    }
    if (bytes.compare(0, 5, "solid") == 0) {
      check_stl_ascii(bytes, path);
      return MeshFormat::kStlAscii;
    }
    if (bytes.size() >= 84) check_stl_binary(bytes, path);  // reports the size mismatch
    throw ConfigError(path + ": neither an ASCII STL ('solid ...') nor a binary STL");
  }
  throw ConfigError(path + ": mesh format '" + ext +
                    "' is not accepted (OBJ and STL only: other assimp importers crash or hang "
                    "on malformed files)");
}

}  // namespace kestrel::models
