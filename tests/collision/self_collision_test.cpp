// The arm's links against each other, on planar 3-link arms made here whose distances are
// worked out by hand: link 3 folded back alongside link 1 (two parallel cylinders side by
// side), link 3 swept across link 1 between two far-apart samples; which pairs are checked
// (adjacent, allowed, same body); the transit planner around a fold; the paper's arm and its
// shipped poses.
#include "aimpath/collision/self_collision.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <sstream>

#include "aimpath/arm/kinematics.hpp"
#include "aimpath/collision/checker.hpp"
#include "aimpath/collision/motion_check.hpp"
#include "aimpath/collision/transit.hpp"
#include "aimpath/core/error.hpp"

namespace aimpath::collision {
namespace {

// FCL's GJK stops within 1e-6 m of the distance; the shapes are exact cylinders.
constexpr double kGjkTol = 1e-5;

std::string cylinder_x(double length, double r) {
  std::ostringstream out;
  out << R"(<collision><origin xyz=")" << 0.5 * length
      << R"( 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius=")" << r << R"(" length=")" << length
      << R"("/></geometry></collision>)";
  return out.str();
}

// A planar arm about z: link 1 (0.5 m, radius r1) from the base, link 2 (l2, radius 0.02),
// link 3 (l3, radius r3), each a cylinder along its link's x; joint 3 at the end of link 2.
// `extra` goes inside <robot> (a <disable_collisions>), `link3_extra` inside link 3.
std::string planar3_urdf(double l2, double r1 = 0.03, double r3 = 0.03, const std::string& extra = "",
                         const std::string& link3_extra = "", double limit = 3.1, double l3 = 0.5,
                         const char* axis3 = "0 0 1") {
  std::ostringstream out;
  out << R"(<robot name="planar3"><link name="base"/>)"
      << R"(<link name="link1">)" << cylinder_x(0.5, r1) << "</link>"
      << R"(<link name="link2">)" << cylinder_x(l2, 0.02) << "</link>"
      << R"(<link name="link3">)" << cylinder_x(l3, r3) << link3_extra << "</link>"
      << R"(<link name="tip"/>)";
  const auto joint = [&](const char* name, const char* parent, const char* child, double x, const char* axis = "0 0 1") {
    out << R"(<joint name=")" << name << R"(" type="revolute"><parent link=")" << parent << R"("/><child link=")"
        << child << R"("/><origin xyz=")" << x << R"( 0 0"/><axis xyz=")" << axis << R"("/><limit lower=")" << -limit
        << R"(" upper=")" << limit << R"(" velocity="1" effort="1"/></joint>)";
  };
  joint("j1", "base", "link1", 0.0);
  joint("j2", "link1", "link2", 0.5);
  joint("j3", "link2", "link3", l2, axis3);
  out << R"(<joint name="t" type="fixed"><parent link="link3"/><child link="tip"/><origin xyz=")" << l3 << R"( 0 0"/></joint>)"
      << extra << "</robot>";
  return out.str();
}

Eigen::VectorXd q3(double a, double b, double c) {
  Eigen::VectorXd q(3);
  q << a, b, c;
  return q;
}

// Link 2 at θ, link 3 at π − θ relative to it: link 3 points back along −x, parallel to link
// 1, its axis l2·sin θ to the side of link 1's and overlapping it along x: the cylinders'
// distance is l2·sin θ − r1 − r3.
Eigen::VectorXd folded(double theta) { return q3(0.0, theta, M_PI - theta); }

