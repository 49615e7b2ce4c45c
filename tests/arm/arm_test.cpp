// The arm against analytic kinematics and brute force: FK of known poses, the Jacobian
// against finite differences, IK round trips on random reachable poses (seeded), closed-
// loop convergence, validation failures one by one, the URDF loader on malformed files.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/ik.hpp"
#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/arm/joints_io.hpp"
#include "aimpath/arm/kinematics.hpp"
#include "aimpath/arm/motion_plan.hpp"
#include "aimpath/arm/reach.hpp"
#include "aimpath/arm/validation.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timing.hpp"

namespace aimpath::arm {
namespace {

// Rounding in a chain of five rotations of unit-size values.
constexpr double kExact = 1e-12;

const ArmModel& arm() { return paper_arm(); }

Eigen::VectorXd random_q(const ArmModel& m, std::mt19937& rng, double margin = 0.1) {
  Eigen::VectorXd q(m.dof());
  for (std::size_t i = 0; i < m.dof(); ++i) {
    std::uniform_real_distribution<double> d(m.joints[i].lower + margin, m.joints[i].upper - margin);
    q[i] = d(rng);
  }
  return q;
}

std::string message_of(const std::string& xml, const UrdfOptions& o = {}) {
  try {
    parse_urdf(xml, "bad.urdf", o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(UrdfTest, PaperArmIsTable1) {
  const ArmModel& m = arm();
  ASSERT_EQ(m.dof(), 5u);
  EXPECT_EQ(m.joint_names(), (std::vector<std::string>{"waist", "shoulder", "elbow", "wrist_roll", "wrist_pitch"}));
  EXPECT_EQ(m.base_link, "base_link");
  EXPECT_EQ(m.tool_link, "tool0");
  // Link lengths 0.05, 0.5, 0.5, 0.1 m: at q = 0 the tool is at (1.1, 0, 0.05) in B.
  const Iso3 X = forward_kinematics(m, Iso3::Identity(), Eigen::VectorXd::Zero(5));
  EXPECT_LT((X.translation() - Vec3(1.1, 0, 0.05)).norm(), kExact);
  EXPECT_LT((X.linear().col(2) - Vec3(1, 0, 0)).norm(), 1e-9);  // a along the arm
  for (const ArmJoint& j : m.joints) {
    EXPECT_GT(j.velocity, 0);
    EXPECT_NEAR(j.acceleration, j.velocity / 0.5, kExact);
    EXPECT_LT(j.lower, j.upper);
  }
  // The data file is the built-in model.
  std::ifstream in(std::string(AIMPATH_DATA_DIR) + "/arms/paper_5dof.urdf");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), std::string(paper_arm_urdf()));
  const ArmModel loaded = load_urdf(std::string(AIMPATH_DATA_DIR) + "/arms/paper_5dof.urdf");
  EXPECT_EQ(loaded.joint_names(), m.joint_names());
}

TEST(UrdfTest, MalformedFilesAreInputErrors) {
  EXPECT_NE(message_of("").find("bad.urdf"), std::string::npos);
  EXPECT_NE(message_of("<robot name='x'><link name='a'/>").find("bad.urdf"), std::string::npos);
  EXPECT_NE(message_of("<notarobot/>").find("bad.urdf"), std::string::npos);
  EXPECT_NE(message_of("<robot name='x'><link name='a'/></robot>").find("no movable joint"), std::string::npos);
  const std::string two = R"(<robot name="x"><link name="a"/><link name="b"/><link name="c"/>
    <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
    <joint name="j2" type="revolute"><parent link="a"/><child link="c"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>)";
  EXPECT_NE(message_of(two).find("not a serial chain"), std::string::npos);
  UrdfOptions tip;
  tip.tool_link = "c";
  EXPECT_EQ(message_of(two, tip), "no error");
  tip.tool_link = "zz";
  EXPECT_NE(message_of(two, tip).find("'zz' not found"), std::string::npos);
  auto one = [](const std::string& joint) {
    return "<robot name='x'><link name='a'/><link name='b'/>" + joint + "</robot>";
  };
  EXPECT_NE(message_of(one(R"(<joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>)"))
                .find("joint 'j': type not supported"),
            std::string::npos);
  EXPECT_NE(message_of(one(R"(<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>)"))
                .find("joint 'j': no <limit>"),
            std::string::npos);
  EXPECT_NE(message_of(one(R"(<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit velocity="0" effort="1"/></joint>)"))
                .find("velocity"),
            std::string::npos);
  EXPECT_NE(message_of(one(R"(<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="1" upper="-1" velocity="1" effort="1"/></joint>)"))
                .find("lower <= upper"),
            std::string::npos);
  EXPECT_NE(message_of(one(R"(<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="abc" effort="1"/></joint>)")),
            "no error");
  EXPECT_THROW(load_urdf("/nonexistent/arm.urdf"), IoError);
}

TEST(UrdfTest, DisableCollisionsDeclaresAllowedPairsAndBadOnesNameTheLine) {
  const auto robot = [](const std::string& extra) {
    return std::string(R"(<robot name="x"><link name="a"/><link name="b"/><link name="c"/>
    <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
    <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
)") + extra + "</robot>";
  };
  const ArmModel m = parse_urdf(robot(R"(<disable_collisions link1="a" link2="c" reason="Never"/>
      <disable_collisions link1="c" link2="b"/>)"),
                                "x.urdf");
  ASSERT_EQ(m.allowed_collisions.size(), 2u);
  EXPECT_EQ(m.allowed_collisions[0].link1, "a");
  EXPECT_EQ(m.allowed_collisions[0].link2, "c");
  EXPECT_EQ(m.allowed_collisions[0].reason, "Never");
  EXPECT_EQ(m.allowed_collisions[1].reason, "");
  EXPECT_TRUE(m.collision_allowed("c", "a"));
  EXPECT_TRUE(m.collision_allowed("b", "c"));
  EXPECT_FALSE(m.collision_allowed("a", "b"));
  EXPECT_TRUE(paper_arm().allowed_collisions.empty());
  EXPECT_EQ(message_of(robot(R"(<disable_collisions link1="a"/>)")),
            "bad.urdf: line 6: <disable_collisions>: no link2 attribute");
  EXPECT_EQ(message_of(robot(R"(<disable_collisions link1="a" link2="cc"/>)")),
            "bad.urdf: line 6: <disable_collisions>: link2 'cc' is not a link of the robot");
  EXPECT_EQ(message_of(robot(R"(<disable_collisions link1="b" link2="b"/>)")),
            "bad.urdf: line 6: <disable_collisions>: link1 and link2 are the same link 'b'");
}

TEST(KinematicsTest, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(3);
  const Iso3 X_VB = default_mount();
  const double h = 1e-6;  // central differences: truncation ~h², rounding ~1e-16/h
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = random_q(arm(), rng);
    Jacobian J;
    const Iso3 X = forward_kinematics(arm(), X_VB, q, J);
    EXPECT_LT((X.matrix() - forward_kinematics(arm(), X_VB, q).matrix()).norm(), kExact);
    for (int i = 0; i < 5; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const Iso3 Xp = forward_kinematics(arm(), X_VB, qp), Xm = forward_kinematics(arm(), X_VB, qm);
      const Vec3 v = (Xp.translation() - Xm.translation()) / (2 * h);
      const Eigen::AngleAxisd dR(Xp.linear() * Xm.linear().transpose());
      const Vec3 w = dR.axis() * dR.angle() / (2 * h);
      EXPECT_LT((v - J.col(i).head<3>()).norm(), 1e-7) << trial << " " << i;
      EXPECT_LT((w - J.col(i).tail<3>()).norm(), 1e-7) << trial << " " << i;
    }
  }
}

TEST(IkTest, RoundTripsOnRandomReachablePoses) {
  std::mt19937 rng(42);
  const Iso3 X_VB = default_mount();
  int solved = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q_true = random_q(arm(), rng, 0.2);
    const Iso3 X = forward_kinematics(arm(), X_VB, q_true);
    const IkTarget target{X.translation(), X.linear().col(2), X.linear().col(0)};
    // Global: from home, any branch; checked by FK.
    const IkSolution g = solve_ik_global(arm(), X_VB, target, home(arm()));
    if (g.status == IkStatus::kSolved) ++solved;
    const Iso3 Xg = forward_kinematics(arm(), X_VB, g.q);
    EXPECT_NEAR((Xg.translation() - target.p_VT).norm(), g.position_error, 1e-12);
    // Local from a nearby seed: the same branch, the same joints.
    Eigen::VectorXd seed = q_true;
    for (int i = 0; i < 5; ++i) seed[i] += 0.03 * ((i % 2) ? 1 : -1);
    const IkSolution l = solve_ik(arm(), X_VB, target, seed);
    ASSERT_EQ(l.status, IkStatus::kSolved) << trial;
    EXPECT_LT(l.position_error, 1e-9);
    EXPECT_LT(l.approach_error, 1e-9);
    EXPECT_LT((l.q - q_true).norm(), 1e-6) << trial;
    EXPECT_LT(l.roll_residual, 1e-6);  // the target's n is the one FK gave
  }
  // Seeds cover the joint ranges: every reachable pose is found from home.
  EXPECT_EQ(solved, 50);
}

