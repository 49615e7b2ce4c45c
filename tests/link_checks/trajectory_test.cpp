// The receiving side's checks (link_checks::check_trajectory): TIMED.json judged exactly like the
// motion stage's parser (same values, same verdict on seeded mutations) plus the speeds;
// JOINTS.json judged by the arm stage's validation against the controller's own arm model,
// with the setpoints' tool pose from forward kinematics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "aimpath/arm/ik.hpp"
#include "aimpath/arm/joint_trajectory.hpp"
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

// n samples at rate Hz of the tool at p(t) with velocity v(t), pointing down (a = −z),
// its path parameter s = 0.04 t.
template <class Position, class Velocity>
motion::TimedTrajectory tool_down(int n, double rate, Position p, Velocity v) {
  motion::TimedTrajectory timed;
  timed.timing.rate = rate;
  for (int k = 0; k < n; ++k) {
    motion::TimedSample s;
    s.t = k / rate;
    s.s = 0.04 * s.t;
    s.p = p(s.t);
    s.v = v(s.t);
    s.speed = s.v.norm();
    s.n = s.v.normalized();
    s.a = Vec3(0.0, 0.0, -1.0);
    s.o = s.a.cross(s.n);
    timed.samples.push_back(s);
  }
  timed.length = timed.samples.back().s;
  return timed;
}

// A sinuous pass below the cruise speed 0.05 m/s, tool pointing down, at rate Hz.
motion::TimedTrajectory timed_pass(int n, double rate = 100.0) {
  return tool_down(
      n, rate, [](double t) { return Vec3(0.6 + 0.04 * t, 0.1 * std::sin(3.0 * (0.04 * t)), -1.2); },
      [](double t) { return Vec3(0.04, 0.012 * std::cos(3.0 * (0.04 * t)), 0.0); });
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
      ASSERT_TRUE(why.find("speed") != std::string::npos || why.find("cannot reach") != std::string::npos)
          << why << "\n" << text;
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

  // Velocity and acceleration are q's own, by differences: the elbow accelerating at
  // 3 rad/s² (limit 1 rad/s / 0.5 s = 2 rad/s²) while the file states q̈ = 0.
  jt = swing(30);  // t <= 0.29 s: the elbow's speed stays below 1 rad/s
  for (auto& sample : jt.samples) {
    sample.q[2] = -1.0 + 1.5 * sample.t * sample.t;
    sample.qdd.setZero();
  }
  why = refusal(joints_text(jt));
  EXPECT_NE(why.find("joint 'elbow' acceleration 3 rad/s^2 exceeds 2"), std::string::npos) << why;

  // The first sample away from the arm's current joints.
  TrajectoryChecks at_home;
  at_home.validation.q_current = Eigen::VectorXd::Zero(5);
  why = refusal(joints_text(swing(40)), at_home);
  EXPECT_NE(why.find("from the current position"), std::string::npos) << why;
}

// A JOINTS file at 10 Hz holding every joint still at -0.3 rad; stated q̇ and q̈ are 0.
arm::JointTrajectory still_at_10hz(int n) {
  arm::JointTrajectory jt = swing(n);
  for (int k = 0; k < n; ++k) {
    arm::JointSample& s = jt.samples[static_cast<std::size_t>(k)];
    s.t = 0.1 * k;
    s.q.setConstant(-0.3);
    s.qd.setZero();
    s.qdd.setZero();
  }
  return jt;
}

TEST(LinkChecks, TheMotionIsJudgedFromQNotFromWhatTheFileStates) {
  EXPECT_EQ(refusal(joints_text(still_at_10hz(20))), "");

  // The waist jumps 1 rad between samples 0.1 s apart (10 rad/s against 1 rad/s) and stays.
  arm::JointTrajectory jt = still_at_10hz(20);
  for (std::size_t k = 10; k < jt.samples.size(); ++k) jt.samples[k].q[0] += 1.0;
  std::string why = refusal(joints_text(jt));
  EXPECT_EQ(why, "doc: sample 10 (t = 1.000 s): joint 'waist' moves 1 rad from sample 9 in 0.1 s (10 rad/s, limit 1)");

  // A one-sample spike is named where it is.
  jt = still_at_10hz(20);
  jt.samples[7].q[0] -= 1.0;
  why = refusal(joints_text(jt));
  EXPECT_EQ(why, "doc: sample 7 (t = 0.700 s): joint 'waist' moves -1 rad from sample 6 in 0.1 s (10 rad/s, limit 1)");

  // What the file states about its own rates is not what judges it: a false q̇ on a
  // motion that is within the limits does not refuse it.
  jt = swing(40);
  jt.samples[9].qd[0] = 1.5;
  EXPECT_EQ(refusal(joints_text(jt)), "");
}

