// aimpath listen: the reference controller endpoint (docs/protocol.md). It receives
// uploads, verifies them (complete, CRC-32, then link_checks::check_trajectory, the
// controller's injected validator, against this controller's arm and mount (--arm,
// --mount): for JOINTS.json that it was solved for them, the motion from q and the tool
// pose by forward kinematics; for TIMED.json the motion stage's checks, the speeds and
// every point's reach), stores each accepted document
// atomically with -o before acknowledging it (one that cannot be stored is refused),
// executes it on EXECUTE (setpoints at their times, to --stream) and reports status on
// stderr. --once exits 0 after the first accepted document (and its execution, when one
// starts right after it); --duration ending during a run leaves the controller in HOLD and
// exits 5.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>

#include "aimpath/core/atomic_file.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/link/controller.hpp"
#include "aimpath/link_checks/trajectory.hpp"
#include "aimpath/link/udp_socket.hpp"
#include "arm_options.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {
namespace {

struct ListenArgs {
  int port = 0;
  std::string bind = "0.0.0.0";
  bool once = false;
  std::string output_path;
  double watchdog_ms = 50.0;
  double duration_s = 0.0;
  std::string stream_to;
  std::size_t max_samples = link::kDefaultMaxSamples;
  ArmArgs arm;
};

// After --once accepts, keep answering this long: a lost RESULT is asked for again.
constexpr auto kLinger = std::chrono::milliseconds(300);

int run_listen(const ListenArgs& args) {
  check_outputs({{"--arm", args.arm.urdf_path}}, {{"-o", args.output_path}});
  link::ControllerOptions options;
  options.watchdog = std::chrono::milliseconds(static_cast<long long>(args.watchdog_ms));
  if (!args.stream_to.empty()) {
    try {
      options.stream_to = link::parse_endpoint(args.stream_to);
    } catch (const InputError& e) {
      throw UsageError(std::string("--stream: ") + e.what());
    }
  }
  const arm::ArmModel model = load_arm(args.arm);
  // One upload's memory: the largest document this arm can be sent (an arm of more joints
  // than the stream carries is refused by the check anyway).
  options.max_document_bytes =
      link::max_document_bytes(std::min(model.dof(), link::kMaxSetpointJoints), args.max_samples);
  link_checks::TrajectoryChecks checks;
  checks.arm = &model;
  checks.X_VB = parse_mount(args.arm.mount);
  struct Summary {
    std::string format;
    std::size_t samples = 0;
  } last_summary;  // of the document being judged, for the status line
  options.validate = [&](std::span<const std::uint8_t> document) {
    link_checks::ReceivedTrajectory received = link_checks::check_trajectory(document, "received document", checks);
    last_summary = {received.format, received.setpoints.size()};
    return link::DocumentInfo{received.duration_s, std::move(received.setpoints)};
  };
  // -o: stored before the sender hears it was accepted; a document that cannot be stored
  // is refused (the sender is told why), never acknowledged.
  if (!args.output_path.empty())
    options.store = [&](std::span<const std::uint8_t> document) {
      write_file_atomic(args.output_path, [&](std::ostream& out) {
        out.write(reinterpret_cast<const char*>(document.data()), static_cast<std::streamsize>(document.size()));
      });
    };
  link::Controller controller(options);
  link::UdpSocket socket(static_cast<std::uint16_t>(args.port), args.bind);
  std::cerr << "listen: on " << args.bind << ":" << socket.local_port() << ", arm '" << model.name << "' ("
            << model.dof() << " joints)"
            << (options.stream_to ? "; setpoints to " + options.stream_to->to_string() : std::string()) << '\n'
            << std::flush;

  const auto start = link::Clock::now();
  std::uint64_t stored = 0, rejected = 0;
  std::optional<link::Clock::time_point> done_at;
  link::ControllerState reported = controller.state();
  auto finished = [&] {
    const auto now = link::Clock::now();
    if (args.duration_s > 0.0 && now - start > std::chrono::duration<double>(args.duration_s)) return true;
    // --once: linger after the verdict (and after a run that started within it).
    return done_at && controller.state() != link::ControllerState::kExecuting && now - *done_at > kLinger;
  };
  // Bounded by --duration (or, with --once, by the first accepted document); without
  // either it serves until the process is stopped.
  while (!finished()) {
    controller.serve(socket, std::chrono::milliseconds(100), [&] {
      return controller.accepted_count() != stored || controller.counters().uploads_rejected != rejected ||
             controller.state() != reported || finished();
    });
    if (controller.counters().uploads_rejected != rejected) {
      rejected = controller.counters().uploads_rejected;
      std::cerr << "listen: rejected an upload (" << rejected << " so far): " << link::to_string(controller.last_error())
                << (controller.last_error_message().empty() ? "" : ": " + controller.last_error_message()) << '\n'
                << std::flush;
    }
    if (controller.accepted_count() != stored) {
      stored = controller.accepted_count();
      const auto& document = controller.accepted_document();
      std::cerr << "listen: accepted " << last_summary.format << ", " << last_summary.samples << " samples, "
                << document.size() << " bytes; state " << link::to_string(controller.state())
                << (args.output_path.empty() ? "" : "; wrote " + args.output_path) << '\n'
                << std::flush;
      if (args.once && !done_at) done_at = link::Clock::now();
      // The accepted line names the state an upload leads to; later changes get their own.
      if (controller.state() == link::ControllerState::kReady) reported = controller.state();
    }
    if (controller.state() != reported) {
      reported = controller.state();
      const auto& k = controller.counters();
      std::cerr << "listen: state " << link::to_string(reported);
      if (reported == link::ControllerState::kExecuting)
        std::cerr << " (" << controller.trajectory().size() << " setpoints)";
      if (reported == link::ControllerState::kDone || reported == link::ControllerState::kHold)
        std::cerr << " after " << controller.setpoints_emitted() << " of " << controller.trajectory().size()
                  << " setpoints (" << k.stream_late << " late, worst " << k.stream_max_lateness_s * 1e3 << " ms)";
      if (controller.last_error() != link::LinkError::kNone) std::cerr << ": " << controller.last_error_message();
      std::cerr << '\n' << std::flush;
      if (done_at && reported != link::ControllerState::kExecuting) done_at = link::Clock::now();
    }
  }
  // --duration ended with a run under way: the arm is left holding, and that is no clean end.
  const bool mid_run = controller.state() == link::ControllerState::kExecuting;
  std::size_t emitted = controller.setpoints_emitted();
  const double progress = controller.progress();
  if (mid_run) {
    std::vector<link::Outgoing> out;
    controller.hold("listen: --duration ended during the run", out);
    for (const link::Outgoing& o : out) socket.send_to(o.bytes, o.to);
    emitted = controller.setpoints_emitted();
    std::cerr << "listen: --duration ended during the run: HOLD after " << emitted << " of "
              << controller.trajectory().size() << " setpoints (" << static_cast<int>(std::floor(progress * 100.0))
              << " %)\n"
              << std::flush;
  }
  const auto& k = controller.counters();
  std::cerr << "listen: " << k.datagrams << " datagrams, " << k.dropped() << " dropped (crc " << k.bad_crc
            << ", duplicate " << k.duplicate << ", stale " << k.stale << ", other "
            << k.dropped() - k.bad_crc - k.duplicate - k.stale << "), " << k.uploads_accepted
            << " accepted, " << k.uploads_rejected << " rejected\n"
            << std::flush;
  if (mid_run)
    throw ProcessingError("listen: --duration ended during the run (" + std::to_string(emitted) + " of " +
                          std::to_string(controller.trajectory().size()) + " setpoints): not run to DONE");
  if (args.once && stored == 0) throw ProcessingError("listen: no trajectory accepted within --duration");
  return kExitOk;
}

}  // namespace

