#pragma once
// Text from a user's file or command line made safe to print: a message must never carry a
// file's raw bytes to the terminal (an escape sequence, a NUL, half a UTF-8 character).
// Printable ASCII and well-formed UTF-8 characters stay; newline and tab stay (messages may
// span lines); every other byte becomes \xHH. The command line passes every error message
// through it (executive/cli/main.cpp).
#include <string>
#include <string_view>

namespace kestrel {

std::string printable(std::string_view text);

}  // namespace kestrel
