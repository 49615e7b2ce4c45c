// aimpath sim: a rehearsal of a whole supervised operation on the simulated vehicle, arm
// and work site (rehearsal/rehearsal.hpp, docs/simulator.md): hover, sonar sweep, surface,
// the scripted operator's targets, plan, smooth, IK, validate, upload over a loopback UDP
// link to the controller of `aimpath listen` driving the simulated arm, execute, metrics.
// Progress on stderr; the summary on stdout; the files in --out. Exit 0 when the run ran
// to its end within the scenario's thresholds, 5 when it did not (the files are written
// all the same), 3 for a malformed scenario (nothing written), 4 for one that cannot be
// read or an output that cannot be written, 2 for bad arguments.
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "aimpath/core/error.hpp"
#include "aimpath/rehearsal/rehearsal.hpp"
#include "aimpath/rehearsal/scenario.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {
namespace {

struct SimArgs {
  std::string scenario = "pipeline-cleaning";
  std::string current;
  std::optional<std::uint64_t> seed;
  bool no_compensation = false;
  bool realtime = false;
  int port = 47000;
  double linger_s = 600.0;
  std::vector<std::string> faults;
  std::string out_dir = "aimpath-sim";
};

std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted = true; }

// "SPEED" or "SPEED,DIR_DEG".
void apply_current(const std::string& text, sim::CurrentParams& current) {
  const auto comma = text.find(',');
  const auto number = [&](const std::string& part, const char* what) {
    char* end = nullptr;
    const double v = std::strtod(part.c_str(), &end);
    if (part.empty() || end != part.c_str() + part.size() || !std::isfinite(v))
      throw UsageError("--current " + text + ": the " + what + " '" + part + "' is not a number");
    return v;
  };
  const double speed = number(text.substr(0, comma), "speed");
  if (speed < 0.0 || speed > 5.0) throw UsageError("--current " + text + ": the speed must be in [0, 5] m/s");
  current.speed = speed;
  if (comma != std::string::npos) current.direction_deg = number(text.substr(comma + 1), "direction");
}

int run_sim(const SimArgs& args) {
  rehearsal::RehearsalOptions options;
  for (const std::string& f : args.faults) {
    try {
      options.faults.push_back(rehearsal::parse_fault(f));
    } catch (const InputError& e) {
      throw UsageError(e.what());
    }
  }
  if (!args.current.empty()) apply_current(args.current, options.scenario.current);  // checked before reading
  const sim::CurrentParams given = options.scenario.current;
  options.scenario = rehearsal::load_scenario(args.scenario);
  if (!args.current.empty()) {
    options.scenario.current.speed = given.speed;
    options.scenario.current.direction_deg = given.direction_deg;
  }
  if (args.seed) {
    options.scenario.seed = *args.seed;
    options.scenario.current.seed = *args.seed;
  }
  options.compensation = !args.no_compensation;
  options.realtime = args.realtime;
  options.linger_s = args.realtime ? args.linger_s : 0.0;
  options.port = args.realtime ? static_cast<std::uint16_t>(args.port) : 0;
  options.progress = [](const std::string& line) { std::cerr << line << '\n' << std::flush; };
  if (args.realtime) {
    std::signal(SIGINT, on_interrupt);
    std::signal(SIGTERM, on_interrupt);
    options.stop = [] { return g_interrupted.load(); };
  }
  const rehearsal::RehearsalResult result = rehearsal::run_rehearsal(options);
  rehearsal::write_rehearsal(result, args.out_dir);
  std::cout << rehearsal::rehearsal_summary(result, args.out_dir) << std::flush;
  return result.metrics.pass ? kExitOk : kExitProcessing;
}

}  // namespace

Command make_sim_command(CLI::App& parent) {
  auto args = std::make_shared<SimArgs>();
  std::string names;
  for (const std::string& n : rehearsal::builtin_scenarios()) names += (names.empty() ? "" : ", ") + n;
  CLI::App* app = parent.add_subcommand(
      "sim", "Rehearse a whole operation on the simulated vehicle, arm and work site (MuJoCo): hover, sonar "
             "sweep, surface, the scenario's targets, plan, smooth, IK, validate with collision-free transits "
             "from the arm's joints and back to its stow pose, upload over UDP to the controller driving the "
             "simulated arm, execute all of it (transit, approach, path, retreat, transit back); writes "
             "metrics (the tool's on the path, each phase's duration), a log, plots with the phases marked "
             "and pictures");
  app->add_option("--scenario", args->scenario, "A built-in scenario (" + names + ") or a scenario file (JSON, docs/simulator.md)")
      ->capture_default_str();
  app->add_option("--current", args->current, "The current instead of the scenario's: SPEED[,DIR_DEG] (m/s, degrees about +z from +x, the way it flows)");
  app->add_option("--seed", args->seed, "Seed of the noise and the gusts instead of the scenario's");
  app->add_flag("--no-compensation", args->no_compensation,
                "Play the setpoints' joints as planned in the vehicle frame (by default the tool is held fixed in "
                "the world in the approach, the path and the retreat; the transits are always played as planned)");
  auto* realtime = app->add_flag("--realtime", args->realtime,
                                 "Pace the simulation to the wall clock and, after the run, keep the controller serving on --port for `aimpath send`");
  app->add_option("--port", args->port, "With --realtime: the controller's UDP port on 127.0.0.1")
      ->check(CLI::Range(1, 65535))
      ->needs(realtime)
      ->capture_default_str();
  app->add_option("--linger", args->linger_s, "With --realtime: seconds to keep serving after the run (Ctrl-C ends sooner)")
      ->check(CLI::Range(0.0, 86400.0))
      ->needs(realtime)
      ->capture_default_str();
  app->add_option("--fault", args->faults,
                  "Inject a fault (repeatable), T in seconds after the arm starts the path phase (after the transit "
                  "and the approach): link-loss@T, "
                  "thruster-fail:K@T (K = 0..7), sonar-dropout, nav-jump@T");
  app->add_option("--out", args->out_dir, "Output directory (created if missing)")->capture_default_str();
  return Command{app, [args]() -> int { return run_sim(*args); }};
}

}  // namespace aimpath::cli
