#include "aimpath/path/targets.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "aimpath/core/error.hpp"
#include "mesh_builders.hpp"

namespace aimpath::path {
namespace {


// Eq. 3–5 evaluated in double: a handful of roundings of O(10) numbers.
constexpr double kExactTol = 1e-13;

template <typename E, typename F>
void expect_error(F&& f, const std::string& needle1, const std::string& needle2) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected one mentioning '" << needle1 << "'";
  } catch (const E& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(needle1), std::string::npos) << what;
    EXPECT_NE(what.find(needle2), std::string::npos) << what;
  }
}

TEST(PanTilt, Convention) {
  const double kTrig = 1e-15;  // cos(90°) in double is 6e-17
  EXPECT_LT((pan_tilt_direction_deg(0, 90) - Vec3(0, 0, -1)).norm(), kTrig);
  EXPECT_LT((pan_tilt_direction_deg(90, 0) - Vec3(0, 1, 0)).norm(), kTrig);
  EXPECT_LT((pan_tilt_direction_deg(0, 0) - Vec3(1, 0, 0)).norm(), kTrig);
  EXPECT_LT((pan_tilt_direction_deg(180, 0) - Vec3(-1, 0, 0)).norm(), kTrig);
  // pan 45°, tilt 30° down: (cos30 cos45, cos30 sin45, −sin30)
  const double c = std::sqrt(3.0) / 2.0 / std::sqrt(2.0);
  EXPECT_LT((pan_tilt_direction_deg(45, 30) - Vec3(c, c, -0.5)).norm(), kTrig);
  EXPECT_NEAR(pan_tilt_direction(0.3, 1.1).norm(), 1.0, kTrig);
  const Indication ind = indication_from_pan_tilt_deg(Vec3(1, 2, 3), 0, 90);
  EXPECT_EQ(ind.origin_V, Vec3(1, 2, 3));
}

TEST(TargetOnPlane, Equation5ByHand) {
  // m = (0.6, 0, −0.8), d = 5: the plane 0.6x − 0.8z = 5.
  const Plane plane{Vec3(0.6, 0.0, -0.8), 5.0};
  // straight down from the origin: m·d = 0.8, t = −(0 − 5)/0.8 = 6.25
  const Vec3 a1 = target_on_plane(plane, {Vec3::Zero(), Vec3(0, 0, -1)});
  EXPECT_NEAR(a1.x(), 0.0, kExactTol);
  EXPECT_NEAR(a1.y(), 0.0, kExactTol);
  EXPECT_NEAR(a1.z(), -6.25, kExactTol);
  // P = (1, 2, 3), d = (1, 0, −1): m·P = −1.8, m·d = 1.4, t = 6.8/1.4 = 34/7
  const Vec3 a2 = target_on_plane(plane, {Vec3(1, 2, 3), Vec3(1, 0, -1)});
  EXPECT_NEAR(a2.x(), 1.0 + 34.0 / 7.0, kExactTol);
  EXPECT_NEAR(a2.y(), 2.0, kExactTol);
  EXPECT_NEAR(a2.z(), 3.0 - 34.0 / 7.0, kExactTol);
  // through pan/tilt: camera at (0, 0, −1) looking straight down on z = −10
  const Plane bottom{Vec3(0, 0, -1), 10.0};
  const Vec3 a3 = target_on_plane(bottom, indication_from_pan_tilt_deg(Vec3(0, 0, -1), 30, 90));
  EXPECT_LT((a3 - Vec3(0, 0, -10)).norm(), 1e-14);
}

