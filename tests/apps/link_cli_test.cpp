// `aimpath send` and `aimpath listen` end to end on loopback: listen --once stores the
// identical document; send's exit codes and one-line errors; the receiving side runs the
// motion and arm checks again and refuses what they reject (exit 6); send --execute runs
// the trajectory to DONE while listen streams its setpoints to a subscriber.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "aimpath/arm/joints_io.hpp"
#include "aimpath/link/stream.hpp"
#include "aimpath/link/wire.hpp"
#include "aimpath/link/udp_socket.hpp"
#include "aimpath/motion/timed_io.hpp"
#include "cli_fixture.hpp"

namespace aimpath {
namespace {

namespace fs = std::filesystem;

using testing_cli::Outcome;
using testing_cli::slurp;
using testing_cli::spit;

// A port that was free a moment ago (the kernel picks it; the socket is then closed).
std::uint16_t free_udp_port() {
  link::UdpSocket probe(0, "127.0.0.1");
  return probe.local_port();
}

// A straight timed pass at 0.01 m/s, 100 Hz, tool pointing down (-z), travel along +x,
// in the paper's arm's reach at its default mount (x from 0.6 m, 0.2 m long at most).
std::string timed_json(int samples, double approach_length = 1.0) {
  motion::TimedTrajectory timed;
  for (int k = 0; k < samples; ++k) {
    motion::TimedSample s;
    s.t = k / 100.0;
    s.s = 0.01 * s.t;
    s.p = Vec3(0.6 + s.s, 0.0, -1.2);
    s.v = Vec3(0.01, 0.0, 0.0);
    s.a = Vec3(0.0, 0.0, -approach_length);
    s.speed = 0.01;
    timed.samples.push_back(s);
  }
  timed.length = timed.samples.back().s;
  timed.tolerance = 0.001;
  return motion::timed_to_json(timed);
}

class LinkCliTest : public testing_cli::CliFixture {};

TEST_F(LinkCliTest, ListenOnceStoresTheIdenticalDocument) {
  const std::string text = timed_json(2000);  // ~1 MB: hundreds of chunks
  spit(path("timed.json"), text);
  const std::string port = std::to_string(free_udp_port());
  const Process listener =
      start({"listen", "--port", port, "--bind", "127.0.0.1", "--once", "-o", path("got.json"), "--duration", "20"},
            "listen");
  // send retransmits BEGIN until the listener is up, so no start-up sleep is needed.
  const Outcome sent = run({"send", path("timed.json"), "--to", "127.0.0.1:" + port, "--timeout", "10"});
  EXPECT_EQ(sent.exit_code, 0) << sent.err;
  EXPECT_NE(sent.err.find("accepted by 127.0.0.1:" + port), std::string::npos) << sent.err;
  const Outcome listened = wait(listener);
  EXPECT_EQ(listened.exit_code, 0) << listened.err;
  EXPECT_NE(listened.err.find("accepted aimpath.timed/1, 2000 samples"), std::string::npos) << listened.err;
  EXPECT_EQ(slurp(path("got.json")), text);
}

TEST_F(LinkCliTest, ReceivingSideRefusesWhatTheMotionChecksReject) {
  // Structurally a timed document, but a is not a unit vector: only the motion parser,
  // run again by the controller, sees it.
  spit(path("bad_a.json"), timed_json(50, 2.0));
  const std::string port = std::to_string(free_udp_port());
  const Process listener = start(
      {"listen", "--port", port, "--bind", "127.0.0.1", "--once", "-o", path("got.json"), "--duration", "1.5"},
      "listen");
  const Outcome sent = run({"send", path("bad_a.json"), "--to", "127.0.0.1:" + port, "--timeout", "5"});
  expect_error(sent, 6, "rejected the trajectory");
  const Outcome listened = wait(listener);
  EXPECT_EQ(listened.exit_code, 5) << listened.err;
  EXPECT_NE(listened.err.find("listen: rejected an upload"), std::string::npos) << listened.err;
  EXPECT_FALSE(fs::exists(path("got.json")));
}

// The paper's arm holding still at q = -0.3 rad for `samples` samples at 100 Hz.
std::string joints_json(int samples, int bad_sample = -1) {
  arm::JointTrajectory jt;
  jt.joint_names = arm::paper_arm().joint_names();
  for (int k = 0; k < samples; ++k) {
    arm::JointSample s;
    s.t = k / 100.0;
    s.q = Eigen::VectorXd::Constant(5, -0.3);
    s.qd = Eigen::VectorXd::Zero(5);
    s.qdd = Eigen::VectorXd::Zero(5);
    if (k == bad_sample) s.q[1] = 0.7;  // shoulder above its 0.5236 rad limit
    jt.samples.push_back(s);
  }
  return arm::joints_to_json(arm::paper_arm(), arm::default_mount(), jt, 1.0, 0.05);
}

TEST_F(LinkCliTest, JointsOutsideTheArmsLimitsAreRefusedWithExit6AndTheReason) {
  spit(path("joints.json"), joints_json(30, 12));
  const std::string port = std::to_string(free_udp_port());
  const Process listener = start(
      {"listen", "--port", port, "--bind", "127.0.0.1", "--once", "-o", path("got.json"), "--duration", "1.5"},
      "listen");
  const Outcome sent = run({"send", path("joints.json"), "--to", "127.0.0.1:" + port, "--timeout", "5"});
  expect_error(sent, 6, "sample 12 (t = 0.120 s): joint 'shoulder' position 0.7 rad outside");
  const Outcome listened = wait(listener);
  EXPECT_EQ(listened.exit_code, 5) << listened.err;
  EXPECT_NE(listened.err.find("listen: rejected an upload (1 so far): document failed validation: received "
                              "document: sample 12"),
            std::string::npos)
      << listened.err;
  EXPECT_FALSE(fs::exists(path("got.json")));
}

TEST_F(LinkCliTest, SendExecuteRunsToDoneWhileListenStreamsTheSetpoints) {
  spit(path("joints.json"), joints_json(40));  // 0.39 s
  link::UdpSocket subscriber(0, "127.0.0.1");
  link::StreamMonitor monitor;
  std::vector<link::Setpoint> got;
  std::thread receive([&] { monitor.receive(subscriber, 40, std::chrono::seconds(20), &got); });
  const std::string port = std::to_string(free_udp_port());
  const Process listener =
      start({"listen", "--port", port, "--bind", "127.0.0.1", "--once", "--duration", "20", "--watchdog-ms", "500",
             "--stream", "127.0.0.1:" + std::to_string(subscriber.local_port())},
            "listen");
  ::unsetenv("AIMPATH_QUIET");  // the fixture's: this run's progress lines are checked
  const Outcome sent =
      run({"send", path("joints.json"), "--to", "127.0.0.1:" + port, "--timeout", "10", "--execute"});
  ::setenv("AIMPATH_QUIET", "1", 1);
  receive.join();
  EXPECT_EQ(sent.exit_code, 0) << sent.err;
  EXPECT_NE(sent.err.find("send: EXECUTING 0 % of 0.39 s"), std::string::npos) << sent.err;
  EXPECT_NE(sent.err.find("send: executed by 127.0.0.1:" + port), std::string::npos) << sent.err;
  EXPECT_NE(sent.err.find("state DONE"), std::string::npos) << sent.err;
  const Outcome listened = wait(listener);  // --once: after the run's end
  EXPECT_EQ(listened.exit_code, 0) << listened.err;
  EXPECT_NE(listened.err.find("listen: state EXECUTING (40 setpoints)"), std::string::npos) << listened.err;
  EXPECT_NE(listened.err.find("listen: state DONE after 40 of 40 setpoints"), std::string::npos) << listened.err;
  // The subscriber got the whole trajectory in order: the joints sent, at their times.
  EXPECT_EQ(monitor.counters().received, 40u);
  EXPECT_EQ(monitor.counters().missed, 0u);
  ASSERT_EQ(got.size(), 40u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].index, i);
    EXPECT_EQ(got[i].joint_count, 5);
    EXPECT_EQ(got[i].t, static_cast<double>(i) / 100.0);
    EXPECT_EQ(got[i].q[1], -0.3);
  }
}

