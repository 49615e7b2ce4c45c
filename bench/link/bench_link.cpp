// The link's figures, all in one run so they compare on a shared machine (the goals in
// docs/performance.md: upload of a 10,000-sample trajectory over loopback ≤ 50 ms including the
// receiver's checks; a setpoint stream sustained at 1 kHz with no loss on loopback).
// Sender and reference controller in one process on two threads. Plain main: one line
// per figure (best of the repeats for the uploads).
//   bench_link [samples=10000] [repeats=5] [stream_seconds=3]
//  0. the receiver's check alone, in process: TIMED.json on 2 threads (the default), on 1,
//     and with the planner's solve for the reach (TrajectoryChecks::timed_reach_fast off);
//  1. upload of TIMED.json: transport only; with link_checks::check_trajectory (what `aimpath
//     listen` runs); with the motion stage's DOM parser (the previous check) for comparison;
//  2. upload of JOINTS.json with check_trajectory (the arm's limits, forward kinematics);
//  3. the controller executing a 1 kHz trajectory, streaming its setpoints to a subscriber
//     (StreamMonitor: loss, order, lateness, period jitter) while ControllerClient::execute
//     keeps it alive with heartbeats;
//  4. the sender's stream_setpoints at 1 kHz to a StreamMonitor.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <thread>

#include "aimpath/arm/joints_io.hpp"
#include "aimpath/arm/kinematics.hpp"
#include "aimpath/link/controller.hpp"
#include "aimpath/link/sender.hpp"
#include "aimpath/link/stream.hpp"
#include "aimpath/link_checks/trajectory.hpp"
#include "aimpath/motion/timed_io.hpp"