TEST(SelfCollision, FoldedLinkAlongsideLinkOneIsAtTheDistanceWorkedOutByHand) {
  const double l2 = 0.12, r = 0.03;
  const arm::ArmModel arm = arm::parse_urdf(planar3_urdf(l2, r, r), "planar3.urdf");
  const Checker checker(arm, Iso3::Identity(), Obstacles{});
  EXPECT_EQ(checker.self_clearance_margin(), 0.005);
  // Only link 1 against link 3: link 2 is adjacent to both.
  ASSERT_EQ(checker.self_pairs().size(), 1u);
  EXPECT_EQ(arm.collision[checker.self_pairs()[0].first].link, "link1");
  EXPECT_EQ(arm.collision[checker.self_pairs()[0].second].link, "link3");
  for (double theta = 0.4; theta < M_PI - 0.4; theta += 0.1) {
    const Clearance c = checker.query(folded(theta), Phase::kPath);
    const double expected = l2 * std::sin(theta) - 2 * r;
    EXPECT_NEAR(c.distance, std::max(0.0, expected), kGjkTol) << theta;
    EXPECT_EQ(c.collision, expected < 0.005) << theta;
    EXPECT_EQ(c.link, "link3");
    EXPECT_EQ(c.obstacle, "self");
    EXPECT_EQ(c.other_link, "link1");
    EXPECT_EQ(c.margin, 0.005);
    EXPECT_EQ(checker.clear(Iso3::Identity(), folded(theta), Phase::kPath), !c.collision) << theta;
  }
  // 3.0 mm apart: sin θ = 0.063 / 0.12.
  const Clearance at3 = checker.query(folded(std::asin(0.063 / l2)), Phase::kTransit);
  EXPECT_TRUE(at3.collision);
  EXPECT_EQ(pair_text(at3), "link 'link3' is 3.0 mm from link 'link1' (clearance 5.0 mm)");
  // Folded further, they overlap: 0, "touches or enters".
  const Clearance into = checker.query(folded(0.2), Phase::kTransit);
  EXPECT_EQ(into.distance, 0.0);
  EXPECT_EQ(pair_text(into), "link 'link3' touches or enters link 'link1' (clearance 5.0 mm)");
  // Stretched out: link 3 begins 0.12 m beyond link 1's end face.
  const Clearance straight = checker.query(q3(0, 0, 0), Phase::kTransit);
  EXPECT_NEAR(straight.distance, l2, kGjkTol);
  EXPECT_FALSE(straight.collision);
  // The whole arm turned about the base (joint 1) changes nothing between the links, and
  // the relative motion bound says so; joint 3 moves link 3 relative to link 1.
  const auto [a, b] = checker.self_pairs()[0];
  EXPECT_EQ(checker.relative_motion_bound(a, b, q3(0, 1, 2), q3(2.5, 1, 2)), 0.0);
  EXPECT_GT(checker.relative_motion_bound(a, b, q3(0, 1, 2), q3(0, 1, 2.1)), 0.0);
  EXPECT_NEAR(checker.query(q3(2.0, 1.0, M_PI - 1.0), Phase::kPath).distance, l2 * std::sin(1.0) - 2 * r, kGjkTol);
}

// The distance from p (link 1's frame) to link 1's cylinder: along x from 0 to 0.5, radius r.
double to_link1(const Vec3& p, double r) {
  const double radial = std::max(0.0, std::hypot(p.y(), p.z()) - r);
  const double axial = std::max({0.0, -p.x(), p.x() - 0.5});
  return std::hypot(radial, axial);
}

TEST(SelfCollision, TwoCylindersInAnyPoseAgainstBruteForce) {
  // Joint 3 about y: link 3 out of the plane. At random joints, the exact distance between
  // link 1 and link 3 against the smallest distance from points on link 3's surface (every
  // 5 mm along it, 2 mm around it, and its end faces) to link 1's cylinder: no larger than
  // that (it bounds the distance from above), and within the sampling's 3 mm below it.
  const double r1 = 0.03, r3 = 0.04, l3 = 0.5;
  const arm::ArmModel arm = arm::parse_urdf(planar3_urdf(0.12, r1, r3, "", "", 3.1, l3, "0 1 0"), "p.urdf");
  const Checker checker(arm, Iso3::Identity(), Obstacles{});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-3.1, 3.1);
  int apart = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::VectorXd q = q3(angle(rng), angle(rng), angle(rng));
    Iso3 X_link3 = arm::forward_kinematics(arm, Iso3::Identity(), q);  // the tip: link 3's frame l3 along x
    X_link3.translate(Vec3(-l3, 0, 0));
    const Iso3 X_1V = Iso3(Eigen::AngleAxisd(q[0], Vec3::UnitZ())).inverse();
    double bound = 1e300;
    for (int i = 0; i <= 100; ++i)
      for (int j = 0; j < 126; ++j) {
        const double x = l3 * i / 100.0, a = 2 * M_PI * j / 126.0;
        bound = std::min(bound, to_link1(X_1V * (X_link3 * Vec3(x, r3 * std::cos(a), r3 * std::sin(a))), r1));
        if (i == 0 || i == 100)
          for (int m = 0; m < 20; ++m)
            bound = std::min(bound, to_link1(X_1V * (X_link3 * Vec3(x, m * r3 / 20 * std::cos(a), m * r3 / 20 * std::sin(a))), r1));
      }
    const double d = checker.query(q, Phase::kTransit, Pairs::kSelf).distance;
    if (bound <= 0.0) continue;
    ++apart;
    EXPECT_LE(d, bound + kGjkTol) << k;
    EXPECT_GE(d, bound - 0.003) << k;
  }
  EXPECT_GT(apart, 100);
}

