// Execution and the setpoint stream over real UDP sockets on loopback: the sender's paced
// stream and the controller playing its validated trajectory to a subscriber arrive
// complete, in order and equal to the trajectory; a refused JOINTS document's reason
// reaches the sender and the status; EXECUTE names what it runs; STOP holds. Timing is
// never asserted (the machine is shared): only counts, order and values, each wait bounded.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "aimpath/arm/joints_io.hpp"
#include "aimpath/link/controller.hpp"
#include "aimpath/link/sender.hpp"
#include "aimpath/link/stream.hpp"
#include "aimpath/link_checks/trajectory.hpp"
#include "aimpath/motion/timed_io.hpp"
#include "controller_thread.hpp"

namespace aimpath::link {
namespace {

using namespace std::chrono_literals;
using link_checks::check_trajectory;
using link_checks::ReceivedTrajectory;

std::vector<std::uint8_t> bytes_of(const std::string& s) { return {s.begin(), s.end()}; }

// A straight pass at 0.04 m/s sampled at 1 kHz (the stream's rate), tool pointing down.
std::string timed_1khz(int n) {
  motion::TimedTrajectory timed;
  timed.timing.rate = 1000.0;
  for (int k = 0; k < n; ++k) {
    motion::TimedSample s;
    s.t = k / 1000.0;
    s.s = 0.04 * s.t;
    s.p = Vec3(0.6 + s.s, 0.01 * std::sin(20.0 * s.s), -1.2);
    s.v = Vec3(0.04, 0.0, 0.0);
    s.speed = 0.04;
    s.n = Vec3::UnitX();
    s.a = Vec3(0.0, 0.0, -1.0);
    s.o = s.a.cross(s.n);
    timed.samples.push_back(s);
  }
  return motion::timed_to_json(timed);
}

DocumentInfo checked(std::span<const std::uint8_t> document) {
  ReceivedTrajectory r = check_trajectory(document, "received document");
  return DocumentInfo{r.duration_s, std::move(r.setpoints)};
}

void expect_equal(const Setpoint& got, const Setpoint& want) {
  EXPECT_EQ(got.index, want.index);
  EXPECT_EQ(got.joint_count, want.joint_count);
  EXPECT_EQ(got.t, want.t);  // exact: the stream carries IEEE 754 binary64 as is
  EXPECT_EQ(got.p_VT, want.p_VT);
  EXPECT_EQ(got.a_V, want.a_V);
  EXPECT_EQ(got.n_V, want.n_V);
  EXPECT_EQ(got.q, want.q);
}

using test_support::ControllerThread;

TEST(LinkStream, SenderStreamAt1kHzArrivesCompleteInOrderAndEqual) {
  constexpr std::size_t kCount = 500;  // 0.5 s at 1 kHz
  std::vector<Setpoint> setpoints(kCount);
  for (std::size_t i = 0; i < kCount; ++i) {
    Setpoint& s = setpoints[i];
    s.index = static_cast<std::uint32_t>(i);
    s.joint_count = 5;
    s.t = static_cast<double>(i) * 1e-3;
    s.p_VT = {0.5 + 1e-4 * static_cast<double>(i), -0.25, -1.0};
    s.a_V = {0.0, 0.0, -1.0};
    s.n_V = {1.0, 0.0, 0.0};
    for (std::size_t j = 0; j < 5; ++j) s.q[j] = std::sin(0.001 * static_cast<double>(i * (j + 1)));
  }
  UdpSocket receiver(0, "127.0.0.1");
  StreamMonitor monitor;
  std::vector<Setpoint> got;
  std::thread listen([&] { monitor.receive(receiver, kCount, 10s, &got); });
  UdpSocket socket(0, "127.0.0.1");
  const StreamReport report =
      stream_setpoints(socket, loopback(receiver.local_port()), 99, 1, setpoints, Clock::now() + 20ms);
  listen.join();
  EXPECT_EQ(report.sent, kCount);
  EXPECT_EQ(report.send_failed, 0u);
  const StreamCounters& k = monitor.counters();
  EXPECT_EQ(k.received, kCount);
  EXPECT_EQ(k.missed, 0u);
  EXPECT_EQ(k.out_of_order, 0u);
  EXPECT_EQ(k.invalid, 0u);
  ASSERT_EQ(got.size(), kCount);
  for (std::size_t i = 0; i < kCount; ++i) expect_equal(got[i], setpoints[i]);
}

TEST(LinkStream, MonitorCountsLossReorderAndGarbage) {
  StreamMonitor m;
  const auto t0 = Clock::time_point{} + 1h;
  auto datagram = [](std::uint32_t index) {
    Setpoint s;
    s.index = index;
    s.t = index * 1e-3;
    return encode_datagram({MessageType::kSetpoint, 1, index + 1}, encode(s));
  };
  EXPECT_TRUE(m.on_datagram(datagram(0), t0));
  EXPECT_TRUE(m.on_datagram(datagram(1), t0 + 1ms));
  EXPECT_TRUE(m.on_datagram(datagram(4), t0 + 4ms));   // 2 and 3 lost
  EXPECT_FALSE(m.on_datagram(datagram(3), t0 + 5ms));  // arrives after 4: dropped
  EXPECT_FALSE(m.on_datagram(datagram(4), t0 + 5ms));  // duplicate
  EXPECT_TRUE(m.on_datagram(datagram(5), t0 + 9ms));   // 4 ms behind its schedule
  std::vector<std::uint8_t> bad = datagram(6);
  bad[30] ^= 1;  // CRC
  EXPECT_FALSE(m.on_datagram(bad, t0 + 9ms));
  const StreamCounters& k = m.counters();
  EXPECT_EQ(k.received, 4u);
  EXPECT_EQ(k.missed, 2u);
  EXPECT_EQ(k.out_of_order, 2u);
  EXPECT_EQ(k.invalid, 1u);
  EXPECT_EQ(k.late, 1u);  // only index 5: 9 ms for t = 5 ms
  EXPECT_NEAR(k.max_lateness_s, 4e-3, 1e-9);
  EXPECT_NEAR(k.max_period_error_s, 4e-3, 1e-9);  // 5 ms between 4 and 5 instead of 1
}

TEST(LinkStream, ControllerPlaysTheValidatedTrajectoryToItsSubscriber) {
  const std::string text = timed_1khz(501);  // 0.5 s at 1 kHz
  const auto doc = bytes_of(text);
  const ReceivedTrajectory expected = check_trajectory(doc, "expected");
  UdpSocket subscriber(0, "127.0.0.1");
  ControllerOptions options;
  options.validate = checked;
  options.stream_to = loopback(subscriber.local_port());
  options.watchdog = 500ms;  // generous for a loaded machine; the unit tests check the edge
  ControllerThread server(options);
  StreamMonitor monitor;
  std::vector<Setpoint> got;
  std::thread listen([&] { monitor.receive(subscriber, expected.setpoints.size(), 15s, &got); });

  UdpSocket socket(0, "127.0.0.1");
  ControllerClient client(socket, server.endpoint());
  const UploadReport upload = client.upload(doc);
  std::vector<double> progress;
  ExecuteOptions run;
  run.timeout = 10s;
  const ExecutionReport done =
      client.execute(upload.document_crc, run, [&](const StatusPayload& s) { progress.push_back(s.progress); });
  listen.join();
  EXPECT_EQ(done.final_status.state, ControllerState::kDone);
  EXPECT_EQ(done.final_status.progress, 1.0);
  ASSERT_FALSE(progress.empty());
  for (std::size_t i = 1; i < progress.size(); ++i) EXPECT_GE(progress[i], progress[i - 1]);

  const StreamCounters& k = monitor.counters();
  EXPECT_EQ(k.received, expected.setpoints.size());
  EXPECT_EQ(k.missed, 0u);
  EXPECT_EQ(k.out_of_order, 0u);
  ASSERT_EQ(got.size(), expected.setpoints.size());
  for (std::size_t i = 0; i < got.size(); ++i) expect_equal(got[i], expected.setpoints[i]);

  // A retransmitted EXECUTE of the same run (the sender's run id) is answered, not rerun.
  server.stop();
  EXPECT_EQ(server.controller().counters().runs_started, 1u);
  EXPECT_EQ(server.controller().counters().runs_done, 1u);
  EXPECT_EQ(server.controller().state(), ControllerState::kDone);
}

TEST(LinkStream, RefusedJointsReachTheSenderAndTheStatusWithTheReason) {
  arm::JointTrajectory jt;
  jt.joint_names = arm::paper_arm().joint_names();
  for (int k = 0; k < 20; ++k) {
    arm::JointSample s;
    s.t = k / 100.0;
    s.q = Eigen::VectorXd::Constant(5, -0.3);
    s.qd = Eigen::VectorXd::Zero(5);
    s.qdd = Eigen::VectorXd::Zero(5);
    jt.samples.push_back(s);
  }
  jt.samples[12].q[1] = 0.7;  // shoulder above its 0.5236 rad limit
  const auto doc = bytes_of(arm::joints_to_json(arm::paper_arm(), arm::default_mount(), jt, 1.0, 0.05));
  ControllerOptions options;
  options.validate = checked;
  ControllerThread server(options);
  UdpSocket socket(0, "127.0.0.1");
  ControllerClient client(socket, server.endpoint());
  try {
    client.upload(doc);
    FAIL() << "a JOINTS document outside the limits was accepted";
  } catch (const ControllerRefused& e) {
    EXPECT_EQ(e.error(), LinkError::kInvalidDocument);
    EXPECT_NE(std::string(e.what()).find("sample 12 (t = 0.120 s): joint 'shoulder' position 0.7 rad outside"),
              std::string::npos)
        << e.what();
  }
  const StatusPayload status = client.command(MessageType::kHeartbeat);
  EXPECT_EQ(status.state, ControllerState::kIdle);
  EXPECT_EQ(status.last_error, LinkError::kInvalidDocument);
  EXPECT_NE(status.message.find("joint 'shoulder' position 0.7 rad outside"), std::string::npos) << status.message;
  // Nothing to execute.
  EXPECT_THROW(client.execute(0x1234u), ControllerRefused);
}

TEST(LinkStream, ExecuteNamesTheAcceptedTrajectoryAndStopHolds) {
  const auto doc = bytes_of(timed_1khz(3001));  // 3 s
  ControllerOptions options;
  options.validate = checked;
  options.watchdog = 500ms;
  ControllerThread server(options);
  UdpSocket socket(0, "127.0.0.1");
  ControllerClient client(socket, server.endpoint());
  const UploadReport upload = client.upload(doc);
  try {
    client.execute(upload.document_crc ^ 1u);
    FAIL() << "EXECUTE of another document started";
  } catch (const ControllerRefused& e) {
    EXPECT_EQ(e.error(), LinkError::kWrongTrajectory);
  }
  // An operator's STOP from another console while the run goes on.
  std::atomic<bool> started{false};
  std::thread console([&] {
    for (int i = 0; i < 2000 && !started; ++i) std::this_thread::sleep_for(1ms);
    std::this_thread::sleep_for(100ms);
    UdpSocket s(0, "127.0.0.1");
    ControllerClient operator_console(s, server.endpoint());
    EXPECT_EQ(operator_console.command(MessageType::kStop).state, ControllerState::kHold);
  });
  ExecuteOptions run;
  run.timeout = 10s;
  try {
    client.execute(upload.document_crc, run, [&](const StatusPayload&) { started = true; });
    FAIL() << "the run ended DONE despite STOP";
  } catch (const ControllerRefused& e) {
    FAIL() << "refused: " << e.what();
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("ended the trajectory in HOLD: stopped"), std::string::npos) << e.what();
  }
  console.join();
  // HOLD until ARM; then it runs again.
  EXPECT_EQ(client.command(MessageType::kExecute).state, ControllerState::kHold);
  EXPECT_EQ(client.command(MessageType::kArm).state, ControllerState::kReady);
  server.stop();
  EXPECT_EQ(server.controller().counters().runs_started, 1u);
  EXPECT_LT(server.controller().setpoints_emitted(), 3001u);
}

}  // namespace
}  // namespace aimpath::link
