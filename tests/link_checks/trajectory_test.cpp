// The receiving side's checks (link_checks::check_trajectory): TIMED.json judged exactly like the
// motion stage's parser (same values, same verdict on seeded mutations) plus the speeds;
// JOINTS.json judged by the arm stage's validation against the controller's own arm model,
// with the setpoints' tool pose from forward kinematics.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "aimpath/arm/joints_io.hpp"
#include "aimpath/arm/kinematics.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/link/document.hpp"
#include "aimpath/link_checks/trajectory.hpp"
#include "aimpath/motion/timed_io.hpp"

namespace aimpath::link_checks {
namespace {

using link::kJointsFormat;
using link::kTimedFormat;
using link::Setpoint;

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// A sinuous pass below the cruise speed 0.05 m/s, tool pointing down, at rate Hz.
motion::TimedTrajectory timed_pass(int n, double rate = 100.0) {
  motion::TimedTrajectory timed;
  timed.timing.rate = rate;
  for (int k = 0; k < n; ++k) {
    motion::TimedSample s;
    s.t = k / rate;
    s.s = 0.04 * s.t;
    s.p = Vec3(0.6 + s.s, 0.1 * std::sin(3.0 * s.s), -1.2);
    s.v = Vec3(0.04, 0.012 * std::cos(3.0 * s.s), 0.0);
    s.speed = s.v.norm();
    s.n = s.v.normalized();
    s.a = Vec3(0.0, 0.0, -1.0);
    s.o = s.a.cross(s.n);
    timed.samples.push_back(s);
  }
  timed.length = timed.samples.back().s;
  return timed;
}

// A slow swing of every joint of the paper's arm inside its limits (velocity <= 0.1 rad/s,
// acceleration <= 0.05 rad/s², positions in [-0.5, -0.1]), 100 Hz.
arm::JointTrajectory swing(int n) {
  arm::JointTrajectory jt;
  jt.joint_names = arm::paper_arm().joint_names();
  for (int k = 0; k < n; ++k) {
    arm::JointSample s;
    s.t = k / 100.0;
    s.q = Eigen::VectorXd::Constant(5, -0.3 + 0.2 * std::sin(0.5 * s.t));
    s.qd = Eigen::VectorXd::Constant(5, 0.1 * std::cos(0.5 * s.t));
    s.qdd = Eigen::VectorXd::Constant(5, -0.05 * std::sin(0.5 * s.t));
    jt.samples.push_back(s);
  }
  return jt;
}

std::string joints_text(const arm::JointTrajectory& jt, const arm::ArmModel& model = arm::paper_arm()) {
  return arm::joints_to_json(model, arm::default_mount(), jt, 1.0, 0.05);
}

// The message of the InputError check_trajectory throws ("" if it accepts).
std::string refusal(const std::string& text, const TrajectoryChecks& checks = {}) {
  try {
    check_trajectory(bytes(text), "doc", checks);
    return "";
  } catch (const InputError& e) {
    return e.what();
  }
}

TEST(LinkChecks, TimedValuesAreBitIdenticalToTheMotionParser) {
  const std::string text = motion::timed_to_json(timed_pass(300));
  const motion::TimedTrajectory expected = motion::parse_timed_json(text, "doc");
  const ReceivedTrajectory got = check_trajectory(bytes(text), "doc");
  EXPECT_EQ(got.format, kTimedFormat);
  ASSERT_EQ(got.setpoints.size(), expected.samples.size());
  for (std::size_t i = 0; i < got.setpoints.size(); ++i) {
    const Setpoint& s = got.setpoints[i];
    const motion::TimedSample& e = expected.samples[i];
    EXPECT_EQ(s.index, i);
    EXPECT_EQ(s.joint_count, 0);
    EXPECT_EQ(s.t, e.t);  // exact: both parse the same shortest round-trip text
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(s.p_VT[k], e.p[k]);
      EXPECT_EQ(s.a_V[k], e.a[k]);
      EXPECT_EQ(s.n_V[k], e.n[k]);
    }
  }
  EXPECT_EQ(got.duration_s, expected.duration());
}

TEST(LinkChecks, SeededMutationsGetTheMotionParsersVerdict) {
  // Printable ASCII edits (the DOM parser also rejects invalid UTF-8, which is not the
  // point here): the scanner accepts exactly what the motion parser accepts, except what
  // the speed checks refuse on top.
  const std::string seed = motion::timed_to_json(timed_pass(12));
  const std::string alphabet = "0123456789.-+eE,:[]{}\" tfnalsu\\/x";
  std::mt19937 rng(5150);
  int both_accept = 0, both_refuse = 0, speed_only = 0;
  for (int i = 0; i < 3000; ++i) {
    std::string text = seed;
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % (text.size() + 1);
      const char c = alphabet[rng() % alphabet.size()];
      switch (rng() % 4) {
        case 0: if (at < text.size()) text[at] = c; break;
        case 1: text.insert(at, 1, c); break;
        case 2: if (at < text.size()) text.erase(at, 1 + rng() % 4); break;
        case 3: text.resize(at); break;
      }
    }
    bool motion_accepts = true;
    try {
      motion::parse_timed_json(text, "doc");
    } catch (const InputError&) {
      motion_accepts = false;
    }
    const std::string why = refusal(text);
    if (motion_accepts && why.empty()) {
      ++both_accept;
    } else if (!motion_accepts && !why.empty()) {
      ++both_refuse;
    } else {
      ASSERT_TRUE(motion_accepts) << "accepted what the motion parser refuses:\n" << text;
      ASSERT_NE(why.find("speed"), std::string::npos) << why << "\n" << text;
      ++speed_only;
    }
  }
  EXPECT_GT(both_accept, 50);  // the mutations hit values too, not only the syntax
  EXPECT_GT(both_refuse, 1000);
  (void)speed_only;
}