TEST(SelfCollision, AdjacentAndAllowedPairsAreNotChecked) {
  // At θ = π/2 link 2 stands on link 1's end and link 3 on link 2's: both adjacent pairs
  // overlap at their joints (link 2's cylinder starts inside link 1's end), yet the arm is
  // clear: link 3 is l2 − 2r = 0.06 m from link 1.
  const arm::ArmModel arm = arm::parse_urdf(planar3_urdf(0.12), "planar3.urdf");
  EXPECT_EQ(pair_rule(arm, "link1", "link2"), PairRule::kAdjacent);
  EXPECT_EQ(pair_rule(arm, "link3", "link2"), PairRule::kAdjacent);
  EXPECT_EQ(pair_rule(arm, "link1", "link3"), PairRule::kChecked);
  EXPECT_THROW(pair_rule(arm, "link1", "tip"), InputError);  // no shape
  const Checker checker(arm, Iso3::Identity(), Obstacles{});
  const Clearance up = checker.query(folded(M_PI / 2), Phase::kTransit);
  EXPECT_NEAR(up.distance, 0.06, kGjkTol);
  EXPECT_FALSE(up.collision);

  // Declared allowed (either order): nothing is checked; the fold is no collision.
  const arm::ArmModel allowed = arm::parse_urdf(
      planar3_urdf(0.12, 0.03, 0.03, R"(<disable_collisions link1="link3" link2="link1" reason="Never"/>)"),
      "planar3.urdf");
  ASSERT_EQ(allowed.allowed_collisions.size(), 1u);
  EXPECT_EQ(allowed.allowed_collisions[0].reason, "Never");
  EXPECT_EQ(pair_rule(allowed, "link1", "link3"), PairRule::kAllowed);
  const Checker lenient(allowed, Iso3::Identity(), Obstacles{});
  EXPECT_TRUE(lenient.self_pairs().empty());
  EXPECT_FALSE(lenient.query(folded(0.2), Phase::kTransit).collision);
  EXPECT_EQ(lenient.query(folded(0.2), Phase::kTransit).distance, 1e300);  // nothing checked
  EXPECT_TRUE(checker.query(folded(0.2), Phase::kTransit).collision);
}

TEST(SelfCollision, LinksOnOneBodyAreNotCheckedAndShapelessBodiesAreSkippedForAdjacency) {
  // A 4-joint chain: link a, b (no shapes), c, and d fixed onto c (one body). a–c are one
  // joint apart once b (shapeless) is skipped: adjacent; c–d on one body; a–d adjacent too.
  const std::string cyl = cylinder_x(0.3, 0.02);
  const std::string xml = R"(<robot name="r"><link name="base"/><link name="a">)" + cyl +
                          R"(</link><link name="b"/><link name="c">)" + cyl + R"(</link><link name="d">)" + cyl +
                          R"(</link><link name="e">)" + cyl + R"(</link>
    <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
    <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
    <joint name="j3" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
    <joint name="f" type="fixed"><parent link="c"/><child link="d"/><origin xyz="0.3 0 0"/></joint>
    <joint name="j4" type="revolute"><parent link="d"/><child link="e"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
    </robot>)";
  const arm::ArmModel arm = arm::parse_urdf(xml, "r.urdf");
  EXPECT_EQ(pair_rule(arm, "a", "c"), PairRule::kAdjacent);
  EXPECT_EQ(pair_rule(arm, "a", "d"), PairRule::kAdjacent);
  EXPECT_EQ(pair_rule(arm, "c", "d"), PairRule::kSameBody);
  EXPECT_EQ(pair_rule(arm, "d", "e"), PairRule::kAdjacent);
  EXPECT_EQ(pair_rule(arm, "a", "e"), PairRule::kChecked);
  const Checker checker(arm, Iso3::Identity(), Obstacles{});
  ASSERT_EQ(checker.self_pairs().size(), 1u);
  EXPECT_EQ(arm.collision[checker.self_pairs()[0].first].link, "a");
  EXPECT_EQ(arm.collision[checker.self_pairs()[0].second].link, "e");
}

