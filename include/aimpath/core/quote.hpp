// Quoting what a user gave inside a message: a file name, a token, a JSON string, a CLI
// value. Whatever the input holds, the quoted text is short, valid UTF-8 and one line.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace aimpath {

/// The longest text quote() shows in full (bytes of the input).
inline constexpr std::size_t kQuoteMaxBytes = 60;

/// text in single quotes, safe to print: control characters become \n, \t, \r or \xNN,
/// bytes that are not valid UTF-8 become \xNN, a backslash becomes \\, and text longer
/// than max_bytes is cut after a whole character and marked "...' (N bytes)".
/// Example: quote("a\xff" "b") == "'a\\xffb'".
std::string quote(std::string_view text, std::size_t max_bytes = kQuoteMaxBytes);

/// Whether text is valid UTF-8 (what a JSON document may hold).
bool valid_utf8(std::string_view text);

/// The same escaping without quotes nor a cut: a whole message made printable (one line,
/// valid UTF-8). The last defence before a message reaches a terminal.
std::string printable(std::string_view text);

}  // namespace aimpath