// The planner's own output for a reachable pass: the IK's joints with the planned tool pose.
arm::JointTrajectory solved_pass() {
  arm::JointTrajectory jt = arm::solve_joint_trajectory(arm::paper_arm(), arm::default_mount(), timed_pass(120));
  for (const arm::JointSample& s : jt.samples) EXPECT_EQ(s.status, arm::IkStatus::kSolved);
  return jt;
}

TEST(LinkChecks, TheToolPoseIsTheControllersForwardKinematicsAgainstThePlannedPose) {
  const arm::JointTrajectory solved = solved_pass();
  const std::string text = joints_text(solved);
  ASSERT_NE(text.find("\"p\":["), std::string::npos);  // the planned pose is in the file
  EXPECT_EQ(refusal(text), "");

  // q = 0 at every sample while the file claims position_error_m 0: the forward kinematics
  // of q = 0 is (1.1, 0, 0.05) in the base (UrdfTest.PaperArmIsTable1), far from the pass.
  arm::JointTrajectory zero = solved;
  for (arm::JointSample& s : zero.samples) {
    s.q.setZero();
    s.qd.setZero();
    s.qdd.setZero();
    s.position_error = 0.0;
    s.approach_error = 0.0;
  }
  const Vec3 p0 = arm::forward_kinematics(arm::paper_arm(), arm::default_mount(), zero.samples[0].q).translation();
  const double miss_mm = (p0 - solved.samples[0].target->p_VT).norm() * 1e3;
  std::string why = refusal(joints_text(zero));
  char expected[64];
  std::snprintf(expected, sizeof expected, "q puts the tool %.4g mm from the planned point", miss_mm);
  EXPECT_NE(why.find(std::string("doc: sample 0 (t = 0.000 s): ") + expected), std::string::npos) << why;

  // The approach axis alone off: the planned a turned by 1 degree at one sample.
  arm::JointTrajectory turned = solved;
  const Eigen::AngleAxisd tilt(M_PI / 180.0, Vec3::UnitX());
  turned.samples[50].target->a = tilt * turned.samples[50].target->a;
  why = refusal(joints_text(turned));
  EXPECT_NE(why.find("sample 50 (t = 0.500 s): q points the tool 1 deg away from the planned approach"),
            std::string::npos)
      << why;
}

TEST(LinkChecks, JointsSolvedForAnotherMountOrArmAreRefusedNamingBoth) {
  const arm::JointTrajectory jt = still_at_10hz(5);
  const Iso3 lower = arm::mount_pose(0.3, 0.0, -0.9, 180.0, 0.0, 0.0);
  std::string why = refusal(arm::joints_to_json(arm::paper_arm(), lower, jt, 1.0, 0.05));
  EXPECT_EQ(why, "doc: mount: solved for the mount xyz (0.3, 0, -0.9) m, rpy (180, 0, 0) deg, this controller's "
                 "arm is mounted at xyz (0.3, 0, -0.8) m, rpy (180, 0, 0) deg (100 mm and 0 deg apart)");
  // The controller mounted there accepts it, and refuses the default mount's file.
  TrajectoryChecks there;
  there.X_VB = lower;
  EXPECT_EQ(refusal(arm::joints_to_json(arm::paper_arm(), lower, jt, 1.0, 0.05), there), "");
  EXPECT_NE(refusal(joints_text(jt), there).find("doc: mount: solved for the mount xyz (0.3, 0, -0.8) m"),
            std::string::npos);
  // A turn alone: yaw 2 degrees.
  why = refusal(arm::joints_to_json(arm::paper_arm(), arm::mount_pose(0.3, 0.0, -0.8, 180.0, 0.0, 2.0), jt, 1.0, 0.05));
  EXPECT_NE(why.find("(0 mm and 2 deg apart)"), std::string::npos) << why;
  // Within the tolerance: the same mount written through its roll-pitch-yaw.
  EXPECT_EQ(refusal(arm::joints_to_json(arm::paper_arm(), arm::mount_pose(0.3, 0.0, -0.8, -180.0, 0.0, 0.0), jt,
                                        1.0, 0.05)),
            "");

  // Another arm of the same joints.
  std::string urdf(arm::paper_arm_urdf());
  const std::string robot_name = "name=\"paper_5dof\"";
  const std::size_t name_at = urdf.find(robot_name);
  ASSERT_NE(name_at, std::string::npos);
  urdf.replace(name_at, robot_name.size(), "name=\"other_5dof\"");
  const arm::ArmModel other = arm::parse_urdf(urdf, "other.urdf");
  why = refusal(joints_text(jt, other));
  EXPECT_EQ(why, "doc: arm: solved for the arm 'other_5dof', this controller's arm is 'paper_5dof'");

  // A document that does not say what it was solved for.
  std::string text = joints_text(jt);
  const std::string arm_member = "\"arm\": \"paper_5dof\",";
  const std::size_t arm_at = text.find(arm_member);
  ASSERT_NE(arm_at, std::string::npos) << text.substr(0, 200);
  EXPECT_NE(refusal(std::string(text).erase(arm_at, arm_member.size())).find("doc: arm: missing"), std::string::npos);
  const std::size_t mount_at = text.find("\"mount\": ");
  const std::size_t mount_end = text.find('}', mount_at) + 2;
  EXPECT_NE(refusal(std::string(text).erase(mount_at, mount_end - mount_at)).find("doc: mount: missing"),
            std::string::npos);
}