TEST(SelfCollision, AMotionThroughTheFoldIsRefusedAtTheFirstSampleUnderTheMargin) {
  const double l2 = 0.12, r = 0.03, margin = 0.005;
  const Checker checker(arm::parse_urdf(planar3_urdf(l2, r, r), "planar3.urdf"), Iso3::Identity(), Obstacles{});
  // θ from π/2 down to 0.25 in steps of 0.002 rad at 100 Hz: no link moves 5 mm between two
  // samples, so the samples are the states checked.
  std::vector<arm::JointSample> samples;
  for (int i = 0;; ++i) {
    const double theta = M_PI / 2 - 0.002 * i;
    if (theta < 0.25) break;
    arm::JointSample s;
    s.t = 0.01 * i;
    s.q = folded(theta);
    samples.push_back(s);
  }
  std::size_t expected = samples.size();
  double brute_min = 1e300;
  std::size_t brute_at = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double theta = M_PI / 2 - 0.002 * static_cast<double>(i);
    if (expected == samples.size() && l2 * std::sin(theta) - 2 * r < margin) expected = i;
    const double d = checker.query(samples[i].q, Phase::kPath, Pairs::kSelf).distance;
    if (d < brute_min) {
      brute_min = d;
      brute_at = i;
    }
  }
  ASSERT_LT(expected, samples.size());
  const Phase phase = Phase::kPath;
  const MotionCheck check = check_motion(checker, samples, std::span<const Phase>(&phase, 1));
  EXPECT_EQ(check.states, check.samples);
  ASSERT_FALSE(check.collision_free());
  EXPECT_EQ(check.first_hit->sample, expected);
  EXPECT_EQ(check.first_hit->fraction, 0.0);
  EXPECT_EQ(check.first_hit->t, samples[expected].t);
  EXPECT_EQ(check.first_hit->clearance.link, "link3");
  EXPECT_EQ(check.first_hit->clearance.other_link, "link1");
  EXPECT_NE(check.message().find("collision in the path phase at sample " + std::to_string(expected) + " of " +
                                 std::to_string(samples.size())),
            std::string::npos)
      << check.message();
  EXPECT_NE(check.message().find("from link 'link1' (clearance 5.0 mm)"), std::string::npos) << check.message();
  // The smallest clearance between the links is the brute-force one, exactly (the skipped
  // queries are only those that cannot be it); no obstacle was checked.
  ASSERT_TRUE(check.closest_self);
  EXPECT_EQ(check.closest_self->clearance.distance, brute_min);
  EXPECT_EQ(check.closest_self->sample, brute_at);
  EXPECT_FALSE(check.closest);
  EXPECT_NE(check.summary().find("no obstacle checked; between the links: smallest 0.0 mm (link 'link3' to link 'link1'"),
            std::string::npos)
      << check.summary();
  // Up to the sample before the first hit the motion is clear.
  const MotionCheck before =
      check_motion(checker, std::span(samples.data(), expected), std::span<const Phase>(&phase, 1));
  EXPECT_TRUE(before.collision_free()) << before.message();
  // Unfolding, the links move apart: once they are farther apart than the closest so far
  // plus how far link 3 has moved relative to link 1, the pair's query is skipped; the
  // smallest is still the brute-force one (the first sample).
  std::vector<arm::JointSample> unfolding(samples.rbegin(), samples.rend());
  for (std::size_t i = 0; i < unfolding.size(); ++i) unfolding[i].t = 0.01 * static_cast<double>(i);
  const MotionCheck away = check_motion(checker, unfolding, std::span<const Phase>(&phase, 1));
  EXPECT_LT(away.queries, away.states);
  ASSERT_TRUE(away.closest_self);
  EXPECT_EQ(away.closest_self->sample, 0u);
  EXPECT_EQ(away.closest_self->clearance.distance, checker.query(unfolding[0].q, Phase::kPath, Pairs::kSelf).distance);
}

