// aimpath demo: the built-in scenario (operation/demo.hpp) end to end: the seabed scene with
// a pipe scanned, fitted and meshed, the three trajectory modes planned and checked against
// the exact geometry, each path carried to the paper's arm. Writes its files into --out and
// prints what it found; progress on stderr as the other long commands.
#include <iostream>
#include <memory>
#include <string>

#include "aimpath/operation/demo.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {

Command make_demo_command(CLI::App& parent) {
  auto args = std::make_shared<operation::DemoOptions>();
  auto out_dir = std::make_shared<std::string>(args->out_dir.string());
  CLI::App* app = parent.add_subcommand(
      "demo", "Scan the built-in seabed scene (with a pipe), fit the plane, mesh both scans, aim "
              "the camera at targets, plan the flat, transect and template paths, compare "
              "everything with the ground truth, and carry each path to the paper's 5-DOF arm "
              "(smooth, time, IK, validate)");
  app->add_option("--out", *out_dir, "Output directory (created if missing)")->capture_default_str();
  app->add_option("--seed", args->seed, "Seed of the scene's rough patch and of the scans' noise")
      ->capture_default_str();
  return Command{app, [args, out_dir]() -> int {
                   args->out_dir = *out_dir;
                   ProgressPrinter printer;  // stderr, for a demo over a second (--quiet: none)
                   args->progress = printer.listener();
                   const std::string report = operation::run_demo(*args);
                   args->progress = nullptr;
                   std::cout << report << std::flush;
                   return kExitOk;
                 }};
}

}  // namespace aimpath::cli
