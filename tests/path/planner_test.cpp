#include "aimpath/path/planner.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <random>

#include "aimpath/core/error.hpp"
#include "aimpath/surface/plane_fit.hpp"

namespace aimpath::path {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

using Height = std::function<double(double, double)>;

// A seabed z = height(x, y) sampled on a grid (with seeded Gaussian noise of sigma metres
// for the cloud) and meshed exactly (noise-free) over the same grid.
struct Seabed {
  PointCloud cloud;
  std::shared_ptr<const MeshSurface> mesh;
};

Seabed make_seabed(const Height& height, double sigma, std::uint64_t seed) {
  constexpr int kCells = 40;
  constexpr double kX0 = 0.0, kX1 = 2.0, kY0 = -1.0, kY1 = 1.0;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  Seabed bed;
  TriangleMesh mesh;
  for (int i = 0; i <= kCells; ++i) {
    for (int j = 0; j <= kCells; ++j) {
      const double x = kX0 + (kX1 - kX0) * i / kCells;
      const double y = kY0 + (kY1 - kY0) * j / kCells;
      mesh.vertices.emplace_back(x, y, height(x, y));
      bed.cloud.points.emplace_back(x, y, height(x, y) + noise(rng));
    }
  }
  bed.cloud.width = bed.cloud.points.size();
  const auto id = [](int i, int j) { return static_cast<std::uint32_t>(i * (kCells + 1) + j); };
  for (int i = 0; i < kCells; ++i) {
    for (int j = 0; j < kCells; ++j) {
      mesh.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  bed.mesh = make_mesh_surface(std::move(mesh));
  return bed;
}

// The camera 1.5 m above the bottom at the vehicle origin, looking at two seabed spots.
std::vector<Indication> two_indications(const Height& height) {
  const Vec3 camera(0.2, 0.0, 0.0);
  const Vec3 t1(0.6, -0.3, height(0.6, -0.3)), t2(1.5, 0.4, height(1.5, 0.4));
  return {{camera, t1 - camera}, {camera, t2 - camera}};
}

const Height kFlatBed = [](double x, double y) { return -1.5 + 0.05 * x - 0.02 * y; };
const Height kRoughBed = [](double x, double y) {
  return -1.5 + 0.08 * std::sin(3.0 * x) * std::cos(2.0 * y);
};

TEST(Planner, AutoPicksFlatOnANoisyPlaneAndSaysWhy) {
  const Seabed bed = make_seabed(kFlatBed, 0.003, 1);  // 3 mm noise, under the 10 mm limit
  PlanRequest request;
  request.mode = PlanMode::kAuto;
  request.indications = two_indications(kFlatBed);
  request.plane_fit = surface::fit_plane(bed.cloud);
  request.mesh = bed.mesh;
  request.step = 0.05;
  ASSERT_TRUE(request.plane_fit->flat);
  const PlanResult result = plan(request);
  EXPECT_EQ(result.mode, Mode::kFlat);
  EXPECT_FALSE(result.on_mesh);
  EXPECT_THAT(result.reason, StartsWith("plane fit flat: rms "));
  EXPECT_THAT(result.reason, HasSubstr("mm <= 10.0 mm"));
  EXPECT_EQ(result.trajectory.mode, Mode::kFlat);
  EXPECT_GT(result.trajectory.points.size(), 10u);
  // The fitted plane is within noise of the true one: targets within a few sigma.
  constexpr double kFitTolerance = 0.01;
  EXPECT_NEAR(result.trajectory.points.front().p.z(), kFlatBed(0.6, -0.3), kFitTolerance);
  EXPECT_EQ(result.quality.distance.size(), result.trajectory.points.size());
  EXPECT_LT(result.quality.max_distance, 1e-9);  // on its own plane
}

TEST(Planner, AutoPicksTransectOnARoughBottomAndSaysWhy) {
  const Seabed bed = make_seabed(kRoughBed, 0.003, 2);
  PlanRequest request;
  request.indications = two_indications(kRoughBed);
  request.plane_fit = surface::fit_plane(bed.cloud);
  request.mesh = bed.mesh;
  ASSERT_FALSE(request.plane_fit->flat);
  const PlanResult result = plan(request);
  EXPECT_EQ(result.mode, Mode::kTransect);
  EXPECT_TRUE(result.on_mesh);
  EXPECT_THAT(result.reason, StartsWith("not flat: rms "));
  EXPECT_THAT(result.reason, HasSubstr("mm > 10.0 mm"));
  // The transect's points lie on the mesh, which samples the rough bottom exactly at its
  // vertices; between them the mesh is a chord of the surface.
  ASSERT_GE(result.trajectory.points.size(), 2u);
  EXPECT_LT(result.quality.max_distance, 1e-9);
  EXPECT_NEAR(result.trajectory.points.back().p.z(), kRoughBed(1.5, 0.4), 1e-9);
}

TEST(Planner, AutoWithoutAMeshOnARoughBottomIsAnInputError) {
  const Seabed bed = make_seabed(kRoughBed, 0.003, 3);
  PlanRequest request;
  request.indications = two_indications(kRoughBed);
  request.plane_fit = surface::fit_plane(bed.cloud);
  try {
    plan(request);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("not flat"));
    EXPECT_THAT(e.what(), HasSubstr("no mesh"));
  }
}

TEST(Planner, TemplateOnTheMeshWithStandoffScoresZeroDistance) {
  const Seabed bed = make_seabed(kFlatBed, 0.0, 4);
  PlanRequest request;
  request.mode = PlanMode::kTemplate;
  request.indications = two_indications(kFlatBed);
  request.mesh = bed.mesh;
  request.template_curve = TemplateCurve::from_expression("0.05*sin(20*x)");
  request.standoff = 0.02;
  const PlanResult result = plan(request);
  EXPECT_EQ(result.mode, Mode::kTemplate);
  EXPECT_TRUE(result.on_mesh);
  EXPECT_EQ(result.reason, "requested");
  // Held 2 cm off the surface along −a, the quality (which allows for the standoff) is 0.
  constexpr double kQuality = 1e-9;
  EXPECT_LT(result.quality.max_distance, kQuality);
  EXPECT_LT(result.quality.max_angle_deg, 1e-6);
  const Vec3 up = -result.trajectory.points[0].a;
  EXPECT_GT(up.z(), 0.9);
  EXPECT_NEAR(result.trajectory.points[0].p.z(), kFlatBed(0.6, -0.3) + 0.02 * up.z(), 1e-9);
  // Step 0 means the default g.
  const auto& targets = result.trajectory.targets;
  ASSERT_EQ(targets.size(), 2u);
  const double length = (targets[1] - targets[0]).norm();
  EXPECT_EQ(result.trajectory.points.size(),
            static_cast<std::size_t>(std::lround(length / kDefaultTemplateStep)) + 1);
}

TEST(Planner, TemplateSkipsOffSurfacePointsWithAWarning) {
  const Seabed bed = make_seabed(kFlatBed, 0.0, 5);
  PlanRequest request;
  request.mode = PlanMode::kTemplate;
  request.indications = two_indications(kFlatBed);
  request.mesh = bed.mesh;
  // The bed spans y in [−1, 1]; a 1.5 m swing to the left leaves it in the middle.
  request.template_curve = TemplateCurve::from_expression("(x > 0.4 && x < 0.6) ? 1.5 : 0");
  request.step = 0.05;
  EXPECT_THROW(plan(request), ProcessingError);
  request.skip_off_surface = true;
  const PlanResult result = plan(request);
  ASSERT_FALSE(result.skipped.empty());
  ASSERT_EQ(result.warnings.size(), 1u);
  EXPECT_THAT(result.warnings[0], HasSubstr("left out"));
  EXPECT_THAT(result.warnings[0], HasSubstr("segment 1 point 9"));
}

TEST(Planner, TemplateOnThePlaneWhenThereIsNoMesh) {
  const Seabed bed = make_seabed(kFlatBed, 0.0, 6);
  PlanRequest request;
  request.mode = PlanMode::kTemplate;
  request.indications = two_indications(kFlatBed);
  request.plane_fit = surface::fit_plane(bed.cloud);
  request.template_curve = TemplateCurve::from_expression("0");
  const PlanResult result = plan(request);
  EXPECT_FALSE(result.on_mesh);
  EXPECT_FALSE(result.trajectory.points.front().triangle.has_value());
  EXPECT_LT(result.quality.max_distance, 1e-9);
}

TEST(Planner, MissingInputsAreInputErrors) {
  const Seabed bed = make_seabed(kFlatBed, 0.0, 7);
  PlanRequest request;
  request.indications = two_indications(kFlatBed);
  request.mode = PlanMode::kFlat;
  EXPECT_THROW(plan(request), InputError);  // no plane
  request.mode = PlanMode::kTransect;
  EXPECT_THROW(plan(request), InputError);  // no mesh
  request.mode = PlanMode::kTemplate;
  request.template_curve = TemplateCurve::from_expression("0");
  EXPECT_THROW(plan(request), InputError);  // neither
  request.mode = PlanMode::kAuto;
  EXPECT_THROW(plan(request), InputError);  // neither
  request.mesh = bed.mesh;
  EXPECT_EQ(plan(request).reason, "no plane fit given: transect on the mesh");
  request.step = -1.0;
  EXPECT_THROW(plan(request), InputError);
  request.step = 0.0;
  request.standoff = std::nan("");
  EXPECT_THROW(plan(request), InputError);
  request.standoff = 0.0;
  request.indications.clear();
  EXPECT_THROW(plan(request), InputError);
}

TEST(Planner, RayMissingTheMeshIsAProcessingErrorNamingTheTarget) {
  const Seabed bed = make_seabed(kFlatBed, 0.0, 8);
  PlanRequest request;
  request.mode = PlanMode::kTransect;
  request.mesh = bed.mesh;
  request.indications = two_indications(kFlatBed);
  request.indications[1].direction_V = Vec3(0, 0, 1);  // looking up
  try {
    plan(request);
    ADD_FAILURE() << "expected ProcessingError";
  } catch (const ProcessingError& e) {
    EXPECT_THAT(e.what(), HasSubstr("target 2"));
  }
}

TEST(Planner, ModeNames) {
  for (PlanMode m : {PlanMode::kFlat, PlanMode::kTransect, PlanMode::kTemplate, PlanMode::kAuto}) {
    EXPECT_EQ(plan_mode_from_string(to_string(m)), m);
  }
  EXPECT_FALSE(plan_mode_from_string("Flat").has_value());
}

}  // namespace
}  // namespace aimpath::path
