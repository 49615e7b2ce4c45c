// aimpath console: the operator's console (a window: 3D view, camera, targets, plan,
// check, execute) over the operation stage, as the other commands are; --script plays a
// list of actions and --screenshot writes the window and exits (docs/console.md).
#include <iostream>
#include <memory>
#include <string>

#include "aimpath/gui/console.hpp"
#include "aimpath/gui/script.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {

Command make_console_command(CLI::App& parent) {
  auto options = std::make_shared<gui::ConsoleOptions>();
  CLI::App* app = parent.add_subcommand(
      "console", "The operator's console: 3D view, camera, targets, plan, check and execute "
                 "(GLFW, OpenGL 3.3, Dear ImGui)");
  app->add_option("--surface", options->surface, "A cloud or mesh to load at start (as plan --surface)");
  app->add_option("--connect", options->connect, "HOST:PORT of the arm's controller (else offline)");
  auto sim = std::make_shared<std::string>();
  CLI::Option* sim_option =
      app->add_option("--sim", *sim,
                      "Live: run the simulator of SCENARIO (a built-in name, as aimpath sim --scenario, or a file; "
                      "default pipeline-cleaning) in real time and work on it as on a vehicle: its sonar's scan, its "
                      "camera's video, its controller over loopback UDP")
          ->expected(0, 1);
  sim_option->excludes(app->get_option("--connect"))->excludes(app->get_option("--surface"));
  app->add_option("--script", options->script,
                  "Play these actions, one a line (docs/console.md):\n" + gui::script_verbs());
  app->add_option("--screenshot", options->screenshot,
                  "With --script: when it has played, write the window as PNG (and its view "
                  "matrices as .view.json beside it) and exit")
      ->check(output_file());
  app->add_flag("--frame-stats", options->frame_stats, "Report frame times on stderr at exit");
  app->add_option("--max-display-triangles", options->max_display_faces,
                  "Level of detail of the 3D view: draw at most this many triangles")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  return Command{app, [options, sim, sim_option]() -> int {
                   if (sim_option->count() > 0) options->sim = *sim;
                   if (!options->screenshot.empty() && options->script.empty())
                     throw UsageError("console: --screenshot needs --script");
                   check_outputs({{"--surface", options->surface}, {"--script", options->script}},
                                 {{"--screenshot", options->screenshot}});
                   options->report = [](const std::string& line) {
                     std::cerr << "aimpath: console: " << line << "\n" << std::flush;
                   };
                   return gui::run_console(*options);
                 }};
}

}  // namespace aimpath::cli
