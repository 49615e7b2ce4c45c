// The camera picture off the drawing thread: the worker's picture is render_camera's for
// the same request, byte for byte; requests made while one renders are coalesced into the
// newest, which is always the one finally shown; a request never waits for a render.
#include "aimpath/gui/camera_worker.hpp"

#include <gtest/gtest.h>

namespace aimpath::gui {
namespace {

// A wavy bottom of 2·n² triangles 1.5 m below the camera.
std::shared_ptr<const SceneMesh> wavy_scene(int n) {
  auto scene = std::make_shared<SceneMesh>();
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = -1.0 + 2.0 * i / n, y = -1.0 + 2.0 * j / n;
      scene->mesh.vertices.emplace_back(x, y, -1.5 + 0.1 * std::sin(4.0 * x) * std::cos(3.0 * y));
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const std::uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      scene->mesh.faces.push_back({a, b, d});
      scene->mesh.faces.push_back({a, d, c});
    }
  scene->bvh = std::make_unique<raycast::Bvh>(scene->mesh);
  for (const Vec3& v : scene->mesh.vertices) scene->bounds.extend(v);
  return scene;
}

TEST(CameraWorker, ThePictureIsRenderCamerasForTheSameRequest) {
  const auto scene = wavy_scene(40);
  const CameraRequest request{scene, CameraPose{Vec3(0.1, 0.0, -0.2), 20.0, 70.0}, CameraIntrinsics{96, 72, 60.0}};
  CameraWorker worker(1);
  const std::uint64_t id = worker.request(request);
  worker.wait_idle();
  std::uint64_t seen = 0;
  const std::optional<CameraFrame> frame = worker.take_newer(seen);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->id, id);
  EXPECT_EQ(seen, id);
  const CameraImage direct = render_camera(*scene->bvh, scene->mesh, request.pose, request.intrinsics,
                                           scene->bounds.min().z(), scene->bounds.max().z(), 1);
  EXPECT_EQ(frame->image.rgb, direct.rgb);
  EXPECT_EQ(frame->request.pose.pan_deg, 20.0);
  EXPECT_FALSE(worker.take_newer(seen));  // nothing newer than what was taken

  // Without a scene: all water.
  worker.request({nullptr, request.pose, request.intrinsics});
  worker.wait_idle();
  const auto water = worker.take_newer(seen);
  ASSERT_TRUE(water);
  ASSERT_EQ(water->image.rgb.size(), 96u * 72u * 3u);
  for (std::size_t i = 0; i < water->image.rgb.size(); i += 3)
    ASSERT_TRUE(water->image.rgb[i] == kWaterRgb[0] && water->image.rgb[i + 1] == kWaterRgb[1] &&
                water->image.rgb[i + 2] == kWaterRgb[2]);
}

TEST(CameraWorker, RequestsWhileOneRendersAreCoalescedIntoTheNewest) {
  // A sweep of the pan as the arrow keys make it: many requests, each made at once; the
  // worker makes the newest waiting whenever it finishes one, and the last one is shown.
  const auto scene = wavy_scene(150);
  const CameraIntrinsics intrinsics{320, 240, 60.0};
  CameraWorker worker(1);
  const int kRequests = 200;
  std::uint64_t last = 0, seen = 0, previous_seen = 0;
  for (int k = 0; k < kRequests; ++k) {
    last = worker.request({scene, CameraPose{Vec3(0.0, 0.0, -0.2), -30.0 + 0.3 * k, 75.0}, intrinsics});
    if (worker.take_newer(seen)) {
      EXPECT_GT(seen, previous_seen);  // pictures only ever get newer
      previous_seen = seen;
    }
  }
  worker.wait_idle();
  EXPECT_TRUE(worker.idle());
  const auto frame = worker.take_newer(seen);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->id, last);
  EXPECT_DOUBLE_EQ(frame->request.pose.pan_deg, -30.0 + 0.3 * (kRequests - 1));
  const CameraImage direct = render_request(frame->request, 1);
  EXPECT_EQ(frame->image.rgb, direct.rgb);
  // A picture of 76,800 rays over 45,000 triangles takes far longer than posting a request:
  // almost all requests were replaced before they started.
  EXPECT_LT(worker.renders(), std::uint64_t(kRequests / 2));
  EXPECT_GE(worker.renders(), 1u);
}

}  // namespace
}  // namespace aimpath::gui
