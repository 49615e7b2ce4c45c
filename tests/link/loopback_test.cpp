// Sender and controller over real UDP sockets on loopback, through a fault-injecting relay
// (loss, duplication, reordering, corruption, delay, seeded): the document arrives
// identical or the upload fails with a clear error within its timeout.
#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <random>
#include <thread>

#include "aimpath/core/error.hpp"
#include "aimpath/link/controller.hpp"
#include "aimpath/link/crc32.hpp"
#include "aimpath/link/sender.hpp"
#include "controller_thread.hpp"

namespace aimpath::link {
namespace {

using namespace std::chrono_literals;

std::vector<std::uint8_t> random_document(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> d(n);
  for (auto& b : d) b = static_cast<std::uint8_t>('a' + rng() % 26);
  return d;
}

struct Faults {
  double loss = 0.0, duplicate = 0.0, reorder = 0.0, corrupt = 0.0;
  std::chrono::microseconds max_delay{0};
};

// Forwards between one client and the controller, applying faults to both directions.
// Runs on its own thread for at most kRelayLife.
class Relay {
 public:
  static constexpr auto kRelayLife = 20s;
  Relay(Endpoint controller, Faults faults, unsigned seed)
      : socket_(0, "127.0.0.1"), controller_(controller), faults_(faults), rng_(seed) {
    thread_ = std::thread([this] { run(); });
  }
  ~Relay() {
    stop_ = true;
    thread_.join();
  }
  Endpoint endpoint() const { return loopback(socket_.local_port()); }
  std::uint64_t corrupted() const { return corrupted_; }

