// The operator's console: a window (GLFW, OpenGL 3.3 core, Dear ImGui) over one
// ConsoleModel: the 3D view of the scan, path and targets, the camera's picture, and the
// panels to set targets, plan, check and execute (docs/console.md).
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "aimpath/gui/console_model.hpp"

namespace aimpath::gui {

struct ConsoleOptions {
  std::string surface;     // a cloud or mesh to load at start; empty: none
  std::string connect;     // HOST:PORT of the arm's controller; empty: offline
  /// Live: the simulator of this scenario (a built-in name or a file) on a thread of the
  /// console's, its controller on a loopback port the console connects to (docs/console.md).
  std::optional<std::string> sim;
  std::string script;      // actions to play (gui/script.hpp); empty: none
  std::string screenshot;  // with a script: write the window here as PNG when it ends, and exit
  bool frame_stats = false;  // report frame times when the window closes
  int width = 1280;
  int height = 800;
  std::size_t max_display_faces = kDefaultDisplayFaces;  // the 3D view's level of detail (docs/console.md)
  /// Where the console's lines go (script progress, failures, frame times); the library
  /// itself prints nothing.
  std::function<void(const std::string&)> report;
};

/// Runs the console until its window is closed (or, with a script and a screenshot, until
/// the script has played and the screenshot is written). Returns 0, or 5 when a scripted
/// action failed (named by report as "FILE:LINE: ..."). Throws ScriptError (an
/// InputError) for a malformed script before any window opens; ProcessingError when no
/// window with OpenGL 3.3 core can be opened; InputError for a bad --connect, an unknown or
/// malformed --sim scenario, or --sim in a build without the simulator.
int run_console(const ConsoleOptions& options);

}  // namespace aimpath::gui
