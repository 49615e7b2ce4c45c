#include "aimpath/surface/dvl_plane.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::surface {
namespace {

// Three exact ranges give the plane to rounding of a few operations on values of order 1.
constexpr double kExactTol = 1e-12;

// A Janus-style DVL: four beams 30 degrees off the vertical, transducers 0.2 m below the
// centre of buoyancy and 0.1 m apart.
std::vector<DvlBeam> janus_directions() {
  const double s = std::sin(30.0 * std::numbers::pi / 180.0), c = std::cos(30.0 * std::numbers::pi / 180.0);
  std::vector<DvlBeam> beams;
  const double az[] = {45.0, 135.0, 225.0, 315.0};
  for (double a_deg : az) {
    const double a = a_deg * std::numbers::pi / 180.0;
    DvlBeam b;
    b.direction_V = Vec3(s * std::cos(a), s * std::sin(a), -c);
    b.origin_V = Vec3(0.1 * std::cos(a), 0.1 * std::sin(a), -0.2);
    beams.push_back(b);
  }
  return beams;
}

// Range along the beam to the plane m·p = d (the ray-plane intersection of Eq. (3)).
double range_to(const Plane& plane, const DvlBeam& b) {
  const Vec3 u = b.direction_V.normalized();
  return (plane.d - plane.m.dot(b.origin_V)) / plane.m.dot(u);
}

Plane sloped_bottom() {
  Plane p;
  p.m = Vec3(0.2, -0.1, -1.0).normalized();
  p.d = 3.0;
  return p;
}

std::vector<DvlBeam> good_beams_for(const Plane& bottom) {
  std::vector<DvlBeam> beams = janus_directions();
  for (DvlBeam& b : beams) b.range = range_to(bottom, b);
  return beams;
}

TEST(DvlPlane, ThreeBeamsRecoverThePlaneExactly) {
  const Plane truth = sloped_bottom();
  std::vector<DvlBeam> beams = janus_directions();
  beams.resize(3);
  for (DvlBeam& b : beams) b.range = range_to(truth, b);
  const PlaneFit fit = dvl_plane(beams);
  EXPECT_NEAR((fit.plane.m - truth.m).norm(), 0.0, kExactTol);
  EXPECT_NEAR(fit.plane.d, truth.d, kExactTol);
  ASSERT_EQ(fit.residuals.size(), 3u);
  for (double r : fit.residuals) EXPECT_NEAR(r, 0.0, kExactTol);
  EXPECT_EQ(fit.points, 3u);
  EXPECT_EQ(fit.inliers, 3u);
  EXPECT_TRUE(fit.flat);
}

TEST(DvlPlane, FourBeamsOnAPlaneFitExactlyByLeastSquares) {
  const Plane truth = sloped_bottom();
  std::vector<DvlBeam> beams = janus_directions();
  for (DvlBeam& b : beams) b.range = range_to(truth, b);
  const PlaneFit fit = dvl_plane(beams);
  EXPECT_NEAR((fit.plane.m - truth.m).norm(), 0.0, kExactTol);
  EXPECT_NEAR(fit.plane.d, truth.d, kExactTol);
  EXPECT_LT(fit.rms, kExactTol);
}

// A rock of height h under beam i: the beam stops h (along the normal) short of the
// bottom, so its range shortens by h / (m·u).
void put_rock(std::vector<DvlBeam>& beams, std::size_t i, const Plane& bottom, double h) {
  beams[i].range -= h / bottom.m.dot(beams[i].direction_V.normalized());
}

// n beams 30 degrees off the vertical at azimuths 360° k / n, ranged to the bottom.
std::vector<DvlBeam> ring_of_beams(std::size_t n, const Plane& bottom) {
  std::vector<DvlBeam> beams(n);
  const double s = std::sin(30.0 * std::numbers::pi / 180.0), c = std::cos(30.0 * std::numbers::pi / 180.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double a = 2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(n);
    beams[k].origin_V = Vec3(0.1 * std::cos(a), 0.1 * std::sin(a), -0.2);
    beams[k].direction_V = Vec3(s * std::cos(a), s * std::sin(a), -c);
    beams[k].range = range_to(bottom, beams[k]);
  }
  return beams;
}

constexpr double kRock = 0.05;  // m
// The analytic residuals hold for points displaced along the normal; a rock shortens a
// slanted (30°) beam, so its point also moves h·tan 30° = 2.9 cm sideways and the layout
// changes by about that over the ~1.8 m ring: allow 3 % of the expected value.
constexpr double kLayoutTol = 0.03;

Plane flat_bottom() {
  Plane p;
  p.m = -Vec3::UnitZ();
  p.d = 3.0;
  return p;
}

std::size_t largest_residual(const PlaneFit& fit) {
  std::size_t largest = 0;
  for (std::size_t i = 1; i < fit.residuals.size(); ++i)
    if (std::abs(fit.residuals[i]) > std::abs(fit.residuals[largest])) largest = i;
  return largest;
}

TEST(DvlPlane, RockUnderOneOfFourBeamsShowsButCannotBeLocated) {
  // Four points leave a plane fit one residual direction v (the null vector of the
  // 4 × 3 design), so a rock under beam k leaves residuals (e_k·v) h v: the pattern is
  // the same whichever beam the rock is under. On a flat bottom the Janus points form a
  // square, v = (+1, -1, +1, -1) / 2, and every beam shows h / 4. The rock makes the
  // bottom measurably non-planar (not flat for a 1 cm tool), but the ranges alone cannot
  // tell under which beam it lies.
  for (std::size_t rock = 0; rock < 4; ++rock) {
    std::vector<DvlBeam> beams = good_beams_for(flat_bottom());
    put_rock(beams, rock, flat_bottom(), kRock);
    const PlaneFit fit = dvl_plane(beams);
    ASSERT_EQ(fit.residuals.size(), 4u);
    for (std::size_t i = 0; i < 4; ++i) {
      const double sign = (i + rock) % 2 == 0 ? -1.0 : 1.0;  // the rock's own beam: nearer, negative
      EXPECT_NEAR(fit.residuals[i], sign * kRock / 4.0, kLayoutTol * kRock / 4.0) << "rock " << rock << " beam " << i;
    }
    EXPECT_NEAR(fit.rms, kRock / 4.0, kLayoutTol * kRock / 4.0);
    EXPECT_FALSE(fit.flat);
  }
  // Sloped bottom: the four points are no longer a square but the pattern is still one
  // direction for every rock position (to the sideways shift, as above).
  Eigen::Vector4d first = Eigen::Vector4d::Zero();
  for (std::size_t rock = 0; rock < 4; ++rock) {
    std::vector<DvlBeam> beams = good_beams_for(sloped_bottom());
    put_rock(beams, rock, sloped_bottom(), kRock);
    const PlaneFit fit = dvl_plane(beams);
    const Eigen::Vector4d r(fit.residuals[0], fit.residuals[1], fit.residuals[2], fit.residuals[3]);
    if (rock == 0) first = r;
    EXPECT_GT(std::abs(r.normalized().dot(first.normalized())), 1.0 - kLayoutTol * kLayoutTol) << "rock " << rock;
    EXPECT_GT(fit.rms, 0.01);
  }
}

TEST(DvlPlane, RockUnderOneOfFiveOrSixBeamsHasTheLargestResidual) {
  // With n >= 5 beams on a ring the fit's hat matrix has leverage h_ii = 3/n and cross
  // terms 1/n + (2/n) cos(angle): the rock beam keeps (1 - 3/n) h, more than the largest
  // |h_ij| h of any other beam (0.40 vs 0.32 for five, 0.50 vs 0.33 for six). A sloped
  // bottom distorts the ring a little but keeps the order.
  for (const Plane& bottom : {flat_bottom(), sloped_bottom()}) {
    for (std::size_t n : {5u, 6u}) {
      for (std::size_t rock = 0; rock < n; ++rock) {
        std::vector<DvlBeam> beams = ring_of_beams(n, bottom);
        put_rock(beams, rock, bottom, kRock);
        const PlaneFit fit = dvl_plane(beams);
        ASSERT_EQ(fit.residuals.size(), n);
        EXPECT_EQ(largest_residual(fit), rock) << n << " beams";
        EXPECT_LT(fit.residuals[rock], 0.0);  // the rock is nearer the vehicle than the plane
        if (bottom.m == flat_bottom().m) {
          const double expected = (1.0 - 3.0 / static_cast<double>(n)) * kRock;
          EXPECT_NEAR(fit.residuals[rock], -expected, kLayoutTol * expected);
        }
        EXPECT_NEAR(fit.max_abs_residual, std::abs(fit.residuals[rock]), 1e-15);
      }
    }
  }
}

TEST(DvlPlane, SignConventionForBottomAndCeiling) {
  std::vector<DvlBeam> beams = janus_directions();
  for (DvlBeam& b : beams) b.range = range_to(sloped_bottom(), b);
  EXPECT_LT(dvl_plane(beams).plane.m.z(), 0.0);
  // Upward-looking DVL under ice: m points up, d >= 0.
  Plane ice;
  ice.m = Vec3::UnitZ();
  ice.d = 5.0;
  for (DvlBeam& b : beams) {
    b.direction_V.z() = -b.direction_V.z();
    b.range = range_to(ice, b);
  }
  const PlaneFit fit = dvl_plane(beams);
  EXPECT_NEAR((fit.plane.m - Vec3::UnitZ()).norm(), 0.0, kExactTol);
  EXPECT_NEAR(fit.plane.d, 5.0, kExactTol);
}

void expect_input_error(const std::vector<DvlBeam>& beams, const std::string& fragment) {
  try {
    dvl_plane(beams);
    ADD_FAILURE() << "no error; expected '" << fragment << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

std::vector<DvlBeam> good_beams() { return good_beams_for(sloped_bottom()); }

TEST(DvlPlane, EveryBadBeamIsNamedByIndex) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  auto with = [](auto change) {
    std::vector<DvlBeam> beams = good_beams();
    change(beams);
    return beams;
  };
  expect_input_error(with([](auto& b) { b[2].range = 0.0; }), "beams[2]: range 0, expected");
  expect_input_error(with([](auto& b) { b[1].range = -1.5; }), "beams[1]: range -1.5, expected");
  expect_input_error(with([&](auto& b) { b[3].range = nan; }), "beams[3]: range missing");
  expect_input_error(with([&](auto& b) { b[0].range = inf; }), "beams[0]: range inf, expected");
  expect_input_error(with([](auto& b) { b[2].direction_V = Vec3::Zero(); }), "beams[2]: direction is the zero vector");
  expect_input_error(with([&](auto& b) { b[1].direction_V.x() = nan; }), "beams[1]: direction [nan");
  expect_input_error(with([&](auto& b) { b[3].origin_V.y() = inf; }), "beams[3]: origin [");
  expect_input_error(with([](auto& b) { b.resize(2); }), "beams: 2 given, at least 3 needed");
  expect_input_error({}, "beams: 0 given, at least 3 needed");
  // Same origin and direction: the same bottom point.
  expect_input_error(with([](auto& b) { b[3] = b[1]; }), "beams[3]: same bottom point as beams[1]");
  // Parallel beams from different transducers sample one line, not a plane's worth.
  expect_input_error(with([](auto& b) {
                       b[2].direction_V = 3.0 * b[0].direction_V;
                       b[2].range = range_to(sloped_bottom(), b[2]);
                     }),
                     "beams[2]: parallel to beams[0]");
}

TEST(DvlPlane, CollinearBottomPointsAreRejected) {
  // Three beams in the x-z plane hitting a flat bottom: points on one line.
  std::vector<DvlBeam> beams(3);
  const double xs[] = {-1.0, 0.5, 2.0};
  for (int i = 0; i < 3; ++i) {
    beams[static_cast<std::size_t>(i)].origin_V = Vec3::Zero();
    beams[static_cast<std::size_t>(i)].direction_V = Vec3(xs[i], 0.0, -2.0);
    beams[static_cast<std::size_t>(i)].range = Vec3(xs[i], 0.0, -2.0).norm();
  }
  expect_input_error(beams, "beams[0..2]: bottom points are collinear");
}

}  // namespace
}  // namespace aimpath::surface