 private:
  struct Pending {
    Clock::time_point due;
    Endpoint to;
    std::vector<std::uint8_t> bytes;
  };
  double uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_); }
  void schedule(Clock::time_point due, const Endpoint& to, std::vector<std::uint8_t> bytes) {
    if (queue_.size() < 100'000) queue_.push_back({due, to, std::move(bytes)});
  }
  void run() {
    std::vector<std::uint8_t> buffer(kMaxDatagram + 1);
    std::optional<Endpoint> client;
    const auto end = Clock::now() + kRelayLife;
    while (!stop_ && Clock::now() < end) {
      auto got = socket_.receive(buffer, queue_.empty() ? 1000us : 0us);
      const auto now = Clock::now();
      if (got) {
        const bool from_controller = got->from == controller_;
        if (!from_controller) client = got->from;
        if (from_controller && !client) continue;
        const Endpoint to = from_controller ? *client : controller_;
        std::vector<std::uint8_t> bytes(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(got->size));
        if (uniform() >= faults_.loss) {
          if (uniform() < faults_.corrupt && !bytes.empty()) {
            bytes[rng_() % bytes.size()] ^= static_cast<std::uint8_t>(1u << (rng_() % 8));
            ++corrupted_;
          }
          auto delay = std::chrono::microseconds(
              faults_.max_delay.count() > 0 ? static_cast<long>(rng_() % faults_.max_delay.count()) : 0);
          if (uniform() < faults_.reorder) delay += 2ms;  // later datagrams overtake this one
          if (uniform() < faults_.duplicate) schedule(now + delay + 100us, to, bytes);
          schedule(now + delay, to, std::move(bytes));
        }
      }
      for (std::size_t i = 0; i < queue_.size();) {
        if (queue_[i].due <= now) {
          socket_.send_to(queue_[i].bytes, queue_[i].to);
          queue_[i] = std::move(queue_.back());
          queue_.pop_back();
        } else {
          ++i;
        }
      }
    }
  }

  UdpSocket socket_;
  Endpoint controller_;
  Faults faults_;
  std::mt19937 rng_;
  std::vector<Pending> queue_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> corrupted_{0};
  std::thread thread_;
};

using test_support::ControllerThread;

TEST(LinkLoopback, CleanUploadArrivesIdentical) {
  ControllerThread server;
  UdpSocket socket(0, "127.0.0.1");
  ControllerClient client(socket, server.endpoint());
  const auto doc = random_document(300'000, 1);
  const UploadReport report = client.upload(doc);
  EXPECT_EQ(report.document_crc, crc32(doc));
  server.stop();
  EXPECT_EQ(server.controller().accepted_document(), doc);
  EXPECT_EQ(server.controller().state(), ControllerState::kReady);
}

TEST(LinkLoopback, FaultyLinkStillDeliversTheIdenticalDocument) {
  Faults faults;
  faults.loss = 0.10;
  faults.duplicate = 0.10;
  faults.reorder = 0.10;
  faults.corrupt = 0.05;
  faults.max_delay = 1000us;
  for (unsigned seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    ControllerThread server;
    Relay relay(server.endpoint(), faults, seed);
    UdpSocket socket(0, "127.0.0.1");
    ControllerClient client(socket, relay.endpoint());
    const auto doc = random_document(150'000 + seed * 777, seed);
    SendOptions options;
    options.timeout = 10s;
    const UploadReport report = client.upload(doc, options);
    EXPECT_EQ(report.document_crc, crc32(doc));
    EXPECT_GT(report.retransmissions, 0u);
    server.stop();
    EXPECT_EQ(server.controller().accepted_document(), doc);
    EXPECT_EQ(server.controller().accepted_count(), 1u);
    const auto& k = server.controller().counters();
    EXPECT_GT(k.bad_crc + k.bad_length + k.bad_magic + k.bad_version + k.bad_type + k.too_short, 0u);
    EXPECT_GT(k.duplicate, 0u);
  }
}

TEST(LinkLoopback, DeadLinkFailsWithAClearErrorWithinTheTimeout) {
  ControllerThread server;
  Faults dead;
  dead.loss = 1.0;
  Relay relay(server.endpoint(), dead, 4);
  UdpSocket socket(0, "127.0.0.1");
  ControllerClient client(socket, relay.endpoint());
  SendOptions options;
  options.timeout = 300ms;
  const auto start = Clock::now();
  try {
    client.upload(random_document(10'000, 5), options);
    FAIL() << "upload over a dead link succeeded";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("did not answer"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(relay.endpoint().to_string()), std::string::npos) << e.what();
  }
  // Bounded: the timeout plus scheduling slack (a generous 2 s, not a speed claim).
  EXPECT_LT(Clock::now() - start, options.timeout + 2s);
  EXPECT_THROW(client.command(MessageType::kHeartbeat, options), ProcessingError);
}

TEST(LinkLoopback, LinkDyingMidUploadFailsAndNothingIsAccepted) {
  ControllerThread server;
  Faults faults;
  faults.loss = 0.0;
  auto relay = std::make_unique<Relay>(server.endpoint(), faults, 6);
  UdpSocket socket(0, "127.0.0.1");
  ControllerClient client(socket, relay->endpoint());
  SendOptions options;
  options.timeout = 400ms;
  options.window = 4;
  options.chunk_bytes = 100;
  // A relay that stops after a moment: the upload (4 chunks per round trip) is cut short.
  std::thread cut([&] {
    std::this_thread::sleep_for(20ms);
    relay.reset();
  });
  EXPECT_THROW(client.upload(random_document(2'000'000, 7), options), ProcessingError);
  cut.join();
  server.stop();
  EXPECT_TRUE(server.controller().accepted_document().empty());
}

TEST(LinkLoopback, RejectionReasonReachesTheSender) {
  ControllerOptions o;
  o.validate = [](std::span<const std::uint8_t>) -> DocumentInfo {
    throw std::runtime_error("trajectory.json: samples[1].t: not strictly increasing");
  };
  ControllerThread server(o);
  UdpSocket socket(0, "127.0.0.1");
  ControllerClient client(socket, server.endpoint());
  try {
    client.upload(random_document(5000, 8));
    FAIL() << "a rejected upload succeeded";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("samples[1].t: not strictly increasing"), std::string::npos) << e.what();
  }
}

TEST(LinkLoopback, GarbageSprayDuringUploadIsDroppedAndTheUploadSucceeds) {
  ControllerThread server;
  std::atomic<bool> done{false};
  std::thread spray([&] {
    UdpSocket s(0, "127.0.0.1");
    std::mt19937 rng(9);
    for (int i = 0; i < 20'000 && !done; ++i) {
      std::vector<std::uint8_t> g(rng() % 1500);
      for (auto& b : g) b = static_cast<std::uint8_t>(rng());
      s.send_to(g, server.endpoint());
      if (i % 100 == 0) std::this_thread::sleep_for(1ms);
    }
  });
  UdpSocket socket(0, "127.0.0.1");
  ControllerClient client(socket, server.endpoint());
  const auto doc = random_document(200'000, 10);
  client.upload(doc);
  done = true;
  spray.join();
  server.stop();
  EXPECT_EQ(server.controller().accepted_document(), doc);
  EXPECT_GT(server.controller().counters().dropped(), 0u);
}

TEST(LinkLoopback, WatchdogTripsWhenHeartbeatsStopAndReArmWorks) {
  ControllerOptions o;
  o.watchdog = 200ms;  // generous for a loaded test machine; the unit test checks the edge
  o.validate = [](std::span<const std::uint8_t>) { return DocumentInfo{60.0, {}}; };
  ControllerThread server(o);
  UdpSocket socket(0, "127.0.0.1");
  ControllerClient client(socket, server.endpoint());
  client.upload(random_document(1000, 11));
  EXPECT_EQ(client.command(MessageType::kExecute).state, ControllerState::kExecuting);
  for (int i = 0; i < 5; ++i) {
    std::this_thread::sleep_for(20ms);
    EXPECT_EQ(client.command(MessageType::kHeartbeat).state, ControllerState::kExecuting);
  }
  std::this_thread::sleep_for(600ms);  // the link goes quiet
  const StatusPayload held = client.command(MessageType::kHeartbeat);
  EXPECT_EQ(held.state, ControllerState::kHold);
  EXPECT_EQ(client.command(MessageType::kExecute).state, ControllerState::kHold);
  const StatusPayload armed = client.command(MessageType::kArm);
  EXPECT_EQ(armed.state, ControllerState::kReady);
  EXPECT_EQ(client.command(MessageType::kExecute).state, ControllerState::kExecuting);
  server.stop();
  EXPECT_EQ(server.controller().counters().watchdog_trips, 1u);
}

// The receiver's checks run inside the controller's handling of END (its one thread), and
// only when the arm is not moving: an END while EXECUTING is refused without a check, so a
// check never delays a STOP of a moving arm. A STOP that arrives while a check runs is
// handled right after it, before any later datagram: the arm holds, and the document just
// accepted is not executed until ARM.
TEST(LinkLoopback, StopDuringALongCheckHoldsBeforeAnythingElseRuns) {
  std::promise<void> checking, release;
  std::shared_future<void> released = release.get_future().share();
  std::atomic<int> checks{0};
  ControllerOptions o;
  o.watchdog = 2000ms;
  o.validate = [&](std::span<const std::uint8_t>) {
    if (checks++ == 0) {
      checking.set_value();
      released.wait_for(10s);  // bounded: the test releases it at once
    }
    return DocumentInfo{60.0, {}};
  };
  ControllerThread server(o);
  UdpSocket socket(0, "127.0.0.1");
  ControllerClient client(socket, server.endpoint());
  SendOptions patient;
  patient.retransmit = 1000ms;  // END is not resent while the check holds the controller
  std::thread uploader([&] { client.upload(random_document(20000, 12), patient); });
  ASSERT_EQ(checking.get_future().wait_for(10s), std::future_status::ready);
  // From another sender, with no session: STOP always works.
  UdpSocket operator_socket(0, "127.0.0.1");
  ASSERT_TRUE(operator_socket.send_to(encode_datagram({MessageType::kStop, 4242, 1}, {}), server.endpoint()));
  release.set_value();
  uploader.join();  // accepted: the check passed
  const StatusPayload after = client.command(MessageType::kExecute);
  EXPECT_EQ(after.state, ControllerState::kHold);
  EXPECT_EQ(after.last_error, LinkError::kHold);  // EXECUTE refused in HOLD
  EXPECT_EQ(client.command(MessageType::kArm).state, ControllerState::kReady);
  EXPECT_EQ(client.command(MessageType::kExecute).state, ControllerState::kExecuting);
  // While it runs, a new upload is refused at END without being checked.
  ControllerClient second(operator_socket, server.endpoint());
  EXPECT_THROW(second.upload(random_document(3000, 13)), ControllerRefused);
  EXPECT_EQ(checks.load(), 1);
  EXPECT_EQ(client.command(MessageType::kStop).state, ControllerState::kHold);
  server.stop();
  EXPECT_EQ(server.controller().counters().uploads_accepted, 1u);
}

// Four 40-byte BEGINs declaring 64 MiB each, from another host (127.0.0.2: Linux routes
// all of 127/8 to the loopback) and from the operator's own, each with one chunk: the
// operator's upload still goes through, and the controller holds only what arrived.
TEST(LinkLoopback, DeclaredHugeUploadsNeitherTakeMemoryNorBlockTheOperator) {
  for (const char* attacker_host : {"127.0.0.2", "127.0.0.1"}) {
    ControllerThread server;
    UdpSocket attacker(0, attacker_host);
    const std::uint32_t declared = 64u << 20;
    const std::vector<std::uint8_t> filler(1396, 'x');
    std::vector<std::uint8_t> reply(kMaxDatagram + 1);
    for (std::uint32_t k = 1; k <= 4; ++k) {
      const auto begin = encode_datagram({MessageType::kBegin, 1000 + k, 1},
                                         encode(BeginPayload{declared, 1396, (declared + 1395) / 1396, 7}));
      ASSERT_EQ(begin.size(), 40u);
      attacker.send_to(begin, server.endpoint());
      ASSERT_TRUE(attacker.receive(reply, 2'000'000us)) << "no ACK to BEGIN " << k;  // bounded wait
      attacker.send_to(encode_datagram({MessageType::kChunk, 1000 + k, 2}, encode(ChunkPayload{0, filler})),
                       server.endpoint());
    }
    UdpSocket socket(0, "127.0.0.1");
    ControllerClient client(socket, server.endpoint());
    const auto doc = random_document(200'000, 12);
    EXPECT_NO_THROW(client.upload(doc)) << attacker_host;
    server.stop();
    const Controller& c = server.controller();
    EXPECT_EQ(c.accepted_document(), doc);
    EXPECT_EQ(c.counters().busy, 0u);
    EXPECT_LE(c.buffered_bytes(), 4u * 1396u);  // 4 × 64 MiB declared, 4 chunks arrived
    EXPECT_GE(c.counters().uploads_evicted + c.counters().uploads_replaced, 1u);
  }
}

}  // namespace
}  // namespace aimpath::link