TEST(LinkChecks, TimedSpeedsAboveTheCruiseSpeedAreRefused) {
  motion::TimedTrajectory timed = timed_pass(50);
  timed.samples[20].speed = 0.06;  // the written speed: 20 % over the cruise 0.05 m/s
  std::string why = refusal(motion::timed_to_json(timed));
  EXPECT_NE(why.find("samples[20].speed: 0.06 m/s exceeds the trajectory's speed 0.05"), std::string::npos) << why;

  timed = timed_pass(50);
  timed.samples[30].p.x() += 0.01;  // a 1 cm jump in 10 ms: 1 m/s between samples 29 and 30
  why = refusal(motion::timed_to_json(timed));
  EXPECT_NE(why.find("samples[30].p: the tool moves at"), std::string::npos) << why;

  timed = timed_pass(50);
  timed.samples[10].t = timed.samples[9].t;
  why = refusal(motion::timed_to_json(timed));
  EXPECT_NE(why.find("samples[10].t: time not strictly increasing"), std::string::npos) << why;
}

TEST(LinkChecks, JointsWithinTheLimitsGiveTheirJointsAndTheForwardKinematics) {
  const arm::JointTrajectory jt = swing(120);
  const ReceivedTrajectory got = check_trajectory(bytes(joints_text(jt)), "doc");
  EXPECT_EQ(got.format, kJointsFormat);
  EXPECT_EQ(got.joint_names, arm::paper_arm().joint_names());
  ASSERT_EQ(got.setpoints.size(), jt.samples.size());
  constexpr double kExact = 0.0;  // q goes through a shortest round-trip decimal: exact
  for (std::size_t i = 0; i < jt.samples.size(); i += 17) {
    const Setpoint& s = got.setpoints[i];
    EXPECT_EQ(s.joint_count, 5);
    EXPECT_EQ(s.t, jt.samples[i].t);
    for (int j = 0; j < 5; ++j) EXPECT_NEAR(s.q[static_cast<std::size_t>(j)], jt.samples[i].q[j], kExact);
    const Iso3 X_VT = arm::forward_kinematics(arm::paper_arm(), arm::default_mount(), jt.samples[i].q);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(s.p_VT[static_cast<std::size_t>(k)], X_VT.translation()[k]);
      EXPECT_EQ(s.a_V[static_cast<std::size_t>(k)], X_VT.linear()(k, 2));
      EXPECT_EQ(s.n_V[static_cast<std::size_t>(k)], X_VT.linear()(k, 0));
    }
  }
}

TEST(LinkChecks, JointsOutsideTheArmsLimitsAreRefusedWithTheReason) {
  arm::JointTrajectory jt = swing(40);
  jt.samples[7].q[1] = 0.6;  // shoulder: upper limit 0.5236 rad
  std::string why = refusal(joints_text(jt));
  EXPECT_NE(why.find("sample 7 (t = 0.070 s): joint 'shoulder' position 0.6 rad outside"), std::string::npos) << why;

  jt = swing(40);
  jt.samples[9].qd[0] = 1.5;  // waist: 1 rad/s
  why = refusal(joints_text(jt));
  EXPECT_NE(why.find("sample 9 (t = 0.090 s): joint 'waist' velocity 1.5 rad/s exceeds 1"), std::string::npos) << why;

  jt = swing(40);
  jt.samples[3].qdd[2] = -2.5;  // elbow: 1 rad/s / 0.5 s = 2 rad/s²
  why = refusal(joints_text(jt));
  EXPECT_NE(why.find("joint 'elbow' acceleration 2.5"), std::string::npos) << why;

  jt = swing(40);
  jt.samples[5].position_error = 0.02;  // the planner's IK missed by 2 cm
  why = refusal(joints_text(jt));
  EXPECT_NE(why.find("sample 5 (t = 0.050 s): tool pose not reachable"), std::string::npos) << why;

  // The first sample away from the arm's current joints.
  TrajectoryChecks at_home;
  at_home.validation.q_current = Eigen::VectorXd::Zero(5);
  why = refusal(joints_text(swing(40)), at_home);
  EXPECT_NE(why.find("from the current position"), std::string::npos) << why;
}