TEST_F(LinkCliTest, SendExecuteFailsWithExit5WhenTheWatchdogHolds) {
  // A 1 ms watchdog: the sender's heartbeats (every 10 ms) cannot keep it fed.
  spit(path("joints.json"), joints_json(40));
  const std::string port = std::to_string(free_udp_port());
  const Process listener =
      start({"listen", "--port", port, "--bind", "127.0.0.1", "--duration", "3", "--watchdog-ms", "1"}, "listen");
  const Outcome sent =
      run({"send", path("joints.json"), "--to", "127.0.0.1:" + port, "--timeout", "10", "--execute"});
  EXPECT_EQ(sent.exit_code, 5) << sent.err;
  EXPECT_NE(sent.err.find("aimpath: controller 127.0.0.1:" + port + " ended the trajectory in HOLD: watchdog"),
            std::string::npos)
      << sent.err;
  const Outcome listened = wait(listener);
  EXPECT_EQ(listened.exit_code, 0) << listened.err;
  EXPECT_NE(listened.err.find("listen: state HOLD after"), std::string::npos) << listened.err;
}

TEST_F(LinkCliTest, NobodyListeningIsExit5WithinTheTimeout) {
  spit(path("timed.json"), timed_json(10));
  const auto start_time = std::chrono::steady_clock::now();
  const Outcome r = run({"send", path("timed.json"), "--to", "127.0.0.1:" + std::to_string(free_udp_port()),
                         "--timeout", "0.3"});
  expect_error(r, 5, "did not answer");
  EXPECT_LT(std::chrono::steady_clock::now() - start_time, std::chrono::seconds(5));  // bounded, not a speed claim
}

