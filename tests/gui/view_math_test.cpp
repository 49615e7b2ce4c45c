// The 3D view's matrices: the target projects to the viewport's centre, points to the
// right of the view land to the right, presets frame the scene.
#include "aimpath/gui/view_math.hpp"

#include <gtest/gtest.h>

namespace aimpath::gui {
namespace {

TEST(ViewMath, TheTargetIsAtTheCentreAndRightIsRight) {
  OrbitView view;
  view.target_V = Vec3(1.0, 0.5, -1.4);
  view.distance = 2.0;
  view.yaw_deg = 0.0;   // looking along +x
  view.pitch_deg = 30.0;
  const ViewMatrices m = view_matrices(view, 900.0 / 800.0, 1.0);
  const auto centre = project_to_pixel(m, view.target_V, 900, 800);
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x(), 450.0, 1e-9);
  EXPECT_NEAR(centre->y(), 400.0, 1e-9);
  const auto right = project_to_pixel(m, view.target_V - 0.1 * Vec3::UnitY(), 900, 800);  // -y is right
  ASSERT_TRUE(right);
  EXPECT_GT(right->x(), 450.0);
  const auto up = project_to_pixel(m, view.target_V + 0.1 * Vec3::UnitZ(), 900, 800);
  ASSERT_TRUE(up);
  EXPECT_LT(up->y(), 400.0);
  EXPECT_FALSE(project_to_pixel(m, eye_position(view) - Vec3::UnitX(), 900, 800));  // behind
  EXPECT_NEAR((eye_position(view) - view.target_V).norm(), 2.0, 1e-12);
}

TEST(ViewMath, PresetsFrameTheSceneAndTheCameraPresetLooksAlongTheCamera) {
  Eigen::AlignedBox3d box(Vec3(0.0, -1.0, -1.6), Vec3(2.0, 1.0, -1.2));
  const ViewMatrices top = view_matrices(preset_view(ViewPreset::kTop, box, Vec3::Zero(), 0, 0), 1.0, 1.5);
  for (const Vec3& corner : {box.min(), box.max()}) {
    const auto p = project_to_pixel(top, corner, 800, 800);
    ASSERT_TRUE(p);
    EXPECT_GT(p->x(), 0.0);
    EXPECT_LT(p->x(), 800.0);
    EXPECT_GT(p->y(), 0.0);
    EXPECT_LT(p->y(), 800.0);
  }
  const OrbitView cam = preset_view(ViewPreset::kFromCamera, box, Vec3(0.3, 0, -0.3), 10.0, 50.0);
  EXPECT_LT((eye_position(cam) - Vec3(0.3, 0, -0.3)).norm(), 1e-9);
}

TEST(ViewMath, OrbitPanAndZoom) {
  OrbitView view;
  const Vec3 target = view.target_V;
  orbit(view, 100.0, 1000.0);
  EXPECT_LE(view.pitch_deg, 89.5);
  zoom(view, 0.5);
  EXPECT_NEAR(view.distance, 1.5, 1e-12);
  pan(view, 10.0, 0.0, 800);
  EXPECT_GT((view.target_V - target).norm(), 0.0);
  EXPECT_NEAR(view.target_V.z(), target.z(), 1e-12);  // a horizontal drag stays level
}

}  // namespace
}  // namespace aimpath::gui