Command make_listen_command(CLI::App& parent) {
  auto args = std::make_shared<ListenArgs>();
  CLI::App* app = parent.add_subcommand(
      "listen", "Reference controller endpoint: receive, verify against this controller's arm and mount "
                "(JOINTS.json: solved for them, the motion from q within the arm's limits, the tool pose by forward "
                "kinematics; TIMED.json: time, speeds and every point's reach), store and execute trajectories sent "
                "by `aimpath send` (UDP, docs/protocol.md); status on stderr");
  app->footer("Exit codes: 0 clean end (--duration elapsed with no run under way; --once: after the first accepted "
              "trajectory and its run), 1 internal error, 2 usage, 3 the --arm URDF is not a valid arm, 4 the port "
              "cannot be bound or the URDF cannot be read, 5 --duration ended during a run (the controller holds; "
              "the line says how far it got) or --once and nothing accepted within --duration. A document -o cannot "
              "store is refused to the sender (its exit 6). See docs/protocol.md.\n");
  app->add_option("--port", args->port, "UDP port to listen on (0: any free port, printed)")
      ->required()
      ->check(CLI::Range(0, 65535));
  app->add_option("--bind", args->bind, "Local IPv4 address to bind")->capture_default_str();
  app->add_flag("--once", args->once,
                "Exit 0 after the first accepted trajectory (and its execution, if EXECUTE follows at once)");
  app->add_option("-o,--output", args->output_path,
                  "Store each accepted document here (atomically), before the sender is told it was accepted; one "
                  "that cannot be stored is refused")
      ->check(output_file());
  app->add_option("--watchdog-ms", args->watchdog_ms,
                  "Heartbeat timeout while executing, ms (then HOLD until re-armed; at most 60000)")
      ->capture_default_str()
      ->check(positive_finite())
      ->check(CLI::Range(1.0, 60000.0));
  app->add_option("--duration", args->duration_s, "Stop after this many seconds (default: run until stopped)")
      ->check(positive_finite());
  app->add_option("--stream", args->stream_to,
                  "While executing, send the setpoints (176-byte datagrams, docs/protocol.md) to HOST:PORT");
  app->add_option("--max-samples", args->max_samples,
                  "The most samples a trajectory may have: an upload declaring more bytes than the largest document "
                  "of this many samples for the arm is refused before anything is held (docs/protocol.md)")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1}, std::size_t{10000000}));
  add_arm_options(app, args->arm);
  return Command{app, [args]() -> int { return run_listen(*args); }};
}

}  // namespace aimpath::cli