TEST_F(LinkCliTest, BadInputsHaveTheirExitCodes) {
  spit(path("traj.json"), "{\"format\": \"aimpath.trajectory/1\", \"points\": []}");
  expect_error(run({"send", path("traj.json"), "--to", "127.0.0.1:9"}), 3, "format");
  spit(path("broken.json"), "{\"format\": ");
  expect_error(run({"send", path("broken.json"), "--to", "127.0.0.1:9"}), 3, "broken.json");
  expect_error(run({"send", path("missing.json"), "--to", "127.0.0.1:9"}), 4, "missing.json");
  fs::create_directories(path("folder.json"));
  expect_error(run({"send", path("folder.json"), "--to", "127.0.0.1:9"}), 4, "folder.json: is a folder, not a file");
  spit(path("timed.json"), timed_json(3));
  expect_error(run({"send", path("timed.json"), "--to", "127.0.0.1"}), 2, "--to");
  expect_error(run({"send", path("timed.json"), "--to", "127.0.0.1:70000"}), 2, "--to");
  expect_error(run({"send", path("timed.json"), "--to", "127.0.0.1:9", "--timeout", "-1"}), 2, "--timeout");
  expect_error(run({"send", path("timed.json"), "--to", "127.0.0.1:9", "--timeout", "1e30"}), 2, "--timeout");
  expect_error(run({"listen", "--port", "70000"}), 2, "--port");
  expect_error(run({"listen", "--port", "0", "--watchdog-ms", "1e30"}), 2, "--watchdog-ms");
  expect_error(run({"listen", "--port", "0", "--stream", "nowhere"}), 2, "--stream");
  expect_error(run({"listen", "--port", "0", "--arm", path("missing.urdf")}), 4, "missing.urdf");
  spit(path("long.json"), timed_json(1000));  // 9.99 s
  expect_error(run({"send", path("long.json"), "--to", "127.0.0.1:9", "--execute", "--timeout", "5"}), 2,
               "--timeout");
}

// The paper's arm holding still at q = -0.3 rad, solved for the mount X_VB.
std::string joints_for_mount(int samples, const Iso3& X_VB) {
  arm::JointTrajectory jt;
  jt.joint_names = arm::paper_arm().joint_names();
  for (int k = 0; k < samples; ++k) {
    arm::JointSample s;
    s.t = k / 100.0;
    s.q = Eigen::VectorXd::Constant(5, -0.3);
    s.qd = Eigen::VectorXd::Zero(5);
    s.qdd = Eigen::VectorXd::Zero(5);
    jt.samples.push_back(s);
  }
  return arm::joints_to_json(arm::paper_arm(), X_VB, jt, 1.0, 0.05);
}