TEST(LinkChecks, TimedPointsTheArmCannotReachAreRefused) {
  EXPECT_EQ(refusal(motion::timed_to_json(timed_pass(50))), "");
  motion::TimedTrajectory far = timed_pass(50);
  for (auto& s : far.samples) s.p.x() += 2.0;  // 2 m further out than a 1.1 m arm reaches
  const std::string why = refusal(motion::timed_to_json(far));
  EXPECT_NE(why.find("doc: samples[0]: the controller's arm 'paper_5dof' cannot reach p = (2.6, 0, -1.2) m"),
            std::string::npos)
      << why;
  TrajectoryChecks unchecked;
  unchecked.timed_reach = false;
  EXPECT_EQ(refusal(motion::timed_to_json(far), unchecked), "");
}

// The bench's figure-of-eight (bench/link): 10,000 samples at 100 Hz, tool pointing
// down, below the cruise speed, inside the paper's arm's reach at its default mount.
motion::TimedTrajectory figure_of_eight(int n, double x0 = 0.7, double z = -1.2) {
  const double w = 0.2;
  return tool_down(
      n, 100.0, [=](double t) { return Vec3(x0 + 0.1 * std::sin(w * t), 0.1 * std::sin(2.0 * w * t), z); },
      [=](double t) { return Vec3(0.1 * w * std::cos(w * t), 0.2 * w * std::cos(2.0 * w * t), 0.0); });
}

TrajectoryChecks planner_only() {
  TrajectoryChecks c;
  c.timed_reach_fast = false;
  return c;
}

TEST(LinkChecks, FastReachGivesThePlannersVerdictOnTheWholeBenchDocument) {
  const std::string text = motion::timed_to_json(figure_of_eight(10000));
  EXPECT_EQ(refusal(text, planner_only()), "");
  EXPECT_EQ(refusal(text), "");
  EXPECT_TRUE(check_trajectory(bytes(text), "doc").reached_by_newton_steps);  // not by the planner
  TrajectoryChecks one_thread;
  one_thread.threads = 1;
  EXPECT_TRUE(check_trajectory(bytes(text), "doc", one_thread).reached_by_newton_steps);
  EXPECT_FALSE(check_trajectory(bytes(text), "doc", planner_only()).reached_by_newton_steps);
}

TEST(LinkChecks, FastReachRefusesOneUnreachablePointNamingItAsThePlannerDoes) {
  // One sample of 10,000 placed 2 m further out than the arm reaches, the trajectory
  // pausing 100 s before and after it (so that no speed check sees it: 2 m in 100 s is
  // 0.02 m/s); every other point is the accepted figure-of-eight's.
  for (const std::size_t k : {std::size_t{0}, std::size_t{3217}, std::size_t{9999}}) {
    motion::TimedTrajectory timed = figure_of_eight(10000);
    timed.samples[k].p.x() += 2.0;
    for (std::size_t i = k; i < timed.samples.size(); ++i) timed.samples[i].t += i == k ? 100.0 : 200.0;
    const std::string text = motion::timed_to_json(timed);
    const std::string planner = refusal(text, planner_only());
    const std::string fast = refusal(text);
    EXPECT_NE(planner.find("doc: samples[" + std::to_string(k) + "]: the controller's arm 'paper_5dof' cannot reach"),
              std::string::npos)
        << "[" << planner << "]";
    EXPECT_EQ(fast, planner);
  }
}