TEST(LinkChecks, TheControllersOwnArmJudgesNotTheLimitsInTheDocument) {
  // The same document, a controller whose waist is limited to 0.05 rad/s.
  std::string urdf(arm::paper_arm_urdf());
  const std::string waist = "lower=\"-2.967\" upper=\"2.967\" velocity=\"1.0\"";
  ASSERT_NE(urdf.find(waist), std::string::npos);
  urdf.replace(urdf.find(waist), waist.size(), "lower=\"-2.967\" upper=\"2.967\" velocity=\"0.05\"");
  const arm::ArmModel slow = arm::parse_urdf(urdf, "slow.urdf");
  TrajectoryChecks checks;
  checks.arm = &slow;
  const std::string text = joints_text(swing(40));
  EXPECT_EQ(refusal(text), "");
  EXPECT_NE(refusal(text, checks).find("joint 'waist' velocity 0.1 rad/s exceeds 0.05"), std::string::npos)
      << refusal(text, checks);

  // Another arm's joints.
  std::string renamed(arm::paper_arm_urdf());
  for (std::size_t at = renamed.find("\"elbow\""); at != std::string::npos; at = renamed.find("\"elbow\""))
    renamed.replace(at, 7, "\"knee\"");
  const arm::ArmModel other = arm::parse_urdf(renamed, "other.urdf");
  const std::string why = refusal(joints_text(swing(10), other));
  EXPECT_NE(why.find("doc: joints: the document's joints [waist, shoulder, knee, wrist_roll, wrist_pitch] are not "
                     "the controller's arm"),
            std::string::npos)
      << why;
}

TEST(LinkChecks, ArbitraryByteMutationsAreAcceptedOrRefusedNeverWorse) {
  // Any byte (also invalid UTF-8, NUL), on both kinds: the verdict is a value or an
  // InputError, never a crash, another exception or a read out of bounds (ASan).
  const std::string seeds[] = {motion::timed_to_json(timed_pass(6)), joints_text(swing(6))};
  std::mt19937 rng(8080);
  int refused = 0;
  for (int i = 0; i < 4000; ++i) {
    std::string text = seeds[i % 2];
    for (int e = 1 + static_cast<int>(rng() % 4); e > 0; --e) {
      const std::size_t at = rng() % (text.size() + 1);
      switch (rng() % 3) {
        case 0: if (at < text.size()) text[at] = static_cast<char>(rng()); break;
        case 1: text.insert(at, 1, static_cast<char>(rng())); break;
        case 2: text.resize(at); break;
      }
    }
    try {
      const ReceivedTrajectory r = check_trajectory(bytes(text), "doc");
      ASSERT_FALSE(r.setpoints.empty());
      ASSERT_EQ(r.duration_s, r.setpoints.back().t);
    } catch (const InputError&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 2000);
}

TEST(LinkChecks, MalformedDocumentsNameTheFileAndThePlace) {
  EXPECT_NE(refusal("").find("doc: "), std::string::npos);
  EXPECT_NE(refusal("[1, 2]").find("doc: expected a JSON object"), std::string::npos);
  EXPECT_NE(refusal("{\"format\": \"aimpath.timed/1\"").find("doc: byte"), std::string::npos);
  EXPECT_NE(refusal("{\"format\": \"x\"}").find("doc: format: expected \"aimpath.timed/1\" or"), std::string::npos);
  EXPECT_NE(refusal("{\"format\": \"aimpath.joints/1\", \"joints\": [{\"name\": 3}]}").find("joints[0].name"),
            std::string::npos);
  // Nesting is bounded (no unbounded recursion on hostile input).
  const std::string deep = "{\"format\": \"aimpath.timed/1\", \"x\": " + std::string(10000, '[') + "}";
  EXPECT_NE(refusal(deep).find("nesting deeper than"), std::string::npos);
  // A repeated "samples" (the last one counts, as in a DOM parser) is still validated.
  std::string twice = motion::timed_to_json(timed_pass(3));
  twice.replace(twice.find("\"samples\""), 0, "\"samples\": [1, 2 3], ");
  EXPECT_NE(refusal(twice).find("doc: byte"), std::string::npos) << refusal(twice);
  EXPECT_THROW(motion::parse_timed_json(twice, "doc"), InputError);
  // Escapes decode: the format tag spelt with \u escapes is the same tag.
  std::string text = motion::timed_to_json(timed_pass(3));
  text.replace(text.find("\"aimpath.timed/1\""), 17, "\"aimpath\\u002etimed\\/1\"");
  EXPECT_EQ(refusal(text), "");
}

}  // namespace
}  // namespace aimpath::link_checks
