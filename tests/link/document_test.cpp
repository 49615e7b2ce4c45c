// The link's reader of the documents it carries (link::read_document, check_tool_motion,
// inspect_document), with no arm model: the layout is read, the values of a TIMED document
// judged by check_tool_motion, and the messages are every reader's (common/json_rules.hpp).
// The arm-aware checks and the comparison with the motion stage's reader are in
// tests/link_checks/.
#include <gtest/gtest.h>

#include <string>

#include "aimpath/arm/joints_io.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/link/document.hpp"
#include "aimpath/motion/timed_io.hpp"

namespace aimpath::link {
namespace {

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// A straight pass at 0.04 m/s, 100 Hz, tool pointing down.
motion::TimedTrajectory timed_pass(int n) {
  motion::TimedTrajectory timed;
  timed.timing.speed = 0.05;
  timed.timing.rate = 100.0;
  for (int k = 0; k < n; ++k) {
    motion::TimedSample s;
    s.t = k / 100.0;
    s.s = 0.04 * s.t;
    s.p = Vec3(0.6 + s.s, 0.0, -1.2);
    s.v = Vec3(0.04, 0.0, 0.0);
    s.speed = 0.04;
    s.n = Vec3::UnitX();
    s.a = Vec3(0.0, 0.0, -1.0);
    s.o = s.a.cross(s.n);
    timed.samples.push_back(s);
  }
  return timed;
}

std::string refusal(const std::string& text) {
  try {
    check_tool_motion(read_document(bytes(text), "doc"), "doc");
    return "";
  } catch (const InputError& e) {
    return e.what();
  }
}

TEST(LinkDocument, InspectReadsTheLayoutAndLeavesTheValuesToTheReceiver) {
  motion::TimedTrajectory timed = timed_pass(20);
  timed.samples[4].a = Vec3(0.0, 0.0, -2.0);  // not a unit vector: a judgment, not layout
  const std::string text = motion::timed_to_json(timed);
  const DocumentSummary s = inspect_document(bytes(text), "doc");
  EXPECT_EQ(s.format, kTimedFormat);
  EXPECT_EQ(s.samples, 20u);
  EXPECT_EQ(s.joints, 0u);
  EXPECT_EQ(s.duration_s, 0.19);
  EXPECT_EQ(refusal(text), "doc: samples[4].a: expected a unit vector");
  EXPECT_EQ(refusal(motion::timed_to_json(timed_pass(20))), "");
}

TEST(LinkDocument, JointsAreReadWithoutAnArmModel) {
  arm::JointTrajectory jt;
  jt.joint_names = arm::paper_arm().joint_names();
  for (int k = 0; k < 3; ++k) {
    arm::JointSample s;
    s.t = k / 100.0;
    s.q = Eigen::VectorXd::Constant(5, -0.3 + 0.01 * k);
    s.qd = Eigen::VectorXd::Constant(5, 0.1);
    s.qdd = Eigen::VectorXd::Constant(5, -0.05);
    s.position_error = 1e-5;
    if (k == 1) s.target = arm::IkTarget{Vec3(0.7, 0.1, -1.2), Vec3(0, 0, -1), Vec3(1, 0, 0)};
    jt.samples.push_back(s);
  }
  const Iso3 X_VB = arm::mount_pose(0.3, 0.0, -0.9, 180.0, 0.0, 10.0);
  const std::string text = arm::joints_to_json(arm::paper_arm(), X_VB, jt, 1.0, 0.05);
  const ReceivedDocument doc = read_document(bytes(text), "doc");
  EXPECT_EQ(doc.format, kJointsFormat);
  EXPECT_EQ(doc.joint_names, jt.joint_names);
  ASSERT_EQ(doc.setpoints.size(), 3u);
  ASSERT_EQ(doc.joints.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(doc.setpoints[i].joint_count, 5);
    EXPECT_EQ(doc.setpoints[i].t, jt.samples[i].t);
    for (int j = 0; j < 5; ++j) {
      const auto k = static_cast<std::size_t>(j);
      EXPECT_EQ(doc.setpoints[i].q[k], jt.samples[i].q[j]);  // shortest round-trip text: exact
      EXPECT_EQ(doc.joints[i].qd[k], jt.samples[i].qd[j]);
      EXPECT_EQ(doc.joints[i].qdd[k], jt.samples[i].qdd[j]);
    }
    EXPECT_EQ(doc.setpoints[i].q[5], 0.0);
    EXPECT_EQ(doc.joints[i].position_error_m, 1e-5);
  }
  EXPECT_EQ(doc.duration_s, 0.02);
  // What it says it was solved for, and the planned pose where a sample states it.
  EXPECT_TRUE(doc.planned_for.has_arm);
  EXPECT_EQ(doc.planned_for.arm, "paper_5dof");
  EXPECT_EQ(doc.planned_for.task, "position+approach");
  ASSERT_TRUE(doc.planned_for.has_mount);
  EXPECT_EQ(doc.planned_for.mount_xyz, (std::array<double, 3>{0.3, 0.0, -0.9}));
  const arm::MountRecord written = arm::mount_record(X_VB);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(doc.planned_for.mount_rpy_deg[static_cast<std::size_t>(k)], written.rpy_deg[k]);
  EXPECT_FALSE(doc.joints[0].has_p);
  ASSERT_TRUE(doc.joints[1].has_p && doc.joints[1].has_a && doc.joints[1].has_n);
  EXPECT_EQ(doc.joints[1].p_VT, (std::array<double, 3>{0.7, 0.1, -1.2}));
  EXPECT_EQ(doc.joints[1].a_V, (std::array<double, 3>{0.0, 0.0, -1.0}));
  EXPECT_EQ(refusal(text), "");  // check_tool_motion judges TIMED documents only
  // A malformed mount is named.
  std::string bad = text;
  bad.replace(bad.find("\"xyz\": ["), 8, "\"xyz\": [\"a\", ");
  EXPECT_THROW(read_document(bytes(bad), "doc"), InputError);
}

TEST(LinkDocument, MalformedLayoutsNameTheFileThePlaceAndWhatWasFound) {
  auto layout = [](const std::string& text) {
    try {
      read_document(bytes(text), "doc");
      return std::string();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
  };
  EXPECT_EQ(layout("{}"), "doc: missing \"format\": expected \"aimpath.timed/1\" or \"aimpath.joints/1\"");
  EXPECT_EQ(layout("{\"format\": 3}"), "doc: format: expected a string, found a number");
  const std::string head = "{\"format\": \"aimpath.timed/1\", \"frame\": \"vehicle\", \"speed\": 0.05, "
                           "\"accel\": 0.1, \"rate_hz\": 100, \"samples\": ";
  EXPECT_EQ(layout(head + "[{\"p\": [0, 0, 0], \"a\": [0, 0, 1], \"n\": [1, 0, 0]}]}"),
            "doc: samples[0]: missing \"t\"");
  EXPECT_EQ(layout(head + "[{\"t\": 0, \"p\": [0, 0], \"a\": [0, 0, 1], \"n\": [1, 0, 0]}]}"),
            "doc: samples[0].p: expected 3 numbers, found an array of 2");
  EXPECT_EQ(layout(head + "[{\"t\": \"0\", \"p\": [0, 0, 0], \"a\": [0, 0, 1], \"n\": [1, 0, 0]}]}"),
            "doc: samples[0].t: expected a number, found a string");
  EXPECT_EQ(layout(head + "[{\"t\": 0, \"p\": [0, 0, 1e999], \"a\": [0, 0, 1], \"n\": [1, 0, 0]}]}"),
            "doc: samples[0].p: expected 3 finite numbers");
  EXPECT_EQ(layout(head + "[]}"), "doc: samples: no samples");
  // More joints than the setpoint stream's slots: refused before any arm is consulted.
  std::string joints = "{\"format\": \"aimpath.joints/1\", \"joints\": [";
  for (int j = 0; j < 9; ++j) joints += std::string(j ? ", " : "") + "{\"name\": \"j" + std::to_string(j) + "\"}";
  EXPECT_EQ(layout(joints + "], \"samples\": []}"), "doc: joints: 9 joints: the setpoint stream carries at most 8");
}

}  // namespace
}  // namespace aimpath::link