TEST(IkTest, SixDofArmSolvesTheFullFrame) {
  // The paper's arm plus a tool-roll joint about the approach axis.
  std::string xml(paper_arm_urdf());
  const std::string tool = R"(<joint name="tool" type="fixed">)";
  xml.replace(xml.find(tool), tool.size(),
              R"(<joint name="tool_roll" type="revolute"><parent link="link4"/><child link="roll_link"/>
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 1"/>
      <limit lower="-3.1" upper="3.1" velocity="2" effort="5"/></joint>
    <link name="roll_link"/>
  <joint name="tool" type="fixed">)");
  xml.replace(xml.find(R"(<parent link="link4"/><child link="tool0"/>)"), 43, R"(<parent link="roll_link"/><child link="tool0"/>)");
  const std::string origin = R"(<origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>)";
  xml.replace(xml.rfind(origin), origin.size(), R"(<origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>)");
  const ArmModel six = parse_urdf(xml, "six.urdf");
  ASSERT_EQ(six.dof(), 6u);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q_true = random_q(six, rng, 0.2);
    const Iso3 X = forward_kinematics(six, Iso3::Identity(), q_true);
    const IkTarget target{X.translation(), X.linear().col(2), X.linear().col(0)};
    const IkSolution s = solve_ik_global(six, Iso3::Identity(), target, home(six));
    ASSERT_EQ(s.status, IkStatus::kSolved) << trial;
    EXPECT_LT(s.roll_residual, 1e-3);
    const Iso3 Xs = forward_kinematics(six, Iso3::Identity(), s.q);
    EXPECT_LT((Xs.linear() - X.linear()).norm(), 2e-3);
  }
}