TEST(SelfCollision, AFoldBetweenTwoFarApartSamplesIsCaughtByTheStatesBetweenThem) {
  // Link 2 (0.39 m) turned back so that joint 3 is at (0.25, 0.3), above the middle of link
  // 1; link 3 (0.5 m) swung from pointing down-left (210°) through straight down (270°) to
  // down-right (330°): its tip's circle crosses link 1 in the middle of the swing only; at
  // both ends it passes beyond link 1's ends (crossing y = 0 at x = 0.25 ∓ 0.3·tan 60°).
  const Vec3 j3(0.25, 0.3, 0.0);
  const double l2 = (j3 - Vec3(0.5, 0, 0)).norm();
  const double q2 = std::atan2(0.3, -0.25);
  const Checker checker(arm::parse_urdf(planar3_urdf(l2, 0.03, 0.03, "", "", 3.6), "planar3.urdf"), Iso3::Identity(),
                        Obstacles{});
  std::vector<arm::JointSample> samples(2);
  samples[0].q = q3(0, q2, 210.0 * M_PI / 180.0 - q2);
  samples[1].q = q3(0, q2, 330.0 * M_PI / 180.0 - q2);
  samples[1].t = 2.0;
  ASSERT_FALSE(checker.query(samples[0].q, Phase::kTransit).collision);
  ASSERT_FALSE(checker.query(samples[1].q, Phase::kTransit).collision);
  const Phase phase = Phase::kTransit;
  // Checked at the samples alone (a step as long as the motion), the swing looks clear.
  MotionCheckOptions coarse;
  coarse.max_step = 100.0;
  EXPECT_TRUE(check_motion(checker, samples, std::span<const Phase>(&phase, 1), coarse).collision_free());

  const MotionCheck check = check_motion(checker, samples, std::span<const Phase>(&phase, 1));
  ASSERT_FALSE(check.collision_free());
  EXPECT_EQ(check.first_hit->sample, 0u);
  EXPECT_GT(check.first_hit->fraction, 0.0);
  EXPECT_LT(check.first_hit->fraction, 1.0);
  EXPECT_EQ(check.first_hit->clearance.link, "link3");
  EXPECT_EQ(check.first_hit->clearance.other_link, "link1");
  EXPECT_NE(check.message().find("between samples 0 and 1 of 2"), std::string::npos) << check.message();
  // Dense brute force: the first fraction at which the pair is closer than the margin. The
  // hit is the first checked state under it: after it, by at most one state's spacing.
  double brute = -1.0;
  for (int k = 0; k <= 100000; ++k) {
    const double f = k / 100000.0;
    if (checker.query((1 - f) * samples[0].q + f * samples[1].q, Phase::kTransit, Pairs::kSelf).collision) {
      brute = f;
      break;
    }
  }
  ASSERT_GT(brute, 0.0);
  const double spacing = 1.0 / static_cast<double>(check.states - 1);
  EXPECT_GE(check.first_hit->fraction, brute - 1e-5);
  EXPECT_LE(check.first_hit->fraction, brute + spacing + 1e-5);
  EXPECT_NEAR(check.first_hit->t, 2.0 * check.first_hit->fraction, 1e-12);
}

TEST(SelfCollision, TheTransitPlannerGoesAroundAFoldAndIsClearWhenDenselyRechecked) {
  // Link 2 of 0.5 m, link 3 of 0.3 m: with link 2 turned back over link 1 (145°), link 3
  // swung from 60° to 170° relative to it sweeps across link 1 (joint 3 is 0.13 m above
  // link 1 then); with link 2 turned back less (below 135°) link 3 cannot reach link 1.
  const Checker checker(arm::parse_urdf(planar3_urdf(0.5, 0.03, 0.03, "", "", 3.1, 0.3), "planar3.urdf"),
                        Iso3::Identity(), Obstacles{});
  const double deg = M_PI / 180.0;
  const Eigen::VectorXd from = q3(0, 145 * deg, 60 * deg), to = q3(0, 145 * deg, 170 * deg);
  std::vector<arm::JointSample> line(2);
  line[0].q = from;
  line[1].q = to;
  line[1].t = 1;
  const Phase phase = Phase::kTransit;
  ASSERT_FALSE(check_motion(checker, line, std::span<const Phase>(&phase, 1)).collision_free());
  const Transit transit = plan_transit(checker, from, to);
  EXPECT_FALSE(transit.direct);
  EXPECT_TRUE(transit.check.collision_free());
  // Every state no point of a link moves 1 mm apart, queried exactly: at least the margin
  // less the 5 mm a link may move between two checked states.
  double min = 1e300;
  for (std::size_t i = 0; i + 1 < transit.samples.size(); ++i) {
    const Eigen::VectorXd& a = transit.samples[i].q;
    const Eigen::VectorXd& b = transit.samples[i + 1].q;
    const int k = std::max(1, static_cast<int>(std::ceil(checker.motion_bound(a, b) / 0.001)));
    for (int j = 0; j < k; ++j) {
      const double f = static_cast<double>(j) / k;
      min = std::min(min, checker.query((1 - f) * a + f * b, Phase::kTransit, Pairs::kSelf).distance);
    }
  }
  EXPECT_GE(min, checker.self_clearance_margin() - 0.005);
  // A goal in the fold is refused, naming the pair.
  try {
    plan_transit(checker, from, q3(0, 150 * deg, 130 * deg));
    ADD_FAILURE() << "no throw";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("the goal is not clear: link 'link3' touches or enters link 'link1' (clearance 5.0 mm)"),
              std::string::npos)
        << e.what();
  }
}