TEST(LinkChecks, FastReachGivesThePlannersVerdictOnSeededPasses) {
  // Brute force against the fast path: passes across the workspace's edge (out of reach at
  // one end, in reach at the other), tilted approach axes, from the arm's current joints or
  // free to choose the branch; the fast check's verdict and message are the planner's.
  std::mt19937 rng(2718);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int accepted = 0, refused = 0, fast_accepted = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 200 + static_cast<int>(rng() % 1800);
    motion::TimedTrajectory timed = figure_of_eight(n, 0.3 + 1.0 * u(rng), -0.6 - 0.9 * u(rng));
    const Vec3 a = Vec3(0.6 * (u(rng) - 0.5), 0.6 * (u(rng) - 0.5), -1.0).normalized();
    for (motion::TimedSample& s : timed.samples) {
      s.a = a;
      s.n = (s.n - s.n.dot(a) * a).normalized();
      s.o = s.a.cross(s.n);
    }
    TrajectoryChecks fast;
    if (trial % 3 == 0) {
      // The arm's joints now: the planner's solve of the first point from home.
      const auto& s0 = timed.samples.front();
      fast.validation.q_current =
          arm::solve_ik_global(arm::paper_arm(), fast.X_VB, arm::IkTarget{s0.p, s0.a, s0.n},
                               arm::home(arm::paper_arm()))
              .q;
    }
    TrajectoryChecks planner = fast;
    planner.timed_reach_fast = false;
    const std::string text = motion::timed_to_json(timed);
    const std::string expected = refusal(text, planner);
    EXPECT_EQ(refusal(text, fast), expected) << "trial " << trial;
    if (expected.empty()) {
      ++accepted;
      fast_accepted += check_trajectory(bytes(text), "doc", fast).reached_by_newton_steps ? 1 : 0;
    } else {
      ++refused;
    }
  }
  EXPECT_GT(accepted, 5);
  EXPECT_GT(refused, 5);
  EXPECT_EQ(fast_accepted, accepted);  // the fast path judged every accepted pass itself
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
  EXPECT_NE(refusal(text, checks).find("joint 'waist' moves 0.001 rad from sample 0 in 0.01 s (0.1 rad/s, limit 0.05)"),
            std::string::npos)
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

// The longest a double is written ("-2.2250738585072014e-308", 24 characters).
constexpr double kLongest = -2.2250738585072014e-308;

// link::max_document_bytes bounds what the writers make for the arm: every number at its
// longest, names of kMaxDocumentNameBytes, each sample in a phase of its own (the most
// "phases" entries); and it is no more than twice that, so the bound is not slack.
TEST(LinkChecks, TheDocumentBoundHoldsTheWritersLargestDocuments) {
  arm::ArmModel model = arm::paper_arm();
  model.name = std::string(link::kMaxDocumentNameBytes, 'a');
  for (std::size_t i = 0; i < model.joints.size(); ++i) {
    arm::ArmJoint& j = model.joints[i];
    j.name = std::string(link::kMaxDocumentNameBytes - 1, 'j') + char('0' + i);
    j.lower = j.upper = j.velocity = j.acceleration = j.effort = kLongest;
  }
  const std::size_t n = 40;
  const motion::Phase phases[] = {motion::Phase::kApproach, motion::Phase::kRetreat};
  arm::JointTrajectory jt;
  jt.joint_names = model.joint_names();
  motion::TimedTrajectory timed;
  for (std::size_t k = 0; k < n; ++k) {
    arm::JointSample s;
    s.t = kLongest;
    s.q = s.qd = s.qdd = Eigen::VectorXd::Constant(5, kLongest);
    s.position_error = s.approach_error = s.roll_residual = kLongest;
    s.target = arm::IkTarget{Vec3::Constant(kLongest), Vec3::Constant(kLongest), Vec3::Constant(kLongest)};
    s.phase = phases[k % 2];
    jt.samples.push_back(s);
    motion::TimedSample ts;
    ts.t = ts.s = ts.speed = kLongest;
    ts.p = ts.v = ts.a = ts.n = ts.o = Vec3::Constant(kLongest);
    ts.phase = phases[k % 2];
    timed.samples.push_back(ts);
  }
  timed.timing.speed = timed.timing.accel = timed.timing.rate = timed.timing.jerk = kLongest;
  timed.tolerance = timed.length = timed.max_deviation = timed.max_approach_deviation = kLongest;
  const std::string joints = arm::joints_to_json(model, arm::mount_pose(kLongest, kLongest, kLongest, kLongest, kLongest, kLongest), jt,
                                                 kLongest, kLongest);
  const std::string timed_text = motion::timed_to_json(timed);
  const std::size_t bound = link::max_document_bytes(5, n);
  EXPECT_LE(joints.size(), bound);
  EXPECT_LE(timed_text.size(), bound);
  EXPECT_GE(2 * std::max(joints.size(), timed_text.size()), bound);
  // A TIMED.json carries no joints: the bound for 0 joints holds it too.
  EXPECT_LE(timed_text.size(), link::max_document_bytes(0, n));
}

}  // namespace
}  // namespace aimpath::link_checks