TEST(IkTest, ClosedLoopConvergesFromFarAway) {
  // One damped step at a time (what a controller would run): the error falls every step
  // and reaches 1e-9 m well within the step budget.
  const Iso3 X_VB = default_mount();
  const Eigen::VectorXd q_true = (Eigen::VectorXd(5) << 0.4, -0.9, 1.2, 0.3, 0.8).finished();
  const Iso3 X = forward_kinematics(arm(), X_VB, q_true);
  const IkTarget target{X.translation(), X.linear().col(2), X.linear().col(0)};
  IkOptions one;
  one.max_iterations = 1;
  Eigen::VectorXd q = home(arm());
  double prev = 1e9;
  int steps = 0;
  for (; steps < 200; ++steps) {
    const IkSolution s = solve_ik(arm(), X_VB, target, q, one);
    const double e = s.position_error + s.approach_error;
    EXPECT_LE(e, prev + 1e-15) << steps;
    prev = e;
    q = s.q;
    if (s.position_error < 1e-9 && s.approach_error < 1e-9) break;
  }
  EXPECT_LT(steps, 200);
}

TEST(IkTest, SingularAndUnreachableTargetsStayFiniteAndReportTheMiss) {
  const Iso3 X_VB = Iso3::Identity();
  // Fully stretched (shoulder and elbow singular): exactly at the workspace boundary.
  const IkTarget stretched{Vec3(1.1, 0, 0.05), Vec3(1, 0, 0), Vec3(0, 0, -1)};
  const IkSolution s = solve_ik(arm(), X_VB, stretched, (Eigen::VectorXd(5) << 0.1, -0.3, 0.5, 0.1, 0.3).finished());
  EXPECT_TRUE(s.q.allFinite());
  EXPECT_LT(s.position_error, 1e-4);
  // 2 m out along x with the tool pointing out: the best is the stretched arm, 0.9 m short.
  const IkTarget far{Vec3(2.0, 0, 0.05), Vec3(1, 0, 0), Vec3(0, 0, -1)};
  const IkSolution f = solve_ik_global(arm(), X_VB, far, home(arm()));
  EXPECT_NE(f.status, IkStatus::kSolved);
  EXPECT_NEAR(f.position_error, 0.9, 1e-3);
  EXPECT_TRUE(f.q.allFinite());
}