TEST_F(LinkCliTest, JointsSolvedForAnotherMountAreRefusedNamingBothMounts) {
  spit(path("joints_mount.json"), joints_for_mount(30, arm::mount_pose(0.3, 0, -0.9, 180, 0, 0)));
  const std::string port = std::to_string(free_udp_port());
  const Process listener =
      start({"listen", "--port", port, "--bind", "127.0.0.1", "--once", "--duration", "1.5"}, "listen");
  const Outcome sent = run({"send", path("joints_mount.json"), "--to", "127.0.0.1:" + port, "--timeout", "5"});
  expect_error(sent, 6,
               "received document: mount: solved for the mount xyz (0.3, 0, -0.9) m, rpy (180, 0, 0) deg, this "
               "controller's arm is mounted at xyz (0.3, 0, -0.8) m");
  EXPECT_EQ(wait(listener).exit_code, 5);
  // The controller mounted there accepts it.
  const std::string port2 = std::to_string(free_udp_port());
  const Process mounted = start({"listen", "--port", port2, "--bind", "127.0.0.1", "--once", "--duration", "20",
                                 "--mount", "0.3 0 -0.9 180 0 0"},
                                "listen2");
  const Outcome accepted = run({"send", path("joints_mount.json"), "--to", "127.0.0.1:" + port2, "--timeout", "10"});
  EXPECT_EQ(accepted.exit_code, 0) << accepted.err;
  EXPECT_EQ(wait(mounted).exit_code, 0);
}

TEST_F(LinkCliTest, AWaistJumpIsRefusedNamingTheSampleJointAndValue) {
  // The stated qd stay 0: the jump is found in q itself.
  std::string text = joints_for_mount(30, arm::default_mount());
  const std::string still = "[-0.3,-0.3,-0.3,-0.3,-0.3]";
  std::size_t at = 0;
  for (int k = 0; k <= 20; ++k) at = text.find("\"q\":" + still, at + 1);
  ASSERT_NE(at, std::string::npos);
  text.replace(at + 4, still.size(), "[0.7,-0.3,-0.3,-0.3,-0.3]");  // sample 20: +1 rad in 10 ms
  spit(path("jump.json"), text);
  const std::string port = std::to_string(free_udp_port());
  const Process listener =
      start({"listen", "--port", port, "--bind", "127.0.0.1", "--once", "--duration", "1.5"}, "listen");
  const Outcome sent = run({"send", path("jump.json"), "--to", "127.0.0.1:" + port, "--timeout", "5"});
  expect_error(sent, 6, "sample 20 (t = 0.200 s): joint 'waist' moves 1 rad from sample 19 in 0.01 s (100 rad/s");
  EXPECT_EQ(wait(listener).exit_code, 5);
}

// Hostile files made from `aimpath ik`'s own output: q = 0 everywhere
// while every sample still claims position_error_m 0, and a TIMED pass moved out of reach.
TEST_F(LinkCliTest, WhatTheFileClaimsAboutItselfIsNotBelieved) {
  spit(path("timed.json"), timed_json(50));
  // The path's 50 samples alone (no approach and retreat).
  const Outcome solved = run({"ik", path("timed.json"), "--approach", "0", "-o", path("joints.json")});
  ASSERT_EQ(solved.exit_code, 0) << solved.err;
  std::string text = slurp(path("joints.json"));
  ASSERT_NE(text.find("\"position_error_m\":"), std::string::npos);
  int zeroed = 0;
  for (std::size_t at = text.find("\"q\":["); at != std::string::npos; at = text.find("\"q\":[", at + 1)) {
    const std::size_t end = text.find(']', at);
    text.replace(at + 5, end - at - 5, "0.0,0.0,0.0,0.0,0.0");
    ++zeroed;
  }
  ASSERT_EQ(zeroed, 50);
  spit(path("zero.json"), text);
  std::string far = timed_json(50);
  for (std::size_t at = far.find("\"p\":[0."); at != std::string::npos; at = far.find("\"p\":[0.", at + 1))
    far[at + 5] = '3';  // x from 0.6 m to 3.6 m: beyond a 1.1 m arm
  spit(path("far.json"), far);
  for (const auto& [file, why] : {std::pair{"zero.json", "sample 0 (t = 0.000 s): q puts the tool"},
                                  std::pair{"far.json", "samples[0]: the controller's arm 'paper_5dof' cannot reach"}}) {
    const std::string port = std::to_string(free_udp_port());
    const Process listener =
        start({"listen", "--port", port, "--bind", "127.0.0.1", "--once", "--duration", "1.5"}, "listen");
    expect_error(run({"send", path(file), "--to", "127.0.0.1:" + port, "--timeout", "5"}), 6, why);
    EXPECT_EQ(wait(listener).exit_code, 5);
  }
}

