// aimpath listen: the reference controller endpoint (docs/protocol.md). It receives
// uploads, verifies them (complete, CRC-32, the document checks and, for TIMED.json, the
// motion stage's parser run again), stores each accepted document atomically with -o and
// reports status on stderr. --once exits 0 after the first accepted document.
#include <chrono>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>

#include "aimpath/core/atomic_file.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/link/controller.hpp"
#include "aimpath/link/document.hpp"
#include "aimpath/link/udp_socket.hpp"
#include "aimpath/motion/timed_io.hpp"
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
};

// After --once accepts, keep answering this long: a lost RESULT is asked for again.
constexpr auto kLinger = std::chrono::milliseconds(300);

// The receiving side's checks: TIMED.json through the motion stage's own parser (once),
// JOINTS.json through the link's structural checks. Throws InputError to reject.
link::DocumentSummary validate(std::span<const std::uint8_t> document) {
  constexpr std::string_view kName = "received document";
  const std::string_view text(reinterpret_cast<const char*>(document.data()), document.size());
  if (text.find(link::kTimedFormat) != std::string_view::npos) {
    try {
      const motion::TimedTrajectory timed = motion::parse_timed_json(text, kName);
      return link::DocumentSummary{std::string(link::kTimedFormat), timed.samples.size(), 0, timed.duration()};
    } catch (const InputError&) {
      // Not a timed document after all (the tag string appears elsewhere): judge it below
      // so the message names what it is; a real timed document's error is rethrown there.
      const link::DocumentSummary summary = link::inspect_document(document, kName);
      if (summary.format == link::kTimedFormat) throw;
      return summary;
    }
  }
  return link::inspect_document(document, kName);
}

int run_listen(const ListenArgs& args) {
  link::ControllerOptions options;
  options.watchdog = std::chrono::milliseconds(static_cast<long long>(args.watchdog_ms));
  link::DocumentSummary last_summary;  // of the document being judged, for the status line
  options.validate = [&last_summary](std::span<const std::uint8_t> document) {
    last_summary = validate(document);
    return link::DocumentInfo{last_summary.duration_s};
  };
  link::Controller controller(options);
  link::UdpSocket socket(static_cast<std::uint16_t>(args.port), args.bind);
  std::cerr << "listen: on " << args.bind << ":" << socket.local_port() << '\n' << std::flush;

  const auto start = link::Clock::now();
  std::uint64_t stored = 0, rejected = 0;
  std::optional<link::Clock::time_point> done_at;
  auto finished = [&] {
    const auto now = link::Clock::now();
    if (done_at) return now - *done_at > kLinger;
    return args.duration_s > 0.0 && now - start > std::chrono::duration<double>(args.duration_s);
  };
  // Bounded by --duration (or, with --once, by the first accepted document); without
  // either it serves until the process is stopped.
  while (!finished()) {
    controller.serve(socket, std::chrono::milliseconds(100), [&] {
      return controller.accepted_count() != stored || controller.counters().uploads_rejected != rejected ||
             finished();
    });
    if (controller.counters().uploads_rejected != rejected) {
      rejected = controller.counters().uploads_rejected;
      std::cerr << "listen: rejected an upload (" << rejected << " so far)\n" << std::flush;
    }
    if (controller.accepted_count() != stored) {
      stored = controller.accepted_count();
      const auto& document = controller.accepted_document();
      if (!args.output_path.empty())
        write_file_atomic(args.output_path, [&](std::ostream& out) {
          out.write(reinterpret_cast<const char*>(document.data()), static_cast<std::streamsize>(document.size()));
        });
      std::cerr << "listen: accepted " << last_summary.format << ", " << last_summary.samples << " samples, "
                << document.size() << " bytes; state " << link::to_string(controller.state())
                << (args.output_path.empty() ? "" : "; wrote " + args.output_path) << '\n'
                << std::flush;
      if (args.once && !done_at) done_at = link::Clock::now();
    }
  }
  const auto& k = controller.counters();
  std::cerr << "listen: " << k.datagrams << " datagrams, " << k.dropped() << " dropped (crc " << k.bad_crc
            << ", duplicate " << k.duplicate << ", stale " << k.stale << ", other "
            << k.dropped() - k.bad_crc - k.duplicate - k.stale << "), " << k.uploads_accepted
            << " accepted, " << k.uploads_rejected << " rejected\n"
            << std::flush;
  if (args.once && stored == 0) throw ProcessingError("listen: no trajectory accepted within --duration");
  return kExitOk;
}

}  // namespace

Command make_listen_command(CLI::App& parent) {
  auto args = std::make_shared<ListenArgs>();
  CLI::App* app = parent.add_subcommand(
      "listen", "Reference controller endpoint: receive, verify and store trajectories sent by "
                "`aimpath send` (UDP, docs/protocol.md); status on stderr");
  app->add_option("--port", args->port, "UDP port to listen on (0: any free port, printed)")
      ->required()
      ->check(CLI::Range(0, 65535));
  app->add_option("--bind", args->bind, "Local IPv4 address to bind")->capture_default_str();
  app->add_flag("--once", args->once, "Exit 0 after the first accepted trajectory");
  app->add_option("-o,--output", args->output_path, "Store each accepted document here (atomically)");
  app->add_option("--watchdog-ms", args->watchdog_ms,
                  "Heartbeat timeout while executing, ms (then HOLD until re-armed; at most 60000)")
      ->capture_default_str()
      ->check(positive_finite())
      ->check(CLI::Range(1.0, 60000.0));
  app->add_option("--duration", args->duration_s, "Stop after this many seconds (default: run until stopped)")
      ->check(positive_finite());
  return Command{app, [args]() -> int { return run_listen(*args); }};
}

}  // namespace aimpath::cli
