// aimpath send: uploads TIMED.json or JOINTS.json to the arm's controller over the link
// protocol (docs/protocol.md). Exit 0 only when the controller acknowledged the whole
// document, identical by CRC-32; 3 when the file is not a trajectory document, 4 when it
// cannot be read, 5 when the controller rejected it or did not answer within --timeout.
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "aimpath/core/error.hpp"
#include "aimpath/link/document.hpp"
#include "aimpath/link/sender.hpp"
#include "aimpath/link/udp_socket.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {
namespace {

struct SendArgs {
  std::string document_path;
  std::string to;
  double timeout_s = 5.0;
};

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
  const std::vector<std::uint8_t> document = read_bytes(args.document_path);
  const link::DocumentSummary summary = link::inspect_document(document, args.document_path);

  link::UdpSocket socket(0);
  link::ControllerClient client(socket, to);
  link::SendOptions options;
  options.timeout = std::chrono::milliseconds(static_cast<long long>(std::ceil(args.timeout_s * 1000.0)));
  const link::UploadReport report = client.upload(document, options);

  std::ostringstream line;
  line << "send: " << args.document_path << " (" << summary.format << ", " << summary.samples << " samples, "
       << document.size() << " bytes, crc32 0x" << std::hex << report.document_crc << std::dec
       << ") accepted by " << to.to_string() << " in " << report.chunks << " chunks, "
       << report.retransmissions << " retransmitted\n";
  std::cerr << line.str() << std::flush;
  return kExitOk;
}

}  // namespace

Command make_send_command(CLI::App& parent) {
  auto args = std::make_shared<SendArgs>();
  CLI::App* app = parent.add_subcommand(
      "send", "Upload TIMED.json or JOINTS.json to the arm's controller (UDP, docs/protocol.md); "
              "exit 0 only when it acknowledged the whole document, identical by checksum");
  app->add_option("document", args->document_path, "TIMED.json or JOINTS.json")->required();
  app->add_option("--to", args->to, "The controller, HOST:PORT")->required();
  app->add_option("--timeout", args->timeout_s, "Give up after this many seconds (at most 3600)")
      ->capture_default_str()
      ->check(positive_finite())
      ->check(CLI::Range(0.0, 3600.0));
  return Command{app, [args]() -> int { return run_send(*args); }};
}

}  // namespace aimpath::cli
