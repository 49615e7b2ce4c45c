// The offline camera against analytic geometry: the picture's centre looks along the
// pan/tilt direction, a pixel's ray hits the plane where target_on_plane says, project()
// inverts pixel_ray, and the picture shows the surface where it is and water elsewhere.
#include "aimpath/gui/camera_view.hpp"

#include <gtest/gtest.h>

#include "aimpath/path/targets.hpp"

namespace aimpath::gui {
namespace {

constexpr double kTolerance = 1e-9;  // rounding of a few products of unit vectors

// z = z0 over [x0, x1] × [y0, y1] as two triangles, wound upwards.
TriangleMesh rectangle(double x0, double x1, double y0, double y1, double z0) {
  TriangleMesh mesh;
  mesh.vertices = {{x0, y0, z0}, {x1, y0, z0}, {x1, y1, z0}, {x0, y1, z0}};
  mesh.faces = {{0, 1, 2}, {0, 2, 3}};
  return mesh;
}

TEST(CameraView, TheCentreLooksAlongThePanTiltDirection) {
  for (const auto& [pan, tilt] : {std::pair{0.0, 45.0}, std::pair{30.0, 60.0}, std::pair{-120.0, 10.0},
                                  std::pair{15.0, 90.0}}) {
    const CameraPose pose{Vec3(0.3, 0.0, -0.3), pan, tilt};
    const CameraIntrinsics intrinsics{320, 240, 60.0};
    const raycast::Ray ray = pixel_ray(pose, intrinsics, 160.0, 120.0);
    EXPECT_LT((ray.direction - path::pan_tilt_direction_deg(pan, tilt)).norm(), kTolerance) << pan << " " << tilt;
    const CameraAxes axes = camera_axes(pose);
    EXPECT_NEAR(axes.right.dot(axes.forward), 0.0, kTolerance);
    EXPECT_NEAR(axes.down.dot(axes.forward), 0.0, kTolerance);
    EXPECT_NEAR(axes.down.norm(), 1.0, kTolerance);
    EXPECT_LE(axes.down.z(), 1e-12);  // down in the picture is never up in the world
  }
}

TEST(CameraView, APixelsRayHitsThePlaneWhereTheTargetEquationSays) {
  const CameraPose pose{Vec3(0.3, 0.0, -0.3), 10.0, 55.0};
  const CameraIntrinsics intrinsics{320, 240, 60.0};
  const Plane plane{-Vec3::UnitZ(), 1.5};  // z = -1.5
  const TriangleMesh mesh = rectangle(-5, 5, -5, 5, -1.5);
  const raycast::Bvh bvh(mesh);
  for (const auto& [x, y] : {std::pair{0.5, 0.5}, std::pair{160.0, 120.0}, std::pair{300.2, 17.9}}) {
    const raycast::Ray ray = pixel_ray(pose, intrinsics, x, y);
    const auto hit = bvh.first_hit(ray);
    ASSERT_TRUE(hit);
    const Vec3 expected = path::target_on_plane(plane, {ray.origin, ray.direction});
    EXPECT_LT((hit->point - expected).norm(), kTolerance);
    const auto back = project(pose, intrinsics, hit->point);
    ASSERT_TRUE(back);
    EXPECT_NEAR(back->x(), x, 1e-6);
    EXPECT_NEAR(back->y(), y, 1e-6);
  }
  EXPECT_FALSE(project(pose, intrinsics, Vec3(-5.0, 0.0, 0.0)));  // behind the camera
}

TEST(CameraView, ThePictureShowsTheSurfaceWhereItIsAndWaterElsewhere) {
  // Looking straight down at a 1 m square 1 m below: with a 90° field of view it fills
  // the middle half of the picture.
  const CameraPose pose{Vec3::Zero(), 0.0, 90.0};
  const CameraIntrinsics intrinsics{64, 64, 90.0};
  const TriangleMesh mesh = rectangle(-0.5, 0.5, -0.5, 0.5, -1.0);
  const raycast::Bvh bvh(mesh);
  const CameraImage image = render_camera(bvh, mesh, pose, intrinsics, -1.5, -0.5, 1);
  ASSERT_EQ(image.width, 64);
  ASSERT_EQ(image.rgb.size(), 64u * 64u * 3u);
  auto is_water = [&](int c, int r) {
    const std::uint8_t* px = &image.rgb[3 * (r * 64 + c)];
    return px[0] == kWaterRgb[0] && px[1] == kWaterRgb[1] && px[2] == kWaterRgb[2];
  };
  EXPECT_FALSE(is_water(32, 32));
  EXPECT_FALSE(is_water(17, 17));
  EXPECT_TRUE(is_water(14, 32));
  EXPECT_TRUE(is_water(32, 49));
  EXPECT_TRUE(is_water(0, 0));
  // Facing the camera squarely at mid height: the middle of the colour ramp, full light.
  const Vec3f mid = height_colour(-1.0, -1.5, -0.5);
  const std::uint8_t* centre = &image.rgb[3 * (32 * 64 + 32)];
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(centre[k], mid[k] * 255.0f, 1.0);
}

}  // namespace
}  // namespace aimpath::gui