TEST(TargetOnPlane, RandomPlanesAndRaysMatchTheClosedForm) {
  std::mt19937 rng(20240601);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int k = 0; k < 2000; ++k) {
    Plane plane;
    plane.m = Vec3(0.5 * u(rng), 0.5 * u(rng), -1.0).normalized();
    plane.d = 5.0 + 45.0 * (0.5 + 0.5 * u(rng));
    const Vec3 P(10 * u(rng), 10 * u(rng), 2 * u(rng));
    Vec3 dir(u(rng), u(rng), -1.0 + 0.3 * u(rng));
    dir *= 0.5 + 2.0 * std::abs(u(rng));  // not unit on purpose
    if (plane.m.dot(dir) < 0.1 * dir.norm()) continue;
    ++checked;
    const Vec3 A = target_on_plane(plane, {P, dir}, static_cast<std::size_t>(k));
    // on the plane, on the ray, in front of the camera
    const double scale = plane.d + P.norm();
    EXPECT_NEAR(plane.m.dot(A), plane.d, 1e-13 * scale);
    EXPECT_LT((A - P).cross(dir).norm(), 1e-12 * scale * dir.norm());
    EXPECT_GE((A - P).dot(dir), 0.0);
    // against Eq. 3–5 in long double
    const long double t = -(static_cast<long double>(plane.m.dot(P)) - plane.d) /
                          static_cast<long double>(plane.m.dot(dir));
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(A[c], static_cast<double>(P[c] + t * dir[c]), 1e-12 * scale);
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(TargetOnPlane, ErrorsNameTheTarget) {
  const Plane plane{Vec3(0, 0, -1), 10.0};
  const std::vector<Indication> good{{Vec3::Zero(), Vec3(0, 0, -1)}};
  std::vector<Indication> list = good;
  list.push_back({Vec3::Zero(), Vec3(1, 0, 0)});  // parallel
  expect_error<ProcessingError>([&] { targets_on_plane(plane, list); }, "target 2", "parallel");
  list[1] = {Vec3::Zero(), Vec3(1, 0, -1e-12)};  // parallel to within the tolerance
  expect_error<ProcessingError>([&] { targets_on_plane(plane, list); }, "target 2", "parallel");
  list = good;
  list.push_back(good[0]);
  list.push_back({Vec3::Zero(), Vec3(0, 0, 1)});  // looking up, away from the bottom
  expect_error<ProcessingError>([&] { targets_on_plane(plane, list); }, "target 3", "behind");
  list = {{Vec3(NAN, 0, 0), Vec3(0, 0, -1)}};
  expect_error<InputError>([&] { targets_on_plane(plane, list); }, "target 1", "not finite");
  list = {good[0], {Vec3::Zero(), Vec3(0, INFINITY, -1)}};
  expect_error<InputError>([&] { targets_on_plane(plane, list); }, "target 2", "not finite");
  list = {good[0], {Vec3::Zero(), Vec3::Zero()}};
  expect_error<InputError>([&] { targets_on_plane(plane, list); }, "target 2", "zero");
  expect_error<InputError>(
      [&] { target_on_plane(Plane{Vec3(0, 0, NAN), 1.0}, good[0], 4); }, "target 5", "plane");
  // a camera below the plane looking down sees nothing: behind
  expect_error<ProcessingError>(
      [&] { target_on_plane(plane, {Vec3(0, 0, -20), Vec3(0, 0, -1)}, 6); }, "target 7", "behind");
}

TEST(TargetOnMesh, HitsTheTiltedGrid) {
  testing::GridSpec g{-2, 2, -2, 2, 8, 8};
  auto height = [](double x, double y) { return -3.0 + 0.2 * x - 0.1 * y; };
  const auto surface = make_mesh_surface(testing::grid_mesh(g, height));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int k = 0; k < 200; ++k) {
    const Vec3 P(u(rng), u(rng), 0.5);
    const Vec3 aim(u(rng), u(rng), height(0, 0));
    const raycast::Hit hit = target_on_mesh(*surface, {P, aim - P}, k);
    EXPECT_NEAR(hit.point.z(), height(hit.point.x(), hit.point.y()), 1e-12);
    EXPECT_LT((hit.point - P).cross(aim - P).norm(), 1e-12 * (aim - P).norm());
    EXPECT_LT(hit.triangle, surface->mesh.num_faces());
  }
  const std::vector<raycast::Hit> hits =
      targets_on_mesh(*surface, std::vector<Indication>{{Vec3(0, 0, 0), Vec3(0, 0, -1)}});
  ASSERT_EQ(hits.size(), 1u);
  EXPECT_NEAR(hits[0].point.z(), -3.0, 1e-12);
}

TEST(TargetOnMesh, ErrorsNameTheTarget) {
  const auto surface = make_mesh_surface(
      testing::grid_mesh(testing::GridSpec{}, [](double, double) { return -1.0; }));
  std::vector<Indication> list{{Vec3(0.5, 0.5, 0), Vec3(0, 0, -1)},
                               {Vec3(0.5, 0.5, 0), Vec3(1, 0, 0)}};
  expect_error<ProcessingError>([&] { targets_on_mesh(*surface, list); }, "target 2", "misses");
  list[1] = {Vec3(5, 5, 0), Vec3(0, 0, -1)};  // beside the mesh
  expect_error<ProcessingError>([&] { targets_on_mesh(*surface, list); }, "target 2", "misses");
  list[1] = {Vec3(0.5, 0.5, 0), Vec3(0, 0, 1)};  // the mesh is behind the camera
  expect_error<ProcessingError>([&] { targets_on_mesh(*surface, list); }, "target 2", "misses");
  list[1] = {Vec3(0.5, NAN, 0), Vec3(0, 0, -1)};
  expect_error<InputError>([&] { targets_on_mesh(*surface, list); }, "target 2", "not finite");
  list[1] = {Vec3(0.5, 0.5, 0), Vec3::Zero()};
  expect_error<InputError>([&] { targets_on_mesh(*surface, list); }, "target 2", "zero");
}

}  // namespace
}  // namespace aimpath::path
