// aimpath send: uploads TIMED.json or JOINTS.json to the arm's controller over the link
// protocol (docs/protocol.md), and with --execute runs it and waits for the end; --stop
// and --rearm command the controller without a document (STOP holds the arm; ARM leaves
// the HOLD a STOP or the watchdog left). Exit 0 only when the controller acknowledged the
// whole document, identical by CRC-32 (and, with --execute, reported DONE; --stop: it
// answered in HOLD; --rearm: it answered out of HOLD); 2 usage; 3 when the file is not a
// trajectory document; 4 when it cannot be read; 5 when the controller did not answer
// within --timeout or the run did not finish (HOLD: watchdog, STOP; or the timeout);
// 6 when the controller refused the trajectory (its reason, e.g. a joint outside the
// arm's limits).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "aimpath/core/error.hpp"
#include "aimpath/core/file_read.hpp"
#include "aimpath/link/document.hpp"
#include "aimpath/operation/operation.hpp"
#include "aimpath/link/sender.hpp"
#include "aimpath/link/udp_socket.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {
namespace {

struct SendArgs {
  std::string document_path;
  std::string to;
  std::optional<double> timeout_s;  // unset: kUploadBudgetS (+ the run and kRunMarginS)
  bool execute = false;
  bool stop = false;   // STOP, no document
  bool rearm = false;  // ARM, no document
};

constexpr double kUploadBudgetS = 5.0;  // the upload's default deadline
constexpr double kRunMarginS = 5.0;     // --execute: beyond the trajectory's length

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  const std::string text = read_file_bytes(path);
  return std::vector<std::uint8_t>(text.begin(), text.end());
}

int run_send(const SendArgs& args) {
  link::Endpoint to;
  try {
    to = link::parse_endpoint(args.to);
  } catch (const InputError& e) {
    throw UsageError(std::string("--to: ") + e.what());
  }
  operation::Operation op;
  if (args.stop || args.rearm) {
    if (!args.document_path.empty() || args.execute)
      throw UsageError(std::string(args.stop ? "--stop" : "--rearm") + " takes no document and no --execute");
    if (args.stop && args.rearm) throw UsageError("--stop and --rearm: give one");
    link::UdpSocket socket(0);
    link::ControllerClient client(socket, to);
    link::SendOptions options;
    options.timeout = std::chrono::milliseconds(static_cast<long long>(std::ceil(args.timeout_s.value_or(kUploadBudgetS) * 1000.0)));
    const operation::Result r = require(args.stop ? op.stop(client, options) : op.rearm(client, options));
    std::cerr << "send: " << r.details.front() << '\n' << std::flush;
    return kExitOk;
  }
  if (args.document_path.empty()) throw UsageError("a document is required (or --stop, --rearm)");
  require(op.load_document(read_bytes(args.document_path), args.document_path));
  const link::DocumentSummary summary = op.upload_state()->summary;

  // By default the upload gets kUploadBudgetS and, with --execute, the run its own length
  // and kRunMarginS more; a --timeout given bounds both together.
  const double timeout_s =
      args.timeout_s ? *args.timeout_s : kUploadBudgetS + (args.execute ? summary.duration_s + kRunMarginS : 0.0);
  const auto timeout = std::chrono::milliseconds(static_cast<long long>(std::ceil(timeout_s * 1000.0)));
  if (args.execute && summary.duration_s >= timeout_s) {
    std::ostringstream why;
    why << "--timeout " << timeout_s << " s is not longer than the trajectory (" << summary.duration_s
        << " s): --execute waits for its end";
    throw UsageError(why.str());
  }

  link::UdpSocket socket(0);
  link::ControllerClient client(socket, to);
  link::SendOptions options;
  options.timeout = timeout;
  const auto start = link::Clock::now();
  const operation::Result uploaded = require(op.upload(client, options));
  std::cerr << "send: " << uploaded.details.front() << '\n' << std::flush;
  if (!args.execute) return kExitOk;

  link::ExecuteOptions run;
  run.timeout = std::max(std::chrono::milliseconds(1),
                         timeout - std::chrono::duration_cast<std::chrono::milliseconds>(link::Clock::now() - start));
  int reported_tenths = -1;
  auto progress = [&](const link::StatusPayload& s) {  // the run's progress (--quiet: none)
    if (quiet()) return;
    const int tenths = static_cast<int>(std::floor(std::clamp(s.progress, 0.0, 1.0) * 10.0));
    if (tenths == reported_tenths) return;
    reported_tenths = tenths;
    std::ostringstream p;
    p << "send: " << link::to_string(s.state) << ' ' << tenths * 10 << " % of " << summary.duration_s << " s\n";
    std::cerr << p.str() << std::flush;
  };
  operation::Result done = op.execute(client, run, progress);
  // A run refused or ended in HOLD: the way out, on the same line.
  if (!done.ok() && done.message.find("HOLD") != std::string::npos)
    done.message += " (re-arm: aimpath send --to " + args.to + " --rearm)";
  done = require(std::move(done));
  std::cerr << "send: " << done.details.front() << '\n' << std::flush;
  return kExitOk;
}

}  // namespace

Command make_send_command(CLI::App& parent) {
  auto args = std::make_shared<SendArgs>();
  CLI::App* app = parent.add_subcommand(
      "send", "Upload TIMED.json or JOINTS.json to the arm's controller (UDP, docs/protocol.md); "
              "exit 0 only when it acknowledged the whole document, identical by checksum (5: no answer "
              "or the run failed, 6: the controller refused it); --execute also runs it to the end");
  app->footer("Exit codes: 0 accepted, identical by CRC-32 (with --execute: and run to DONE), 1 internal error, "
              "2 usage, 3 not a TIMED.json/JOINTS.json document, 4 cannot read the file, 5 no answer within "
              "--timeout or the run did not reach DONE (HOLD: watchdog, STOP; --rearm: still in HOLD), 6 the "
              "controller refused the trajectory (its reason follows). After a HOLD: `aimpath send --to HOST:PORT "
              "--rearm`, then send --execute again; `--stop` holds the arm at any time. See docs/protocol.md.\n");
  app->add_option("document", args->document_path, "TIMED.json or JOINTS.json (none with --stop, --rearm)");
  app->add_option("--to", args->to, "The controller, HOST:PORT")->required();
  app->add_flag("--execute", args->execute,
                "Then execute it and wait until the controller reports DONE (progress on stderr; heartbeats "
                "keep its watchdog fed)");
  app->add_flag("--stop", args->stop,
                "Send STOP instead of a document: the controller holds the arm (from any state) until re-armed; "
                "exit 0 when it answers in HOLD");
  app->add_flag("--rearm", args->rearm,
                "Send ARM instead of a document: a controller in HOLD (after a STOP or its watchdog) becomes READY "
                "again (IDLE when it holds no trajectory); exit 0 when it answers out of HOLD, 5 when still in HOLD");
  app->add_option("--timeout", args->timeout_s,
                  "Give up after this many seconds, upload and (--execute) run together, at most 3600 "
                  "(default: 5 s for the upload, and with --execute the trajectory's length + 5 s more)")
      ->check(positive_finite())
      ->check(CLI::Range(0.0, 3600.0));
  return Command{app, [args]() -> int { return run_send(*args); }};
}

}  // namespace aimpath::cli
