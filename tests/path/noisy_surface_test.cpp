// The planner on noisy scans: analytic scenes (a tilted plane, a sinusoidal
// seabed, a pipe on the seabed) sampled with seeded noise and outliers, meshed as the CLI
// does, planned in every mode and orientation, and the tool's approach axis and position
// compared with the exact geometry.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <utility>

#include "aimpath/path/planner.hpp"
#include "aimpath/scene/sampling.hpp"
#include "aimpath/scene/scene.hpp"
#include "aimpath/surface/mesher.hpp"

namespace aimpath::path {
namespace {

using ::testing::HasSubstr;

constexpr double kDeg = std::numbers::pi / 180.0;
// The scan and the goals: a good multibeam, σ = 5 mm at 1.2 cm spacing; approach axis
// within 3° of the true normal at the median and 10° at the worst; path RMS distance to
// the true surface at most σ, and at most 0.6 σ with smoothing.
constexpr double kSpacing = 0.012;
constexpr double kSigma = 0.005;
constexpr double kMedianGoalDeg = 3.0;
constexpr double kWorstGoalDeg = 10.0;
constexpr double kRmsGoal = kSigma;
constexpr double kSmoothedRmsGoal = 0.6 * kSigma;

scene::Scene tilted_plane() {
  scene::Scene s;
  s.z0 = -1.5;
  s.slope = Eigen::Vector2d(0.20, -0.10);  // 12.6° tilt
  return s;
}

scene::Scene sinusoid() {
  scene::Scene s;
  s.z0 = -1.5;
  s.waves = {{0.03, Eigen::Vector2d(2 * std::numbers::pi / 1.2, 0.0), 0.3},
             {0.02, Eigen::Vector2d(0.0, 2 * std::numbers::pi / 0.8), 1.1}};
  return s;
}

// A pipe of radius 0.15 m along y at x = 0.8 on a flat seabed, `buried` metres deep.
scene::Scene pipe_on_seabed(double buried) {
  scene::Scene s;
  s.z0 = -1.5;
  scene::Pipe pipe;
  pipe.heading = std::numbers::pi / 2;
  pipe.radius = 0.15;
  pipe.p_V_axis = Vec3(0.8, 0.0, s.z0 + pipe.radius - buried);
  s.pipe = pipe;
  return s;
}

struct Scan {
  scene::Scene scene;
  std::shared_ptr<const MeshSurface> mesh;
};

// Jittered top-down sampling of the region, meshed by the CLI's default (2.5D Delaunay).
Scan scan(const scene::Scene& sc, double sigma, double outliers, std::uint64_t seed,
          const MeshSurfaceOptions& options, double spacing = kSpacing) {
  scene::GridSampling g;
  g.spacing = spacing;
  g.noise = sigma;
  g.outlier_fraction = outliers;
  g.seed = seed;
  g.region = {0.3, 1.3, -0.5, 0.5};
  const PointCloud cloud = scene::sample_unorganized(sc, g);
  surface::MeshResult meshed = surface::build_mesh(cloud);
  return {sc, make_mesh_surface(std::move(meshed.mesh), options)};
}

MeshSurfaceOptions smoothing(bool on) {
  MeshSurfaceOptions o;
  o.normals.smooth_radius = on ? cloud::kSmoothAtNormalRadius : 0.0;
  return o;
}

// Camera rays from the vehicle origin to the exact surface at (x, y).
std::vector<Indication> aim(const scene::Scene& sc, std::initializer_list<Eigen::Vector2d> xy) {
  std::vector<Indication> out;
  const Vec3 camera(0.2, 0.0, 0.0);
  for (const auto& p : xy) {
    out.push_back({camera, Vec3(p.x(), p.y(), scene::surface_height(sc, p.x(), p.y())) - camera});
  }
  return out;
}

struct Errors {
  std::vector<double> angle_deg;  // ∠(−a, exact normal)
  std::vector<double> distance;   // to the exact surface, metres
  double median_deg = 0, worst_deg = 0, rms = 0, max_distance = 0;
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

// Errors over the trajectory's points that keep(p) accepts.
Errors errors(const scene::Scene& sc, const Trajectory& t,
              const std::function<bool(const Vec3&)>& keep = [](const Vec3&) { return true; }) {
  Errors e;
  double sum = 0.0;
  for (const auto& pt : t.points) {
    if (!keep(pt.p)) continue;
    const Vec3 n = scene::surface_normal(sc, pt.p.x(), pt.p.y());
    const Vec3 a = -pt.a;
    e.angle_deg.push_back(std::atan2(a.cross(n).norm(), a.dot(n)) / kDeg);
    const double d = scene::distance_to_surface(sc, pt.p);
    e.distance.push_back(d);
    sum += d * d;
    e.max_distance = std::max(e.max_distance, d);
  }
  e.median_deg = quantile(e.angle_deg, 0.5);
  e.worst_deg = quantile(e.angle_deg, 1.0);
  e.rms = e.distance.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(e.distance.size()));
  return e;
}

PlanResult plan_on(const Scan& s, PlanMode mode, std::optional<Orientation> orientation,
                   std::vector<Indication> indications) {
  PlanRequest r;
  r.mode = mode;
  r.mesh = s.mesh;
  r.indications = std::move(indications);
  if (orientation) r.orientation = *orientation;
  r.bridge_gaps = true;  // the mesher cuts long edges: at outliers and the pipe's flank
  if (mode == PlanMode::kTemplate) {
    r.template_curve = TemplateCurve::from_expression("0.1*sin(6*x)");
    r.step = 0.01;
    r.skip_off_surface = true;  // holes where the mesher cut an outlier's long edges
  }
  return plan(r);
}

// Points at least `margin` from the pipe's edge seen from above (|x − 0.8| = R), where the
// exact normal jumps from the seabed's to the pipe's flank and no approach axis is right.
std::function<bool(const Vec3&)> away_from_pipe_edge(double margin) {
  return [margin](const Vec3& p) { return std::abs(std::abs(p.x() - 0.8) - 0.15) >= margin; };
}

void expect_goals(const Errors& e, double rms_goal, const char* what) {
  SCOPED_TRACE(what);
  ASSERT_GT(e.angle_deg.size(), 30u);  // a real path, not a few points
  EXPECT_LT(e.median_deg, kMedianGoalDeg);
  EXPECT_LT(e.worst_deg, kWorstGoalDeg);
  EXPECT_LE(e.rms, rms_goal);
}

TEST(NoisySurface, SurfaceIsTheDefaultOrientation) {
  EXPECT_EQ(PlanRequest{}.orientation, Orientation::kSurface);
}

// That scan of a tilted plane and of a sinusoidal seabed, both plan modes on the mesh:
// the default (surface) orientation meets the approach goals with the vertices as measured
// (RMS ≤ σ) and smoothed (≤ 0.6 σ).
TEST(NoisySurface, TiltedPlaneAndSinusoidMeetTheGoalsInEveryMode) {
  for (const auto& [name, sc] : {std::pair{"tilted plane", tilted_plane()}, std::pair{"sinusoid", sinusoid()}}) {
    for (bool smooth : {false, true}) {
      const Scan s = scan(sc, kSigma, 0.0, 5, smoothing(smooth));
      for (PlanMode mode : {PlanMode::kTransect, PlanMode::kTemplate}) {
        const PlanResult r = plan_on(s, mode, std::nullopt, aim(sc, {{0.45, -0.3}, {1.15, 0.35}}));
        const std::string what = std::string(name) + (smooth ? " smoothed " : " raw ") +
                                 (mode == PlanMode::kTransect ? "transect" : "template");
        expect_goals(errors(sc, r.trajectory), smooth ? kSmoothedRmsGoal : kRmsGoal, what.c_str());
        EXPECT_TRUE(r.warnings.empty()) << what << ": " << (r.warnings.empty() ? "" : r.warnings[0]);
      }
    }
  }
}

// Outliers (1 %, ±0.1–0.5 m) leave holes where the mesher cuts their long edges; the
// normals and the smoothing ignore them (robust weights).
TEST(NoisySurface, SinusoidWithOutliersMeetsTheGoals) {
  const scene::Scene sc = sinusoid();
  const Scan s = scan(sc, kSigma, 0.01, 7, MeshSurfaceOptions{});
  const Scan smoothed = scan(sc, kSigma, 0.01, 7, smoothing(true));
  for (PlanMode mode : {PlanMode::kTransect, PlanMode::kTemplate}) {
    const auto ind = aim(sc, {{0.45, -0.3}, {1.15, 0.35}});
    expect_goals(errors(sc, plan_on(s, mode, std::nullopt, ind).trajectory), kRmsGoal, "raw");
    expect_goals(errors(sc, plan_on(smoothed, mode, std::nullopt, ind).trajectory), kSmoothedRmsGoal,
                 "smoothed");
  }
}

// The paper's face normals and the mesh's vertex normals on the same scan: the noise's
// normals (median errors of 30–34° and 12–13° on this scan). The positions are the same
// mesh's.
TEST(NoisySurface, FaceAndSmoothOrientationsFollowTheNoise) {
  const scene::Scene sc = sinusoid();
  const Scan s = scan(sc, kSigma, 0.0, 5, smoothing(false));
  for (PlanMode mode : {PlanMode::kTransect, PlanMode::kTemplate}) {
    const auto ind = aim(sc, {{0.45, -0.3}, {1.15, 0.35}});
    const Errors surface = errors(sc, plan_on(s, mode, Orientation::kSurface, ind).trajectory);
    const Errors face = errors(sc, plan_on(s, mode, Orientation::kFace, ind).trajectory);
    const Errors smooth = errors(sc, plan_on(s, mode, Orientation::kSmooth, ind).trajectory);
    EXPECT_GT(face.median_deg, 20.0);    // measured 30–34°
    EXPECT_GT(face.worst_deg, 60.0);     // measured 81°
    EXPECT_GT(smooth.median_deg, 8.0);   // measured 12–13°
    EXPECT_GT(smooth.worst_deg, kWorstGoalDeg);
    EXPECT_LT(surface.median_deg, kMedianGoalDeg);
    EXPECT_DOUBLE_EQ(face.rms, surface.rms);  // orientation does not move the path
  }
}

// A pipe on the seabed, crossed by a transect. Away from the pipe's edge (the exact normal
// jumps there) the goals hold, on the seabed and on the pipe's curved top alike.
TEST(NoisySurface, PipeOnSeabedMeetsTheGoalsAwayFromItsEdge) {
  const scene::Scene sc = pipe_on_seabed(0.02);
  for (bool smooth : {false, true}) {
    const Scan s = scan(sc, kSigma, 0.0, 6, smoothing(smooth));
    const PlanResult r = plan_on(s, PlanMode::kTransect, std::nullopt, aim(sc, {{0.35, 0.1}, {1.25, 0.1}}));
    // 1 cm: under one point spacing from the edge
    const Errors e = errors(sc, r.trajectory, away_from_pipe_edge(0.01));
    expect_goals(e, smooth ? kSmoothedRmsGoal : kRmsGoal, smooth ? "smoothed" : "raw");
  }
}

// Where a half-buried pipe meets the seabed (a 90° concave corner) the normals' robust
// weights and the edge refit keep each side to itself: the path does not cut the corner.
TEST(NoisySurface, PipeMeetsSeabedCornerStaysSharp) {
  const scene::Scene sc = pipe_on_seabed(0.15);
  for (bool smooth : {false, true}) {
    const Scan s = scan(sc, kSigma, 0.0, 6, smoothing(smooth));
    EXPECT_GT(s.mesh->accuracy.edge_vertices, 0u);  // the edge refit ran at the corner
    const PlanResult r = plan_on(s, PlanMode::kTransect, std::nullopt, aim(sc, {{0.35, 0.1}, {1.25, 0.1}}));
    const Errors corner = errors(sc, r.trajectory, [](const Vec3& p) {
      return std::abs(std::abs(p.x() - 0.8) - 0.15) < 0.02;
    });
    ASSERT_GE(corner.distance.size(), 10u);
    // A rounded corner of radius ρ (a plain smoothing over the 6 cm radius) would leave the
    // path (√2 − 1) ρ ≈ 25 mm off; measured 6 mm raw (the noise), 3.6 mm smoothed.
    EXPECT_LT(corner.max_distance, (smooth ? 1.0 : 1.6) * 2 * kSigma);
    EXPECT_LE(corner.rms, smooth ? kSmoothedRmsGoal : kRmsGoal);
    // from 1 cm off the corner the approach axis is each side's own
    const Errors near = errors(sc, r.trajectory, [](const Vec3& p) {
      const double d = std::abs(std::abs(p.x() - 0.8) - 0.15);
      return d >= 0.01 && d < 0.06;
    });
    EXPECT_LT(near.worst_deg, kWorstGoalDeg);
  }
}

// The accuracy report predicts what the exact geometry measures.
TEST(NoisySurface, AccuracyReportPredictsTheErrors) {
  const scene::Scene sc = sinusoid();
  for (bool smooth : {false, true}) {
    const Scan s = scan(sc, kSigma, 0.0, 8, smoothing(smooth));
    const PlanResult r = plan_on(s, PlanMode::kTransect, std::nullopt, aim(sc, {{0.45, -0.3}, {1.15, 0.35}}));
    const QualityReport& q = r.quality;
    ASSERT_TRUE(q.has_accuracy);
    ASSERT_EQ(q.noise.size(), r.trajectory.points.size());
    EXPECT_NEAR(q.noise_median, kSigma, 0.2 * kSigma);  // 20 %: the estimate's spread
    const Errors e = errors(sc, r.trajectory);
    double angle_ms = 0.0;
    for (double a : e.angle_deg) angle_ms += a * a;
    const double angle_rms = std::sqrt(angle_ms / static_cast<double>(e.angle_deg.size()));
    // within a factor 1.5 either way: a few hundred correlated points
    EXPECT_GT(q.angle_sigma_rms_deg, angle_rms / 1.5);
    EXPECT_LT(q.angle_sigma_rms_deg, angle_rms * 1.5);
    // positions: the vertices' σ; the path between raw vertices averages their independent
    // errors (measured 0.8×), smoothed ones are correlated (measured 1.0×)
    EXPECT_GT(q.position_sigma_rms, e.rms / 1.5);
    EXPECT_LT(q.position_sigma_rms, e.rms * 1.5);
    EXPECT_GE(s.mesh->accuracy.radius, cloud::kDefaultToolRadius);
    EXPECT_TRUE(s.mesh->accuracy.automatic_radius);
  }
  // Face orientation: no approach-accuracy claim.
  const Scan s = scan(sc, kSigma, 0.0, 8, smoothing(false));
  EXPECT_FALSE(plan_on(s, PlanMode::kTransect, Orientation::kFace, aim(sc, {{0.45, -0.3}, {1.15, 0.35}}))
                   .quality.has_accuracy);
}

TEST(NoisySurface, TooNoisyScanWarns) {
  const scene::Scene sc = tilted_plane();
  const Scan s = scan(sc, 0.05, 0.0, 9, smoothing(false));  // 5 cm noise at 1.2 cm
  const PlanResult r = plan_on(s, PlanMode::kTransect, std::nullopt, aim(sc, {{0.45, -0.3}, {1.15, 0.35}}));
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_THAT(r.warnings[0], HasSubstr("too noisy for the tool"));
  EXPECT_GT(s.mesh->accuracy.needed_radius, s.mesh->accuracy.radius);  // capped at 4 tool radii
  EXPECT_GT(r.quality.angle_sigma_rms_deg, kAccuracyWarnAngleDeg);      // measured 6°
}

TEST(NoisySurface, TooSparseScanWarns) {
  const scene::Scene sc = tilted_plane();
  const Scan s = scan(sc, kSigma, 0.0, 10, smoothing(false), 0.08);  // 8 cm > the 5 cm tool
  const PlanResult r = plan_on(s, PlanMode::kTransect, std::nullopt, aim(sc, {{0.45, -0.3}, {1.15, 0.35}}));
  bool sparse = false;
  for (const auto& w : r.warnings) sparse = sparse || w.find("too sparse for the tool") != std::string::npos;
  EXPECT_TRUE(sparse);
}

// Without estimated normals, surface is the mesh's vertex normals (smooth).
TEST(NoisySurface, WithoutEstimatedNormalsSurfaceIsSmooth) {
  const scene::Scene sc = sinusoid();
  MeshSurfaceOptions o;
  o.estimate_normals = false;
  const Scan s = scan(sc, kSigma, 0.0, 5, o);
  EXPECT_TRUE(s.mesh->surface_normals.empty());
  const auto ind = aim(sc, {{0.45, -0.3}, {1.15, 0.35}});
  const PlanResult a = plan_on(s, PlanMode::kTransect, Orientation::kSurface, ind);
  const PlanResult b = plan_on(s, PlanMode::kTransect, Orientation::kSmooth, ind);
  ASSERT_EQ(a.trajectory.points.size(), b.trajectory.points.size());
  for (std::size_t i = 0; i < a.trajectory.points.size(); ++i) {
    EXPECT_EQ(a.trajectory.points[i].a, b.trajectory.points[i].a);
  }
  EXPECT_FALSE(a.quality.has_accuracy);
}

}  // namespace
}  // namespace aimpath::path
