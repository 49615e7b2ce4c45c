// aimpath send: uploads TIMED.json or JOINTS.json to the arm's controller over the link
// protocol (docs/protocol.md), and with --execute runs it and waits for the end. Exit 0
// only when the controller acknowledged the whole document, identical by CRC-32 (and,
// with --execute, reported DONE); 2 usage; 3 when the file is not a trajectory document;
// 4 when it cannot be read; 5 when the controller did not answer within --timeout or the
// run did not finish (HOLD: watchdog, STOP; or the timeout); 6 when the controller
// refused the trajectory (its reason, e.g. a joint outside the arm's limits).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "aimpath/core/error.hpp"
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
};

constexpr double kUploadBudgetS = 5.0;  // the upload's default deadline
constexpr double kRunMarginS = 5.0;     // --execute: beyond the trajectory's length

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open for reading");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(path + ": read failed");
  return bytes;
}

int run_send(const SendArgs& args) {
  link::Endpoint to;
  try {
    to = link::parse_endpoint(args.to);
  } catch (const InputError& e) {
    throw UsageError(std::string("--to: ") + e.what());
  }
  operation::Operation op;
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
  auto progress = [&](const link::StatusPayload& s) {
    const int tenths = static_cast<int>(std::floor(std::clamp(s.progress, 0.0, 1.0) * 10.0));
    if (tenths == reported_tenths) return;
    reported_tenths = tenths;
    std::ostringstream p;
    p << "send: " << link::to_string(s.state) << ' ' << tenths * 10 << " % of " << summary.duration_s << " s\n";
    std::cerr << p.str() << std::flush;
  };
  const operation::Result done = require(op.execute(client, run, progress));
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
              "--timeout or the run did not reach DONE (HOLD: watchdog, STOP), 6 the controller refused the "
              "trajectory (its reason follows). See docs/protocol.md.\n");
  app->add_option("document", args->document_path, "TIMED.json or JOINTS.json")->required();
  app->add_option("--to", args->to, "The controller, HOST:PORT")->required();
  app->add_flag("--execute", args->execute,
                "Then execute it and wait until the controller reports DONE (progress on stderr; heartbeats "
                "keep its watchdog fed)");
  app->add_option("--timeout", args->timeout_s,
                  "Give up after this many seconds, upload and (--execute) run together, at most 3600 "
                  "(default: 5 s for the upload, and with --execute the trajectory's length + 5 s more)")
      ->check(positive_finite())
      ->check(CLI::Range(0.0, 3600.0));
  return Command{app, [args]() -> int { return run_send(*args); }};
}

}  // namespace aimpath::cli