TEST_F(LinkCliTest, AfterAWatchdogHoldTheOperatorReArmsAndStopsFromTheCommandLine) {
  spit(path("joints.json"), joints_json(40));
  const std::string port = std::to_string(free_udp_port());
  const std::string to = "127.0.0.1:" + port;
  const Process listener =
      start({"listen", "--port", port, "--bind", "127.0.0.1", "--duration", "6", "--watchdog-ms", "1"}, "listen");
  const Outcome held = run({"send", path("joints.json"), "--to", to, "--timeout", "5", "--execute"});
  EXPECT_EQ(held.exit_code, 5) << held.err;
  EXPECT_NE(held.err.find("in HOLD: watchdog"), std::string::npos) << held.err;
  EXPECT_NE(held.err.find("(re-arm: aimpath send --to " + to + " --rearm)"), std::string::npos) << held.err;
  // In HOLD the run is refused until the operator re-arms.
  const Outcome refused = run({"send", path("joints.json"), "--to", to, "--timeout", "5", "--execute"});
  EXPECT_EQ(refused.exit_code, 6) << refused.err;
  EXPECT_NE(refused.err.find("EXECUTE refused in HOLD"), std::string::npos) << refused.err;
  const Outcome rearmed = run({"send", "--to", to, "--rearm"});
  EXPECT_EQ(rearmed.exit_code, 0) << rearmed.err;
  EXPECT_NE(rearmed.err.find("send: rearm: controller " + to + " in state READY"), std::string::npos) << rearmed.err;
  const Outcome stopped = run({"send", "--to", to, "--stop"});
  EXPECT_EQ(stopped.exit_code, 0) << stopped.err;
  EXPECT_NE(stopped.err.find("send: stop: controller " + to + " in state HOLD"), std::string::npos) << stopped.err;
  EXPECT_EQ(run({"send", "--to", to, "--rearm"}).exit_code, 0);
  const Outcome listened = wait(listener);
  EXPECT_EQ(listened.exit_code, 0) << listened.err;
  EXPECT_NE(listened.err.find("listen: state READY"), std::string::npos) << listened.err;
  // Usage: a command takes no document; nothing at all is a usage error.
  expect_error(run({"send", path("joints.json"), "--to", to, "--stop"}), 2, "--stop");
  expect_error(run({"send", "--to", to}), 2, "document");
  expect_error(run({"send", "--to", to, "--stop", "--rearm"}), 2, "--stop");
}

TEST_F(LinkCliTest, ListenDurationEndingMidRunSaysSoAndExits5) {
  spit(path("joints.json"), joints_json(300));  // 2.99 s
  const std::string port = std::to_string(free_udp_port());
  const Process listener = start(
      {"listen", "--port", port, "--bind", "127.0.0.1", "--duration", "1", "--watchdog-ms", "60000"}, "listen");
  const Outcome sent =
      run({"send", path("joints.json"), "--to", "127.0.0.1:" + port, "--timeout", "10", "--execute"});
  const Outcome listened = wait(listener);
  EXPECT_EQ(listened.exit_code, 5) << listened.err;
  EXPECT_NE(listened.err.find("listen: --duration ended during the run: HOLD after"), std::string::npos)
      << listened.err;
  EXPECT_NE(listened.err.find("of 300 setpoints"), std::string::npos) << listened.err;
  // The sender hears it at once from the controller's last STATUS.
  EXPECT_EQ(sent.exit_code, 5) << sent.err;
  EXPECT_NE(sent.err.find("ended the trajectory in HOLD: stopped (re-arm first): listen: --duration ended during the run"),
            std::string::npos)
      << sent.err;
}

