#pragma once
// Python's text forms, for output that must match PX4's reference reader (pyulog) byte for
// byte: repr() of a float, a str and a bytes object. Internal to models/ulog.
#include <string>
#include <string_view>

namespace kestrel::models::python {

// repr(float): the shortest digits that round-trip, "2.5", "0.0001", "1e-05", "1e+16", "nan".
std::string float_repr(double value);
// repr(str) of UTF-8 text: quotes chosen as Python does, \\ \n \r \t and \xNN for controls;
// other printable characters as they are.
std::string str_repr(std::string_view utf8);
// repr(bytes): b'...' with \xNN for anything outside printable ASCII.
std::string bytes_repr(std::string_view bytes);

}  // namespace kestrel::models::python
