#include "models/ulog/python_format.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace kestrel::models::python {
namespace {

char quote_for(std::string_view s) {
  return s.find('\'') != std::string_view::npos && s.find('"') == std::string_view::npos ? '"'
                                                                                         : '\'';
}

void append_hex(std::string& out, unsigned value, int width, char prefix) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "\\%c%0*x", prefix, width, value);
  out += buf;
}

}  // namespace

std::string float_repr(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  if (value == 0.0) return std::signbit(value) ? "-0.0" : "0.0";
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof buf, value, std::chars_format::scientific);
  std::string s(buf, result.ptr);
  std::string out;
  if (s[0] == '-') {
    out = "-";
    s.erase(0, 1);
  }
  const auto e = s.find('e');
  const int exponent = std::atoi(s.c_str() + e + 1);
  std::string digits;
  for (std::size_t i = 0; i < e; ++i)
    if (s[i] != '.') digits += s[i];
  if (exponent >= -4 && exponent < 16) {
    if (exponent >= 0) {
      const std::size_t int_len = static_cast<std::size_t>(exponent) + 1;
      if (digits.size() <= int_len) {
        out += digits + std::string(int_len - digits.size(), '0') + ".0";
      } else {
        out += digits.substr(0, int_len) + "." + digits.substr(int_len);
      }
    } else {
      out += "0." + std::string(static_cast<std::size_t>(-exponent - 1), '0') + digits;
    }
  } else {
    out += digits.substr(0, 1);
    if (digits.size() > 1) out += "." + digits.substr(1);
    char exp_text[16];
    std::snprintf(exp_text, sizeof exp_text, "e%c%02d", exponent < 0 ? '-' : '+',
                  std::abs(exponent));
    out += exp_text;
  }
  return out;
}

namespace {

// One byte as Python's repr() writes it inside a quoted str or bytes literal: the named
// escapes, \xNN for controls and bytes >= 0x7f, else the byte itself.
void append_escaped_byte(std::string& out, unsigned char c, char quote) {
  if (c == '\\')
    out += "\\\\";
  else if (c == static_cast<unsigned char>(quote))
    out += std::string("\\") + quote;
  else if (c == '\n')
    out += "\\n";
  else if (c == '\r')
    out += "\\r";
  else if (c == '\t')
    out += "\\t";
  else if (c < 0x20 || c >= 0x7f)
    append_hex(out, c, 2, 'x');
  else
    out += static_cast<char>(c);
}

}  // namespace

std::string str_repr(std::string_view utf8) {
  const char quote = quote_for(utf8);
  std::string out(1, quote);
  std::size_t i = 0;
  while (i < utf8.size()) {
    const auto c = static_cast<unsigned char>(utf8[i]);
    if (c < 0x80) {
      append_escaped_byte(out, c, quote);
      ++i;
      continue;
    }
    // Decode one UTF-8 sequence; a malformed byte becomes U+FFFD (as errors='replace').
    std::size_t len = c >= 0xf0 && c < 0xf5   ? 4
                      : c >= 0xe0 && c < 0xf0 ? 3
                      : c >= 0xc2 && c < 0xe0 ? 2
                                              : 0;
    bool ok = len > 0 && i + len <= utf8.size();
    unsigned cp = len == 2 ? c & 0x1f : len == 3 ? c & 0x0f : c & 0x07;
    for (std::size_t k = 1; ok && k < len; ++k) {
      const auto cc = static_cast<unsigned char>(utf8[i + k]);
      ok = (cc & 0xc0) == 0x80;
      cp = (cp << 6) | (cc & 0x3f);
    }
    if (!ok) {
      out += "\xef\xbf\xbd";
      ++i;
      continue;
    }
    // Python's non-printable characters in this range: C1 controls, no-break space, soft hyphen.
    if (cp < 0xa1 || cp == 0xad)
      append_hex(out, cp, 2, 'x');
    else
      out.append(utf8.substr(i, len));
    i += len;
  }
  return out + quote;
}

std::string bytes_repr(std::string_view bytes) {
  const char quote = quote_for(bytes);
  std::string out = std::string("b") + quote;
  for (const char ch : bytes) {
    append_escaped_byte(out, static_cast<unsigned char>(ch), quote);
  }
  return out + quote;
}

}  // namespace kestrel::models::python
