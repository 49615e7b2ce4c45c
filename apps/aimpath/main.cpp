// aimpath: the command-line front end. It composes the library stages; it holds no
// geometry. Exit codes and output formats: docs/formats.md.
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "aimpath/core/error.hpp"
#include "cli_common.hpp"

// The commands, in pipeline order, as `aimpath --help` lists them. Adding a command: one X(name)
// here (its factory make_<name>_command lives in cmd_<name>.cpp) and its source file in
// apps/aimpath/CMakeLists.txt.
#define AIMPATH_COMMANDS(X) \
  X(plane)                  \
  X(mesh)                   \
  X(plan)                   \
  X(reach)                  \
  X(smooth)                 \
  X(ik)                     \
  X(send)                   \
  X(listen)                 \
  X(demo)                   \
  AIMPATH_SIM_COMMANDS(X)   \
  AIMPATH_GUI_COMMANDS(X)

// The simulator exists only in a build with AIMPATH_BUILD_SIM.
#ifdef AIMPATH_HAS_SIM
#define AIMPATH_SIM_COMMANDS(X) X(sim)
#else
#define AIMPATH_SIM_COMMANDS(X)
#endif

// The console exists only in a build with AIMPATH_BUILD_GUI.
#ifdef AIMPATH_HAS_CONSOLE
#define AIMPATH_GUI_COMMANDS(X) X(console)
#else
#define AIMPATH_GUI_COMMANDS(X)
#endif

namespace aimpath::cli {
#define AIMPATH_DECLARE_COMMAND(name) Command make_##name##_command(CLI::App& parent);
AIMPATH_COMMANDS(AIMPATH_DECLARE_COMMAND)
#undef AIMPATH_DECLARE_COMMAND
}  // namespace aimpath::cli

int main(int argc, char** argv) {
  using namespace aimpath::cli;
  const int code = run_guarded([&]() -> int {
    CLI::App app{"aimpath: from seabed scans to manipulator tool paths (vehicle frame: "
                 "x forward, y left, z up; metres)",
                 "aimpath"};
    app.set_version_flag("--version", std::string("aimpath ") + AIMPATH_VERSION);
    app.require_subcommand(1);
    app.footer("Exit codes: 0 ok, 1 internal error, 2 usage, 3 invalid input file, "
               "4 cannot read/write a file, 5 processing failed, 6 (send) the controller refused the trajectory. See docs/formats.md.\n");

#define AIMPATH_MAKE_COMMAND(name) make_##name##_command,
    const CommandFactory factories[] = {AIMPATH_COMMANDS(AIMPATH_MAKE_COMMAND)};
#undef AIMPATH_MAKE_COMMAND
    std::vector<Command> commands;
    for (CommandFactory make : factories) commands.push_back(make(app));
    for (const Command& command : commands) add_quiet_flag(*command.app);

    // CLI11 reports an unknown first word as "a subcommand is required"; name it instead.
    if (argc > 1 && argv[1][0] != '-') {
      const std::string word = argv[1];
      bool known = false;
      for (const Command& command : commands) known = known || command.app->check_name(word);
      if (!known) throw UsageError("unknown command '" + word + "' (see --help)");
    }
    try {
      app.parse(argc, argv);
    } catch (const CLI::Success& e) {  // --help, --version: printed on stdout, exit 0
      return app.exit(e);
    }
    for (const Command& command : commands) {
      if (!command.app->parsed()) continue;
      const int code = command.run();
      // What went to stdout must have arrived (a full disk, a closed pipe): else exit 4.
      if (!flush_stdout()) throw aimpath::IoError("stdout: write failed");
      return code;
    }
    throw UsageError("no command given (see --help)");
  });
  // Output written on the way to an error, or by --help, is checked too.
  if (!flush_stdout() && code == kExitOk) {
    print_error("stdout: write failed");
    return kExitIo;
  }
  return code;
}