namespace {

using namespace aimpath;
using link::Clock;

double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// This process's CPU time, ms: the figure a loaded machine disturbs least (one thread).
double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// A figure-of-eight pass below the cruise speed 0.05 m/s, tool pointing down, inside the
// paper's arm's reach at its default mount: the size of a real TIMED.json at `rate` Hz.
std::string timed_document(int n, double rate = 100.0) {
  motion::TimedTrajectory timed;
  timed.timing.rate = rate;
  const double w = 0.2;  // rad/s: |v| <= 0.2236 w = 0.045 m/s
  for (int k = 0; k < n; ++k) {
    motion::TimedSample s;
    s.t = k / rate;
    s.s = 0.04 * s.t;
    s.p = Vec3(0.7 + 0.1 * std::sin(w * s.t), 0.1 * std::sin(2.0 * w * s.t), -1.2);
    s.v = Vec3(0.1 * w * std::cos(w * s.t), 0.2 * w * std::cos(2.0 * w * s.t), 0.0);
    s.speed = s.v.norm();
    s.n = s.v.normalized();
    s.a = Vec3(0.0, 0.0, -1.0);
    s.o = s.a.cross(s.n);
    timed.samples.push_back(s);
  }
  timed.length = timed.samples.back().s;
  return motion::timed_to_json(timed);
}

// A slow swing of every joint of the paper's arm, inside its limits, at 100 Hz.
std::string joints_document(int n) {
  const arm::ArmModel& model = arm::paper_arm();
  arm::JointTrajectory jt;
  jt.joint_names = model.joint_names();
  for (int k = 0; k < n; ++k) {
    arm::JointSample s;
    s.t = k / 100.0;
    const double w = 0.5;
    s.q = Eigen::VectorXd::Constant(5, -0.3 + 0.2 * std::sin(w * s.t));
    s.qd = Eigen::VectorXd::Constant(5, 0.2 * w * std::cos(w * s.t));
    s.qdd = Eigen::VectorXd::Constant(5, -0.2 * w * w * std::sin(w * s.t));
    // The planned pose, as `aimpath ik` writes it: the receiving side checks q's forward
    // kinematics against it.
    const Iso3 X_VT = arm::forward_kinematics(model, arm::default_mount(), s.q);
    s.target = arm::IkTarget{X_VT.translation(), X_VT.linear().col(2), X_VT.linear().col(0)};
    jt.samples.push_back(s);
  }
  return arm::joints_to_json(model, arm::default_mount(), jt, 1.0, 0.05);
}

struct Served {
  explicit Served(link::ControllerOptions options) : socket(0, "127.0.0.1"), controller(std::move(options)) {
    thread = std::thread([this] { controller.serve(socket, std::chrono::seconds(120), [this] { return stop.load(); }); });
  }
  ~Served() { halt(); }
  void halt() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
  link::UdpSocket socket;
  link::Controller controller;
  std::atomic<bool> stop{false};
  std::thread thread;
};

void bench_upload(const char* what, const std::string& text, const link::DocumentValidator& validate, int repeats) {
  const std::span<const std::uint8_t> doc(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  link::ControllerOptions options;
  options.validate = validate;
  double best = 1e300, total = 0.0;
  std::uint64_t retransmissions = 0;
  std::uint32_t chunks = 0;
  {
    Served server(options);
    link::UdpSocket socket(0, "127.0.0.1");
    for (int r = 0; r < repeats; ++r) {
      link::ControllerClient client(socket, link::loopback(server.socket.local_port()));
      const auto t0 = Clock::now();
      const link::UploadReport report = client.upload(doc);
      const double t = ms(Clock::now() - t0);
      best = std::min(best, t);
      total += t;
      retransmissions += report.retransmissions;
      chunks = report.chunks;
    }
  }
  std::printf("upload %s (%zu bytes, %u chunks) over loopback: best %.2f ms, mean %.2f ms of %d "
              "(%llu retransmissions in all; target <= 50 ms)\n",
              what, text.size(), chunks, best, total / repeats, repeats,
              static_cast<unsigned long long>(retransmissions));
}

void print_monitor(const char* what, std::size_t expected, const link::StreamMonitor& m) {
  const auto& k = m.counters();
  std::printf("%s: %zu setpoints expected, %llu received in order, %llu lost, %llu out of order, %llu late "
              "(> 1 ms behind schedule); period jitter max %.3f ms, RMS %.3f ms; worst lateness %.3f ms\n",
              what, expected, static_cast<unsigned long long>(k.received), static_cast<unsigned long long>(k.missed),
              static_cast<unsigned long long>(k.out_of_order), static_cast<unsigned long long>(k.late),
              k.max_period_error_s * 1e3, k.rms_period_error_s * 1e3, k.max_lateness_s * 1e3);
}

}  // namespace

int main(int argc, char** argv) {
  const int samples = argc > 1 ? std::atoi(argv[1]) : 10000;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  const double stream_seconds = argc > 3 ? std::atof(argv[3]) : 3.0;

  const std::string timed = timed_document(samples);
  const std::string joints = joints_document(samples);
  auto receiver_checks = [](std::span<const std::uint8_t> d) {
    link_checks::ReceivedTrajectory r = link_checks::check_trajectory(d, "bench");
    return link::DocumentInfo{r.duration_s, std::move(r.setpoints)};
  };
  auto motion_parser = [](std::span<const std::uint8_t> d) {
    const std::string_view text(reinterpret_cast<const char*>(d.data()), d.size());
    return link::DocumentInfo{motion::parse_timed_json(text, "bench").duration(), {}};
  };
  const std::string n = std::to_string(samples);
  // The receiver's check alone, in process (best of the repeats).
  for (const std::string* text : {&timed, &joints}) {
    const std::span<const std::uint8_t> doc(reinterpret_cast<const std::uint8_t*>(text->data()), text->size());
    double best_link = 1e300, best_one = 1e300, best_planner = 1e300, best_motion = 1e300;
    double cpu_one = 1e300, cpu_planner = 1e300;
    link_checks::TrajectoryChecks one_thread, planner;
    one_thread.threads = 1;
    planner.timed_reach_fast = false;
    for (int r = 0; r < repeats; ++r) {
      auto t0 = Clock::now();
      (void)link_checks::check_trajectory(doc, "bench");
      best_link = std::min(best_link, ms(Clock::now() - t0));
      double c0 = cpu_ms();
      t0 = Clock::now();
      (void)link_checks::check_trajectory(doc, "bench", one_thread);
      best_one = std::min(best_one, ms(Clock::now() - t0));
      cpu_one = std::min(cpu_one, cpu_ms() - c0);
      if (text == &timed) {
        c0 = cpu_ms();
        t0 = Clock::now();
        (void)link_checks::check_trajectory(doc, "bench", planner);
        best_planner = std::min(best_planner, ms(Clock::now() - t0));
        cpu_planner = std::min(cpu_planner, cpu_ms() - c0);
        t0 = Clock::now();
        (void)motion::parse_timed_json(*text, "bench");
        best_motion = std::min(best_motion, ms(Clock::now() - t0));
      }
    }
    char extra[320] = "";
    if (text == &timed)
      std::snprintf(extra, sizeof extra,
                    " (2 threads; 1 thread %.2f ms, CPU %.2f ms; the planner's solve for the reach %.2f ms, "
                    "CPU %.2f ms); motion::parse_timed_json %.2f ms",
                    best_one, cpu_one, best_planner, cpu_planner, best_motion);
    else
      std::snprintf(extra, sizeof extra, " (CPU %.2f ms)", cpu_one);
    std::printf("receiver's check alone, %s, %s samples (%zu bytes): check_trajectory %.2f ms%s\n",
                text == &timed ? "TIMED.json" : "JOINTS.json", n.c_str(), text->size(), best_link, extra);
  }
  bench_upload(("TIMED.json, " + n + " samples, transport only (CRC-verified)").c_str(), timed, {}, repeats);
  bench_upload(("TIMED.json, " + n + " samples, receiver's checks (link_checks::check_trajectory)").c_str(), timed,
               receiver_checks, repeats);
  bench_upload(("TIMED.json, " + n + " samples, receiver's checks by the motion DOM parser (previous)").c_str(),
               timed, motion_parser, repeats);
  bench_upload(("JOINTS.json, " + n + " samples, receiver's checks (arm limits + FK)").c_str(), joints,
               receiver_checks, repeats);

  // 3. The controller plays a 1 kHz trajectory to a subscriber.
  const int stream_samples = static_cast<int>(stream_seconds * 1000.0) + 1;
  {
    const std::string text = timed_document(stream_samples, 1000.0);
    const std::span<const std::uint8_t> doc(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
    link::UdpSocket subscriber(0, "127.0.0.1");
    link::ControllerOptions options;
    options.validate = receiver_checks;
    options.stream_to = link::loopback(subscriber.local_port());
    Served server(options);
    link::StreamMonitor monitor;
    std::thread receiver([&] {
      monitor.receive(subscriber, static_cast<std::size_t>(stream_samples),
                      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(stream_seconds + 10.0)));
    });
    link::UdpSocket socket(0, "127.0.0.1");
    link::ControllerClient client(socket, link::loopback(server.socket.local_port()));
    const auto report = client.upload(doc);
    link::ExecuteOptions run;
    run.timeout = std::chrono::milliseconds(static_cast<long long>(stream_seconds * 1000.0) + 10000);
    const auto done = client.execute(report.document_crc, run);
    receiver.join();
    print_monitor(("controller executing a 1 kHz trajectory for " + std::to_string(stream_seconds) + " s").c_str(),
                  static_cast<std::size_t>(stream_samples), monitor);
    server.halt();  // the counters are read after the serving thread ended
    const auto& k = server.controller.counters();
    std::printf("  controller side: %llu setpoints emitted, %llu later than 1 ms, worst %.3f ms; run %.3f s, "
                "%llu heartbeats\n",
                static_cast<unsigned long long>(k.stream_sent), static_cast<unsigned long long>(k.stream_late),
                k.stream_max_lateness_s * 1e3, done.elapsed_s, static_cast<unsigned long long>(done.heartbeats));
  }

  // 4. The sender streams at 1 kHz.
  {
    std::vector<link::Setpoint> setpoints(static_cast<std::size_t>(stream_samples));
    for (std::size_t i = 0; i < setpoints.size(); ++i) {
      setpoints[i].index = static_cast<std::uint32_t>(i);
      setpoints[i].joint_count = 5;
      setpoints[i].t = static_cast<double>(i) * 1e-3;
    }
    link::UdpSocket receiver_socket(0, "127.0.0.1");
    link::StreamMonitor monitor;
    std::thread receiver([&] {
      monitor.receive(receiver_socket, setpoints.size(),
                      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(stream_seconds + 10.0)));
    });
    link::UdpSocket socket(0, "127.0.0.1");
    const auto report = link::stream_setpoints(socket, link::loopback(receiver_socket.local_port()), 7, 1, setpoints,
                                               Clock::now() + std::chrono::milliseconds(5));
    receiver.join();
    print_monitor(("sender's stream_setpoints at 1 kHz for " + std::to_string(stream_seconds) + " s").c_str(),
                  setpoints.size(), monitor);
    std::printf("  sender side: %llu sent, %llu refused, %llu later than 1 ms, worst %.3f ms\n",
                static_cast<unsigned long long>(report.sent), static_cast<unsigned long long>(report.send_failed),
                static_cast<unsigned long long>(report.late), report.max_lateness_s * 1e3);
  }
  return 0;
}
