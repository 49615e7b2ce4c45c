// The console's scripts: a list of operator actions, one a line, for demos and tests
// (the format: docs/console.md). A script is parsed whole before anything runs, so a bad
// line is reported at once, as "FILE:LINE: what".
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "aimpath/core/error.hpp"

namespace aimpath::gui {

/// A malformed or unreadable script: one line "FILE:LINE: what is wrong" (an InputError:
/// the command exits 3).
class ScriptError : public InputError {
 public:
  using InputError::InputError;
};

/// One action: its verb and arguments as written, and its 1-based line.
struct ScriptAction {
  std::string verb;
  std::vector<std::string> args;
  int line = 0;
  /// args[i] as a number (checked when parsed).
  double number(std::size_t i) const;
};

struct Script {
  std::string source;  // the file name, for messages
  std::vector<ScriptAction> actions;
};

/// Parses text; blank lines and '#' comments are skipped, a quoted argument "..." may hold
/// spaces. Throws ScriptError naming source and the line for an unknown verb, a wrong
/// number of arguments or a value that does not parse.
Script parse_script(std::string_view text, const std::string& source);

/// Reads and parses a script file. Throws ScriptError ("FILE: cannot read") when it cannot
/// be read.
Script read_script(const std::filesystem::path& path);

/// The verbs, each with its arguments, one per line (for --help and docs).
std::string script_verbs();

}  // namespace aimpath::gui