path::Trajectory bottom_line(Vec3 from, Vec3 to, int n = 50) {
  path::Trajectory t;
  for (int i = 0; i <= n; ++i) {
    path::TrajectoryPoint p;
    p.p = from + (to - from) * (double(i) / n);
    p.a = Vec3(0, 0, -1);
    p.n = (to - from).normalized();
    p.o = p.a.cross(p.n);
    t.points.push_back(p);
  }
  return t;
}

TEST(JointTrajectoryTest, DifferentiatesAnalyticMotion) {
  JointTrajectory tr;
  double t = 0;
  for (int i = 0; i < 200; ++i) {
    JointSample s;
    s.t = t;
    s.q = Eigen::VectorXd::Constant(1, std::sin(t));
    tr.samples.push_back(s);
    t += 0.01 + 0.002 * (i % 3);  // non-uniform grid
  }
  differentiate(tr);
  for (std::size_t i = 0; i < tr.samples.size(); ++i) {
    const double ti = tr.samples[i].t;
    // Second-order differences, h ≤ 14 ms: O(h²) ≈ 2e-4 on q̇, interior q̈ O(h) ≈ 1e-2.
    EXPECT_NEAR(tr.samples[i].qd[0], std::cos(ti), 5e-4) << i;
    if (i > 2 && i + 3 < tr.samples.size()) {
      EXPECT_NEAR(tr.samples[i].qdd[0], -std::sin(ti), 2e-2) << i;
    }
  }
}