TEST(SelfCollision, TheSurveyFindsAPairInContactEverywhereAndDoesNotDisableIt) {
  // A sphere r 0.2 on link 3 at joint 3, 0.12 m from link 1's end: in contact with link 1
  // wherever the joints are.
  const std::string sphere = R"(<collision><geometry><sphere radius="0.2"/></geometry></collision>)";
  const arm::ArmModel arm = arm::parse_urdf(planar3_urdf(0.12, 0.03, 0.03, "", sphere), "planar3.urdf");
  SelfCollisionSurveyOptions options;
  options.configurations = 200;
  const SelfCollisionSurvey survey = survey_self_collisions(arm, options);
  ASSERT_EQ(survey.pairs.size(), 3u);  // link1–link2, link1–link3, link2–link3
  ASSERT_EQ(survey.always_in_contact().size(), 1u);
  EXPECT_EQ(survey.always_in_contact()[0]->link1, "link1");
  EXPECT_EQ(survey.always_in_contact()[0]->link2, "link3");
  EXPECT_EQ(survey.pairs[0].rule, PairRule::kAdjacent);
  EXPECT_EQ(survey.pairs[0].in_contact, 200u);  // link 2 starts inside link 1's end
  EXPECT_NE(survey.lines()[1].find("link1 - link3: checked, in contact at 200 of 200 configurations"),
            std::string::npos)
      << survey.lines()[1];
  EXPECT_NE(survey.lines()[1].find("always in collision"), std::string::npos);
  // Still checked: every pose is refused.
  const Checker checker(arm, Iso3::Identity(), Obstacles{});
  EXPECT_TRUE(checker.query(q3(0, 0, 0), Phase::kTransit).collision);
  // The plain arm's link 1 – link 3 pair is in contact at some configurations only.
  const SelfCollisionSurvey plain = survey_self_collisions(arm::parse_urdf(planar3_urdf(0.12), "p.urdf"), options);
  EXPECT_TRUE(plain.always_in_contact().empty());
  EXPECT_GT(plain.pairs[1].in_contact, 0u);
  EXPECT_LT(plain.pairs[1].in_contact, 200u);
  options.margin = 0.0;
  EXPECT_THROW(survey_self_collisions(arm, options), InputError);
}

TEST(SelfCollision, ThePaperArmsCheckedPairsNeverMeetWithinItsLimits) {
  const arm::ArmModel& arm = arm::paper_arm();
  // link3 – link4 are adjacent across the shapeless wrist roll link, and so is link3 – tool0
  // (tool0 is on link 4's body): the wrist sphere meets both by construction.
  EXPECT_EQ(pair_rule(arm, "link3", "link4"), PairRule::kAdjacent);
  EXPECT_EQ(pair_rule(arm, "link3", "tool0"), PairRule::kAdjacent);
  EXPECT_EQ(pair_rule(arm, "link4", "tool0"), PairRule::kSameBody);
  EXPECT_EQ(pair_rule(arm, "link1", "link3"), PairRule::kChecked);
  const Checker checker(arm, arm::default_mount(), Obstacles{});
  // Shape pairs: link 1 against link 3's two, link 4 and tool0; link 2's two against link 4
  // and tool0.
  EXPECT_EQ(checker.self_pairs().size(), 8u);
  SelfCollisionSurveyOptions options;
  options.configurations = 2000;
  const SelfCollisionSurvey survey = survey_self_collisions(arm, options);
  for (const LinkPairSurvey& p : survey.pairs)
    if (p.rule == PairRule::kChecked) {
      EXPECT_EQ(p.in_contact, 0u) << p.link1 << " " << p.link2;
    }
  // At the stow pose the links are apart.
  const Clearance stow = checker.query(paper_arm_stow(), Phase::kTransit);
  EXPECT_FALSE(stow.collision) << pair_text(stow);
}

TEST(SelfCollision, BadMarginsAreInputErrors) {
  Obstacles o;
  o.self_clearance = 0.0;
  EXPECT_THROW(Checker(arm::paper_arm(), arm::default_mount(), o), InputError);
  o.self_clearance = std::nan("");
  EXPECT_THROW(Checker(arm::paper_arm(), arm::default_mount(), o), InputError);
}

}  // namespace
}  // namespace aimpath::collision