TEST_F(LinkCliTest, SendIsAcceptedOnlyWhenTheListenerStoredTheFile) {
  spit(path("joints.json"), joints_json(30));
  const std::string port = std::to_string(free_udp_port());
  const Process listener = start({"listen", "--port", port, "--bind", "127.0.0.1", "--once", "-o",
                                  "/nonexistent/dir/x.json", "--duration", "1.5"},
                                 "listen");
  const Outcome sent = run({"send", path("joints.json"), "--to", "127.0.0.1:" + port, "--timeout", "5"});
  expect_error(sent, 6, "not stored: /nonexistent/dir/x.json");
  EXPECT_EQ(sent.err.find("accepted by"), std::string::npos) << sent.err;
  const Outcome listened = wait(listener);
  EXPECT_EQ(listened.exit_code, 5) << listened.err;
  EXPECT_NE(listened.err.find("0 accepted"), std::string::npos) << listened.err;
}

long resident_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

TEST_F(LinkCliTest, FourBeginsDeclaring64MiBNeitherRaiseTheListenersMemoryNorBlockSend) {
  spit(path("joints.json"), joints_json(30));
  const std::string port = std::to_string(free_udp_port());
  const link::Endpoint to = link::loopback(static_cast<std::uint16_t>(std::stoi(port)));
  const Process listener =
      start({"listen", "--port", port, "--bind", "127.0.0.1", "--once", "--duration", "20"}, "listen");
  link::UdpSocket attacker(0, "127.0.0.2");  // another host (all of 127/8 is loopback)
  std::vector<std::uint8_t> reply(link::kMaxDatagram + 1);
  const std::uint32_t declared = 64u << 20;
  // The first BEGIN is retransmitted until the listener is up (bounded).
  bool up = false;
  for (int attempt = 0; attempt < 200 && !up; ++attempt) {
    attacker.send_to(link::encode_datagram({link::MessageType::kBegin, 501, static_cast<std::uint32_t>(attempt + 1)},
                                           link::encode(link::BeginPayload{declared, 1396, (declared + 1395) / 1396, 1})),
                     to);
    up = attacker.receive(reply, std::chrono::milliseconds(50)).has_value();
  }
  ASSERT_TRUE(up);
  const long before_kib = resident_kib(listener.pid);
  for (std::uint32_t k = 2; k <= 4; ++k) {
    attacker.send_to(link::encode_datagram({link::MessageType::kBegin, 500 + k, 1},
                                           link::encode(link::BeginPayload{declared, 1396, (declared + 1395) / 1396, k})),
                     to);
    ASSERT_TRUE(attacker.receive(reply, std::chrono::seconds(2)).has_value());
  }
  const long after_kib = resident_kib(listener.pid);
  ASSERT_GT(before_kib, 0);
  EXPECT_LT(after_kib - before_kib, 8 * 1024) << before_kib << " KiB before, " << after_kib << " KiB after";
  const Outcome sent = run({"send", path("joints.json"), "--to", "127.0.0.1:" + port, "--timeout", "10"});
  EXPECT_EQ(sent.exit_code, 0) << sent.err;
  EXPECT_EQ(sent.err.find("busy"), std::string::npos) << sent.err;
  EXPECT_EQ(wait(listener).exit_code, 0);
}

TEST_F(LinkCliTest, AUrdfNestedDeepIsAOneLineInputError) {
  std::string deep = "<robot name=\"r\">";
  for (int i = 0; i < 50000; ++i) deep += "<a>";
  for (int i = 0; i < 50000; ++i) deep += "</a>";
  spit(path("deep.urdf"), deep + "</robot>\n");
  expect_error(run({"listen", "--port", "0", "--arm", path("deep.urdf"), "--duration", "1"}), 3,
               "deep.urdf: line 1: elements nested deeper than 100 levels");
  spit(path("timed.json"), timed_json(10));
  expect_error(run({"reach", path("timed.json"), "--arm", path("deep.urdf")}), 3, "nested deeper than 100");
}

}  // namespace
}  // namespace aimpath