TEST(ValidationTest, APlanOnTheBottomIsValidAndEveryFailureIsNamed) {
  MotionRequest req;
  req.timing.speed = 0.05;
  const path::Trajectory line = bottom_line(Vec3(0.7, -0.2, -1.45), Vec3(0.9, 0.2, -1.45));
  const MotionPlan plan = plan_motion(line, arm(), req);
  ASSERT_TRUE(plan.ok()) << plan.issue->message();
  EXPECT_EQ(plan.slow_down_factor, 1.0);
  for (const JointSample& s : plan.joints.samples) {
    EXPECT_LT(s.position_error, 1e-4);
    EXPECT_LT(s.approach_error, 1e-3);
  }
  EXPECT_LT(limit_ratio(arm(), plan.joints), 1.0);

  // Too fast: velocity or acceleration first; --slow-down fixes it.
  MotionRequest fast = req;
  fast.timing.speed = 2.0;
  fast.timing.accel = 5.0;
  fast.slow_down = false;
  const MotionPlan bad = plan_motion(line, arm(), fast);
  ASSERT_FALSE(bad.ok());
  EXPECT_TRUE(bad.issue->kind == ValidationIssue::Kind::kVelocity ||
              bad.issue->kind == ValidationIssue::Kind::kAcceleration);
  EXPECT_NE(bad.issue->message().find("sample "), std::string::npos);
  EXPECT_NE(bad.issue->message().find("(t = "), std::string::npos);
  fast.slow_down = true;
  const MotionPlan slowed = plan_motion(line, arm(), fast);
  ASSERT_TRUE(slowed.ok()) << slowed.issue->message();
  EXPECT_LT(slowed.slow_down_factor, 1.0);
  EXPECT_LE(limit_ratio(arm(), slowed.joints), 1.0);

  // Out of reach half way: the arm stretches towards the boundary (a singularity, so the
  // joints speed up) and then cannot follow; the first failing sample is named.
  MotionRequest plain = req;
  plain.slow_down = false;
  const MotionPlan far = plan_motion(bottom_line(Vec3(1.0, 0, -1.45), Vec3(2.5, 0, -1.45)), arm(), plain);
  ASSERT_FALSE(far.ok());
  EXPECT_TRUE(far.issue->kind == ValidationIssue::Kind::kUnreachable ||
              far.issue->kind == ValidationIssue::Kind::kVelocity ||
              far.issue->kind == ValidationIssue::Kind::kAcceleration);
  EXPECT_GT(far.issue->index, 0u);
  EXPECT_THROW(validate(arm(), far.joints), ProcessingError);
  // Out of reach from the start: sample 0, unreachable, with the miss in the message.
  const MotionPlan away = plan_motion(bottom_line(Vec3(2.0, 0, -1.45), Vec3(2.1, 0, -1.45)), arm(), plain);
  ASSERT_FALSE(away.ok());
  EXPECT_EQ(away.issue->kind, ValidationIssue::Kind::kUnreachable);
  EXPECT_EQ(away.issue->index, 0u);
  EXPECT_NE(away.issue->message().find("sample 0 (t = 0.000 s): tool pose not reachable"), std::string::npos)
      << away.issue->message();

  // Current joints far from the first sample.
  ValidationOptions current;
  current.q_current = plan.joints.samples[0].q;
  EXPECT_FALSE(find_violation(arm(), plan.joints, current));
  (*current.q_current)[2] += 0.2;
  const auto cur = find_violation(arm(), plan.joints, current);
  ASSERT_TRUE(cur);
  EXPECT_EQ(cur->kind, ValidationIssue::Kind::kCurrent);
  EXPECT_EQ(cur->index, 0u);

  JointTrajectory broken = plan.joints;
  broken.samples[7].qd[1] = NAN;
  auto v = find_violation(arm(), broken);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->kind, ValidationIssue::Kind::kNotFinite);
  EXPECT_EQ(v->index, 7u);
  broken = plan.joints;
  broken.samples[9].t = broken.samples[8].t;
  v = find_violation(arm(), broken);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->kind, ValidationIssue::Kind::kTime);
  EXPECT_EQ(v->index, 9u);
  broken = plan.joints;
  broken.samples[11].q[0] = 3.5;  // waist limit 2.967
  v = find_violation(arm(), broken);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->kind, ValidationIssue::Kind::kPosition);
  EXPECT_NE(v->message().find("joint 'waist'"), std::string::npos);

  SolveOptions wrong;
  wrong.q_current = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(solve_joint_trajectory(arm(), req.X_VB, plan.timed, wrong), InputError);
  for (const double standoff : {-0.01, std::nan("")}) {
    SolveOptions bad;
    bad.standoff = standoff;
    EXPECT_THROW(solve_joint_trajectory(arm(), req.X_VB, plan.timed, bad), InputError) << standoff;
  }
}

TEST(ReachTest, CountsReachablePointsAndMeasuresTheMiss) {
  const path::Trajectory t = bottom_line(Vec3(1.0, 0, -1.45), Vec3(3.0, 0, -1.45), 20);
  const ReachReport r = check_reach(arm(), default_mount(), t);
  ASSERT_EQ(r.points.size(), 21u);
  EXPECT_TRUE(r.points[0].reachable);
  EXPECT_FALSE(r.points[20].reachable);
  EXPECT_GT(r.reachable, 0u);
  EXPECT_LT(r.reachable, 21u);
  EXPECT_EQ(r.first_unreachable, r.reachable);  // reachable first, then not
  // The last point: 2.7 m ahead of the waist axis and 0.6 m below the shoulder; the arm
  // reaches 1.1 m, so it misses by at least |(2.7, 0.6)| − 1.1 ≈ 1.67 m, and by at most
  // that plus the wrist's 0.1 m swung away.
  EXPECT_GT(r.points[20].miss_distance, 1.66);
  EXPECT_LT(r.points[20].miss_distance, 1.8);
  const std::string json = reach_to_json(arm(), default_mount(), r);
  EXPECT_NE(json.find("\"aimpath.reach/1\""), std::string::npos);
}

