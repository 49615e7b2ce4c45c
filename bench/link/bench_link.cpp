// Upload of a 10,000-sample TIMED.json over loopback (the target: ≤ 50 ms),
// sender and reference controller in one process on two threads, with the controller's
// document checks on; then a setpoint stream paced at 1 kHz for 1 s, counting losses.
// Plain main: prints one line per figure (best of the repeats).
//   bench_link [samples=10000] [repeats=5]
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "aimpath/link/controller.hpp"
#include "aimpath/link/sender.hpp"
#include "aimpath/link/setpoint.hpp"
#include "aimpath/motion/timed_io.hpp"

namespace {

using namespace aimpath;
using link::Clock;

double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// A sinuous 100 Hz pass, tool pointing down: the size of a real TIMED.json.
std::string timed_document(int n) {
  motion::TimedTrajectory timed;
  for (int k = 0; k < n; ++k) {
    motion::TimedSample s;
    s.t = k / 100.0;
    s.s = 0.05 * s.t;
    s.p = Vec3(0.6 + s.s, 0.1 * std::sin(3.0 * s.s), -1.2);
    s.v = Vec3(0.05, 0.015 * std::cos(3.0 * s.s), 0.0);
    s.speed = s.v.norm();
    s.n = s.v.normalized();
    s.a = Vec3(0.0, 0.0, -1.0);
    s.o = s.a.cross(s.n);
    timed.samples.push_back(s);
  }
  timed.length = timed.samples.back().s;
  return motion::timed_to_json(timed);
}

}  // namespace

int main(int argc, char** argv) {
  const int samples = argc > 1 ? std::atoi(argv[1]) : 10000;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  const std::string text = timed_document(samples);
  const std::span<const std::uint8_t> doc(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());

  for (const bool checks : {false, true}) {
    link::ControllerOptions options;
    if (checks)
      options.validate = [](std::span<const std::uint8_t> d) {
        // What `aimpath listen` runs on a TIMED.json: the motion stage's parser.
        const std::string_view text(reinterpret_cast<const char*>(d.data()), d.size());
        return link::DocumentInfo{motion::parse_timed_json(text, "bench").duration()};
      };
    link::UdpSocket server_socket(0, "127.0.0.1");
    link::Controller controller(options);
    std::atomic<bool> stop{false};
    std::thread server(
        [&] { controller.serve(server_socket, std::chrono::seconds(120), [&] { return stop.load(); }); });
    link::UdpSocket socket(0, "127.0.0.1");
    double best = 1e300;
    std::uint64_t retransmissions = 0;
    std::uint32_t chunks = 0;
    for (int r = 0; r < repeats; ++r) {
      link::ControllerClient client(socket, link::loopback(server_socket.local_port()));
      const auto t0 = Clock::now();
      const link::UploadReport report = client.upload(doc);
      best = std::min(best, ms(Clock::now() - t0));
      retransmissions += report.retransmissions;
      chunks = report.chunks;
    }
    stop = true;
    server.join();
    std::printf("upload %d samples (%zu bytes, %u chunks) over loopback, %s: %.2f ms "
                "(best of %d; %llu retransmissions in all; target <= 50 ms)\n",
                samples, text.size(), chunks,
                checks ? "receiver's document checks on" : "transport only (CRC-verified)", best, repeats,
                static_cast<unsigned long long>(retransmissions));
  }

  // Setpoint stream: 1000 setpoints paced at 1 ms from a ControllerClient to a serving
  // controller; its counters give what arrived, what was skipped and what came late.
  {
    link::UdpSocket server_socket(0, "127.0.0.1");
    link::Controller controller;
    std::atomic<bool> stop{false};
    std::thread server(
        [&] { controller.serve(server_socket, std::chrono::seconds(30), [&] { return stop.load(); }); });
    link::UdpSocket socket(0, "127.0.0.1");
    link::ControllerClient client(socket, link::loopback(server_socket.local_port()));
    constexpr int kSetpoints = 1000;
    const auto start = Clock::now();
    double worst_late_ms = 0.0;
    for (int k = 0; k < kSetpoints; ++k) {
      const auto due = start + std::chrono::microseconds(1000 * k);
      std::this_thread::sleep_until(due);
      worst_late_ms = std::max(worst_late_ms, ms(Clock::now() - due));
      link::Setpoint sp;
      sp.index = static_cast<std::uint32_t>(k);
      sp.joint_count = 5;
      sp.t = k * 1e-3;
      client.send_setpoint(sp);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    stop = true;
    server.join();
    const auto& k = controller.counters();
    std::printf("setpoint stream at 1 kHz, %d setpoints: %llu received, %llu lost, %llu late, "
                "worst send lateness %.3f ms\n",
                kSetpoints, static_cast<unsigned long long>(k.setpoints),
                static_cast<unsigned long long>(kSetpoints - k.setpoints),
                static_cast<unsigned long long>(k.setpoints_late), worst_late_ms);
  }
  return 0;
}