TEST(JointsIoTest, JsonAndCsvCarryNamesAndSamples) {
  MotionRequest req;
  const MotionPlan plan = plan_motion(bottom_line(Vec3(0.7, 0, -1.45), Vec3(0.9, 0, -1.45)), arm(), req);
  ASSERT_TRUE(plan.ok());
  const std::string json = joints_to_json(arm(), req.X_VB, plan.joints, 1.0, 0.05);
  EXPECT_NE(json.find("\"aimpath.joints/1\""), std::string::npos);
  EXPECT_NE(json.find("\"wrist_pitch\""), std::string::npos);
  const std::string csv = joints_to_csv(plan.joints);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "t,q_waist,q_shoulder,q_elbow,q_wrist_roll,q_wrist_pitch,qd_waist,qd_shoulder,qd_elbow,"
            "qd_wrist_roll,qd_wrist_pitch,qdd_waist,qdd_shoulder,qdd_elbow,qdd_wrist_roll,qdd_wrist_pitch,"
            "position_error_m,approach_error_deg,roll_residual_deg,phase");
  const MountRecord m = mount_record(default_mount());
  EXPECT_LT((m.xyz - Vec3(0.3, 0, -0.8)).norm(), kExact);
  EXPECT_LT((mount_pose(m.xyz.x(), m.xyz.y(), m.xyz.z(), m.rpy_deg.x(), m.rpy_deg.y(), m.rpy_deg.z()).matrix() -
             default_mount().matrix()).norm(), 1e-12);
  const Iso3 odd = mount_pose(0.1, 0.2, 0.3, 10, -20, 30);
  const MountRecord mo = mount_record(odd);
  EXPECT_LT((mo.rpy_deg - Vec3(10, -20, 30)).norm(), 1e-9);
}

// The XML parser recurses once per element: text nested 50,000 deep overflowed its stack.
// The nesting is measured before the parser runs, and markup that only looks like
// elements (comments, CDATA, attribute values) does not count.
TEST(UrdfTest, DeepNestingIsRefusedBeforeParsing) {
  std::string deep = "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n";
  for (int i = 0; i < 50000; ++i) deep += "<a>";
  for (int i = 0; i < 50000; ++i) deep += "</a>";
  deep += "</robot>\n";
  EXPECT_EQ(message_of(deep), "bad.urdf: line 3: elements nested deeper than 100 levels (a URDF needs about 5)");

  // 100 levels in all pass the scan (the robot element is level 1); 101 do not.
  auto nested = [](int levels) {
    std::string x = "<robot name=\"r\">\n";
    for (int i = 1; i < levels; ++i) x += "<a>";
    for (int i = 1; i < levels; ++i) x += "</a>";
    return x + "</robot>";
  };
  EXPECT_EQ(message_of(nested(100)).find("nested"), std::string::npos) << message_of(nested(100));
  EXPECT_NE(message_of(nested(101)).find("line 2: elements nested deeper than 100"), std::string::npos);

  // The paper's arm with 200 element-like openings where they are not elements still parses.
  std::string lookalike(paper_arm_urdf());
  std::string opens;
  for (int i = 0; i < 200; ++i) opens += "<a>";
  const std::size_t robot_end = lookalike.find('>', lookalike.find("<robot")) + 1;
  lookalike.insert(robot_end, "<!-- " + opens + " --><![CDATA[" + opens + "]]><?pi " + opens + " ?>");
  const std::size_t link = lookalike.find("<link name=\"");
  lookalike.insert(link + 5, " note=\"" + opens + "\"");  // '<' in an attribute value is malformed XML
  EXPECT_EQ(message_of(lookalike).find("nested"), std::string::npos) << message_of(lookalike);
}

}  // namespace
}  // namespace aimpath::arm
