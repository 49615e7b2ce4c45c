#include "aimpath/path/surface_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/path/targets.hpp"
#include "aimpath/path/transect.hpp"
#include "aimpath/surface/mesher.hpp"
#include "mesh_builders.hpp"

namespace aimpath::path {
namespace {

using testing::CylinderSpec;
using testing::GridSpec;

// Normals are built from exact grid or trigonometric coordinates: rounding only.
constexpr double kNormalTol = 1e-12;

TEST(MeshSurface, OrientsAClockwiseSheetUpwards) {
  GridSpec g;
  g.clockwise = true;
  const auto surface = make_mesh_surface(testing::grid_mesh(g, [](double x, double) { return 0.5 * x; }));
  const Vec3 expected = Vec3(-0.5, 0.0, 1.0).normalized();
  ASSERT_EQ(surface->face_normals.size(), surface->mesh.num_faces());
  EXPECT_EQ(surface->faces_flipped, surface->mesh.num_faces());
  for (const Vec3& n : surface->face_normals) EXPECT_LT((n - expected).norm(), kNormalTol);
  for (const Vec3& n : surface->mesh.vertex_normals) EXPECT_LT((n - expected).norm(), kNormalTol);
}

TEST(MeshSurface, OrientsAClosedPipeOutwards) {
  CylinderSpec c;
  c.inward = true;
  const auto surface = make_mesh_surface(testing::cylinder_mesh(c));
  EXPECT_EQ(surface->faces_flipped, surface->mesh.num_faces());
  for (std::size_t f = 0; f < surface->mesh.num_faces(); ++f) {
    Vec3 centroid = Vec3::Zero();
    for (auto v : surface->mesh.faces[f]) centroid += surface->mesh.vertices[v] / 3.0;
    const Vec3 from_axis = centroid - Vec3(c.x, centroid.y(), c.z);
    const bool cap = std::abs(std::abs(surface->face_normals[f].y()) - 1.0) < kNormalTol;
    const Vec3 out = cap ? Vec3(0.0, centroid.y() > 0 ? 1.0 : -1.0, 0.0) : from_axis;
    EXPECT_GT(surface->face_normals[f].dot(out), 0.0) << "face " << f;
  }
}

TEST(MeshSurface, MixedWindingIsMadeConsistent) {
  TriangleMesh mesh = testing::grid_mesh(GridSpec{}, [](double, double) { return 0.0; });
  for (std::size_t f = 0; f < mesh.faces.size(); f += 3) std::swap(mesh.faces[f][1], mesh.faces[f][2]);
  const auto surface = make_mesh_surface(mesh);
  for (const Vec3& n : surface->face_normals) EXPECT_LT((n - Vec3::UnitZ()).norm(), kNormalTol);
}

TEST(MeshSurface, WeldsAndDropsDegenerateFaces) {
  TriangleMesh mesh;
  // two triangles of a square with their own copies of the shared vertices
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 2, 2}};
  mesh.faces = {{0, 1, 2}, {3, 4, 5}, {0, 1, 1}, {0, 3, 4}, {6, 6, 6}};
  const auto surface = make_mesh_surface(mesh);
  EXPECT_EQ(surface->mesh.num_faces(), 2u);
  EXPECT_EQ(surface->mesh.num_vertices(), 4u);  // welded, unused vertex dropped
  EXPECT_EQ(surface->faces_dropped, 3u);
  // the welded edge links the two faces
  int links = 0;
  for (const auto& nb : surface->topology.neighbour) {
    for (auto g : nb) links += g != surface::kNoFace;
  }
  EXPECT_EQ(links, 2);
}

TEST(MeshSurface, RejectsBadInput) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.faces = {{0, 1, 3}};
  EXPECT_THROW(make_mesh_surface(mesh), InputError);
  mesh.faces = {{0, 1, 1}};
  EXPECT_THROW(make_mesh_surface(mesh), InputError);
  mesh.faces.clear();
  EXPECT_THROW(make_mesh_surface(mesh), InputError);
  mesh.vertices[2] = Vec3(0.0, NAN, 0.0);
  mesh.faces = {{0, 1, 2}};
  EXPECT_THROW(make_mesh_surface(mesh), InputError);
}

TEST(MeshSurface, TopmostAndBottommostOnAPipe) {
  CylinderSpec c;
  c.around = 64;
  const auto surface = make_mesh_surface(testing::cylinder_mesh(c));
  // facets lie inside the circle by at most r(1 − cos(π/around))
  const double sagitta = c.radius * (1.0 - std::cos(std::numbers::pi / c.around));
  for (double x : {-0.4, -0.1, 0.0, 0.25}) {
    const auto top = topmost_hit(*surface, x, 0.1);
    const auto bottom = bottommost_hit(*surface, x, 0.1);
    ASSERT_TRUE(top && bottom) << x;
    const double h = std::sqrt(c.radius * c.radius - x * x);
    // radially at most the sagitta, vertically that over the normal's z = h / r
    const double tol = sagitta * c.radius / h + 1e-12;
    EXPECT_NEAR(top->point.z(), c.z + h, tol);
    EXPECT_NEAR(bottom->point.z(), c.z - h, tol);
    EXPECT_GT(surface->face_normals[top->triangle].z(), 0.0);
    EXPECT_LT(surface->face_normals[bottom->triangle].z(), 0.0);
  }
  EXPECT_FALSE(topmost_hit(*surface, 0.6, 0.0));
  EXPECT_FALSE(topmost_hit(*surface, 0.0, 1.6));
  EXPECT_FALSE(topmost_hit(*surface, NAN, 0.0));
}

// topmost_hit/bottommost_hit go through the vertical grid; the BVH gives the same hit for
// the same ray, bit for bit, on a pipe lying on a seabed (two surfaces over the pipe).
TEST(MeshSurface, VerticalHitsEqualTheBvhs) {
  CylinderSpec c;
  c.around = 48;
  GridSpec g;
  g.x0 = g.y0 = -1.2;
  g.x1 = g.y1 = 1.2;
  g.nx = g.ny = 30;
  const auto surface = make_mesh_surface(testing::concatenate(
      testing::grid_mesh(g, [](double x, double y) { return -0.5 + 0.05 * std::sin(3 * x + y); }),
      testing::cylinder_mesh(c)));
  const double above = surface->bounds.max().z() + 1.0 + surface->bounds.sizes().maxCoeff();
  int hits = 0;
  for (int i = 0; i <= 60; ++i) {
    for (int j = 0; j <= 60; ++j) {
      const double x = -1.2 + 0.04 * i, y = -1.2 + 0.04 * j;
      raycast::Ray ray;
      ray.origin = Vec3(x, y, above);
      ray.direction = -Vec3::UnitZ();
      const auto expected = surface->bvh.first_hit(ray);
      const auto got = topmost_hit(*surface, x, y);
      ASSERT_EQ(got.has_value(), expected.has_value()) << x << ", " << y;
      if (!got) continue;
      ++hits;
      EXPECT_EQ(got->triangle, expected->triangle);
      EXPECT_EQ(got->point, expected->point);
    }
  }
  EXPECT_GT(hits, 1000);
}

TEST(MeshSurface, SmoothNormalInterpolatesVertexNormals) {
  CylinderSpec c;
  c.closed = false;
  const auto surface = make_mesh_surface(testing::cylinder_mesh(c));
  const auto hit = topmost_hit(*surface, 0.1, 0.2);
  ASSERT_TRUE(hit);
  const Vec3 face = outward_normal(*surface, *hit, Orientation::kFace);
  const Vec3 smooth = outward_normal(*surface, *hit, Orientation::kSmooth);
  const Vec3 smooth_p = outward_normal(*surface, hit->triangle, hit->point, Orientation::kSmooth);
  EXPECT_LT((face - surface->face_normals[hit->triangle]).norm(), kNormalTol);
  EXPECT_NEAR(smooth.norm(), 1.0, kNormalTol);
  EXPECT_LT((smooth - smooth_p).norm(), 1e-9);
  // smooth follows the circle: closer to the radial direction than the facet normal
  const Vec3 radial = Vec3(hit->point.x() - c.x, 0.0, hit->point.z() - c.z).normalized();
  EXPECT_LT((smooth - radial).norm(), (face - radial).norm() + 1e-12);
  EXPECT_LT((smooth - radial).norm(), 0.02);  // ~ facet angle / 2 · (1 − weight) at most
}


// ---- Surfaces without measurable noise are used as measured ----

const std::filesystem::path kReal = AIMPATH_REAL_DATA;

// A downward camera ray above (x, y).
Indication down_at(double x, double y, double z = 5.0) { return {Vec3(x, y, z), -Vec3::UnitZ()}; }

// MeshLab's cube (tests/data/real/cube.ply): 24 vertices (4 per face, unwelded), 12 faces,
// the cube [-1, 1]³. Its top face is z = 1 exactly.
TEST(MeshSurfaceNoiseFree, CubeKeepsItsFacesAndSharpEdges) {
  const TriangleMesh cube = io::read_mesh(kReal / "cube.ply").mesh;
  for (const double smooth_radius : {cloud::kSmoothAtNormalRadius, 0.0}) {
    MeshSurfaceOptions options = mesh_surface_options_for(Orientation::kSurface);
    options.normals.smooth_radius = smooth_radius;
    const auto surface = make_mesh_surface(cube, options);
    EXPECT_TRUE(surface->noise_free);
    EXPECT_EQ(surface->accuracy.flatness, 0.0);
    EXPECT_TRUE(surface->measured_vertices.empty());
    EXPECT_EQ(surface->mesh.num_vertices(), 8u);
    for (const Vec3& v : surface->mesh.vertices) EXPECT_EQ(v.cwiseAbs(), Vec3::Ones());  // not moved
    // straight down onto the top face, also a hair from its edges: the top, exactly +z
    for (const auto& [x, y] : {std::pair{0.3, -0.2}, std::pair{0.999, 0.0}, std::pair{-0.999, 0.999}}) {
      const raycast::Hit hit = target_on_mesh(*surface, down_at(x, y));
      EXPECT_EQ(hit.point.z(), 1.0);
      EXPECT_LT((outward_normal(*surface, hit, Orientation::kSurface) - Vec3::UnitZ()).norm(), kNormalTol);
    }
    // a side face seen along −x, near the top edge: exactly +x
    const raycast::Hit side = target_on_mesh(*surface, {Vec3(5.0, 0.2, 0.999), -Vec3::UnitX()});
    EXPECT_LT((outward_normal(*surface, side, Orientation::kSurface) - Vec3::UnitX()).norm(), kNormalTol);
  }
}

// A tilted plane sampled on a grid, exact but for rounding: used as measured, its normal
// everywhere the plane's.
TEST(MeshSurfaceNoiseFree, CleanPlaneIsUsedAsMeasured) {
  GridSpec g;
  g.nx = g.ny = 40;
  const TriangleMesh plane = testing::grid_mesh(g, [](double x, double y) { return -2.0 + 0.3 * x - 0.2 * y; });
  const auto surface = make_mesh_surface(plane, mesh_surface_options_for(Orientation::kSurface));
  EXPECT_TRUE(surface->noise_free);
  EXPECT_LT(surface->accuracy.flatness, 1e-9);
  EXPECT_TRUE(surface->measured_vertices.empty());
  // the same vertices (numbered as the faces first use them), unmoved
  const auto sorted = [](std::vector<Vec3> v) {
    std::sort(v.begin(), v.end(), [](const Vec3& a, const Vec3& b) {
      return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
    });
    return v;
  };
  EXPECT_EQ(sorted(surface->mesh.vertices), sorted(plane.vertices));
  const Vec3 n = Vec3(-0.3, 0.2, 1.0).normalized();
  for (std::uint32_t f = 0; f < surface->mesh.num_faces(); f += 7) {
    const Face& face = surface->mesh.faces[f];
    const Vec3 c = (surface->mesh.vertices[face[0]] + surface->mesh.vertices[face[1]] + surface->mesh.vertices[face[2]]) / 3.0;
    EXPECT_LT((outward_normal(*surface, f, c, Orientation::kSurface) - n).norm(), 1e-9);
  }
}

// The same grid with seeded noise of 2 % of its spacing: measurable, so smoothed as before.
TEST(MeshSurfaceNoiseFree, NoisySheetIsStillSmoothed) {
  GridSpec g;
  g.nx = g.ny = 40;
  TriangleMesh sheet = testing::grid_mesh(g, [](double, double) { return -2.0; });
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.02 / 40.0);
  for (Vec3& v : sheet.vertices) v.z() += noise(rng);
  EXPECT_GT(mesh_flatness(sheet), 10.0 * kNoiseFreeFlatness);
  const auto surface = make_mesh_surface(sheet, mesh_surface_options_for(Orientation::kSurface));
  EXPECT_FALSE(surface->noise_free);
  EXPECT_TRUE(surface->corner_normals.empty());
  EXPECT_FALSE(surface->measured_vertices.empty());
  EXPECT_FALSE(surface->surface_normals.empty());
  // the judgement can be turned off, and is of the mesh only: off, a clean plane is
  // smoothed as the options say
  MeshSurfaceOptions options = mesh_surface_options_for(Orientation::kSurface);
  options.noise_free_as_measured = false;
  const auto clean = make_mesh_surface(testing::grid_mesh(g, [](double, double) { return -2.0; }), options);
  EXPECT_FALSE(clean->noise_free);
  EXPECT_FALSE(clean->surface_normals.empty());
}

// A noisy sheet tilted 40°: smoothing moves its vertices along the normals, so its border
// moves sideways against the one measured. Every vertical ray that hits the measured mesh
// (brute force over the measured vertices) finds a target on the model, at the hit's face
// and barycentrics; some of them need the measured mesh to (the model alone misses).
TEST(MeshSurfaceNoiseFree, RayThatHitsTheScanHitsTheModel) {
  GridSpec g;
  g.nx = g.ny = 30;
  const double slope = std::tan(40.0 * std::numbers::pi / 180.0);
  TriangleMesh sheet = testing::grid_mesh(g, [&](double x, double) { return -2.0 + slope * x; });
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.1 / 30.0);
  for (Vec3& v : sheet.vertices) v.z() += noise(rng);
  MeshSurfaceOptions options = mesh_surface_options_for(Orientation::kSurface);
  options.normals.radius = 0.12;
  const auto surface = make_mesh_surface(sheet, options);
  ASSERT_FALSE(surface->measured_vertices.empty());
  ASSERT_TRUE(surface->measured_bvh());
  TriangleMesh measured = surface->mesh;
  measured.vertices = surface->measured_vertices;
  int hits = 0, needed_measured = 0;
  for (int k = 0; k <= 400; ++k) {
    for (const double y : {0.013, 0.5, 0.987}) {
      const double x = (k < 200 ? -0.01 + 0.02 * k / 200.0 : 0.99 + 0.02 * (k - 200) / 200.0);  // across x = 0 and 1
      raycast::Ray ray;
      ray.origin = Vec3(x, y, 5.0);
      ray.direction = -Vec3::UnitZ();
      const auto truth = raycast::first_hit_brute_force(measured, ray);
      if (!truth) continue;
      ++hits;
      if (!surface->bvh.first_hit(ray)) ++needed_measured;
      const raycast::Hit hit = target_on_mesh(*surface, down_at(x, y));
      const Face& f = surface->mesh.faces[hit.triangle];
      const Vec3 on_model = hit.w() * surface->mesh.vertices[f[0]] + hit.u * surface->mesh.vertices[f[1]] +
                            hit.v * surface->mesh.vertices[f[2]];
      EXPECT_LT((hit.point - on_model).norm(), 1e-12);
    }
  }
  EXPECT_GT(hits, 100);
  EXPECT_GT(needed_measured, 0);
}

// A miss names the surface it tried.
TEST(MeshSurfaceNoiseFree, MissSaysWhichSurface) {
  const TriangleMesh cube = io::read_mesh(kReal / "cube.ply").mesh;
  const auto surface = make_mesh_surface(cube, mesh_surface_options_for(Orientation::kSurface));
  try {
    (void)target_on_mesh(*surface, down_at(3.0, 0.0), 1);
    FAIL() << "a ray beside the cube hit it";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("target 2: ray misses the mesh as measured (12 faces"), std::string::npos)
        << e.what();
  }
  try {
    require_targets_hit(surface->bvh, std::vector<Indication>{down_at(0.0, 0.0), down_at(0.0, 3.0)}, "the cube");
    FAIL() << "a ray beside the cube hit it";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("target 2: ray misses the cube"), std::string::npos) << e.what();
  }
}

// The model made only along a transect (model_region from transect_region, as `plan`
// makes it) is, at every vertex in the region, the model made everywhere, bit for bit
// (cloud::NormalOptions::region: the fits a vertex depends on are made wherever they lie);
// the transect planned on it is the same trajectory, point for point, on faces of the
// region; its tree (the measured one refitted, not built again) answers rays as the brute
// force over the smoothed mesh; outside the region the vertices are as measured. The
// scan: 3 mm noise on 1.7 cm cells, waves and a ridge (an edge: refits), 29k faces.
TEST(MeshSurfaceRegion, TransectModelIsTheModelMadeEverywhereNearThePath) {
  GridSpec g;
  g.x0 = g.y0 = -1.0;
  g.x1 = g.y1 = 1.0;
  g.nx = g.ny = 120;
  TriangleMesh sheet = testing::grid_mesh(g, [](double x, double y) {
    return -2.0 + 0.03 * std::sin(5.0 * x) + 0.02 * std::cos(7.0 * y) - 0.4 * std::abs(x - 0.1);
  });
  std::mt19937 rng(21);
  std::normal_distribution<double> noise(0.0, 0.003);
  for (Vec3& v : sheet.vertices) v.z() += noise(rng);
  const std::vector<Indication> targets = {down_at(-0.6, -0.3), down_at(0.5, 0.4)};
  const MeshSurfaceOptions everywhere = mesh_surface_options_for(Orientation::kSurface);
  MeshSurfaceOptions local = everywhere;
  local.model_region = [&](const raycast::Bvh& measured) { return transect_region(measured, targets); };
  const auto a = make_mesh_surface(sheet, everywhere), b = make_mesh_surface(sheet, local);
  ASSERT_FALSE(a->model_region);
  ASSERT_TRUE(b->model_region);
  ASSERT_FALSE(b->noise_free);
  ASSERT_EQ(a->mesh.faces, b->mesh.faces);
  ASSERT_EQ(a->measured_vertices, b->measured_vertices);
  ASSERT_EQ(a->accuracy.radius, b->accuracy.radius);
  std::size_t inside = 0, moved = 0;
  for (std::size_t v = 0; v < b->mesh.vertices.size(); ++v) {
    if (b->model_region->contains(b->measured_vertices[v])) {
      ++inside;
      ASSERT_EQ(a->mesh.vertices[v], b->mesh.vertices[v]) << v;
      ASSERT_EQ(a->surface_normals[v], b->surface_normals[v]) << v;
      ASSERT_EQ(a->accuracy.noise[v], b->accuracy.noise[v]) << v;
      ASSERT_EQ(a->accuracy.position_sigma[v], b->accuracy.position_sigma[v]) << v;
      ASSERT_EQ(a->accuracy.angle_sigma_rad[v], b->accuracy.angle_sigma_rad[v]) << v;
      moved += b->mesh.vertices[v] != b->measured_vertices[v];
    } else {
      ASSERT_EQ(b->mesh.vertices[v], b->measured_vertices[v]) << v;
      ASSERT_NEAR(b->surface_normals[v].norm(), 1.0, 1e-12) << v;
    }
  }
  EXPECT_GT(inside, 1000u);
  EXPECT_LT(inside, b->mesh.vertices.size() / 2);
  EXPECT_GT(moved, inside / 2);

  // the transect: the same points on both models, on faces of the region
  TransectOptions transect;
  transect.orientation = Orientation::kSurface;
  const Trajectory ta = plan_transect(*a, targets_on_mesh(*a, targets), transect);
  const Trajectory tb = plan_transect(*b, targets_on_mesh(*b, targets), transect);
  ASSERT_GT(ta.points.size(), 50u);
  ASSERT_EQ(ta.points.size(), tb.points.size());
  for (std::size_t k = 0; k < ta.points.size(); ++k) {
    ASSERT_EQ(ta.points[k].p, tb.points[k].p) << k;
    ASSERT_EQ(ta.points[k].a, tb.points[k].a) << k;
    ASSERT_EQ(ta.points[k].n, tb.points[k].n) << k;
    ASSERT_EQ(ta.points[k].triangle, tb.points[k].triangle) << k;
    ASSERT_TRUE(tb.points[k].triangle && modelled(*b, *tb.points[k].triangle)) << k;
  }
  // a face far from the line between the targets is not of the region
  const auto far = target_on_mesh(*b, down_at(0.8, -0.8));
  EXPECT_FALSE(modelled(*b, far.triangle));
  EXPECT_TRUE(modelled(*a, far.triangle));

  // the refitted tree against the brute force over the smoothed mesh: vertical rays over
  // the region and beyond, and oblique ones
  std::uniform_real_distribution<double> unit(-1.1, 1.1);
  int hits = 0;
  for (int k = 0; k < 600; ++k) {
    raycast::Ray ray;
    ray.origin = Vec3(unit(rng), unit(rng), 1.0);
    ray.direction = k % 2 ? Vec3(0.0, 0.0, -1.0) : Vec3(0.3 * unit(rng), 0.3 * unit(rng), -1.0);
    const auto expected = raycast::first_hit_brute_force(b->mesh, ray);
    const auto got = b->bvh.first_hit(ray);
    ASSERT_EQ(expected.has_value(), got.has_value()) << k;
    if (!expected) continue;
    ++hits;
    EXPECT_EQ(expected->triangle, got->triangle) << k;
    EXPECT_EQ(expected->t, got->t) << k;
    EXPECT_EQ(expected->point, got->point) << k;
  }
  EXPECT_GT(hits, 300);  // of 600 (some fall beside the sheet)
}

// A surface made from a mesher's result (no weld: its vertices are farther apart than the
// tolerance; its topology taken) is the one made from the mesh alone, bit for bit: on a
// noisy seabed with a hole, planned on as a transect; and with two points closer than the
// tolerance the weld runs and merges them, the same either way.
TEST(MeshSurface, FromTheMeshersResultIsTheSurfaceFromItsMesh) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  std::normal_distribution<double> noise(0.0, 0.003);
  PointCloud cloud;
  for (int i = 0; i < 90; ++i) {
    for (int j = 0; j < 90; ++j) {
      const double x = -0.9 + 0.02 * (i + jitter(rng)), y = -0.9 + 0.02 * (j + jitter(rng));
      if (std::hypot(x - 0.4, y + 0.3) < 0.15) continue;  // a hole
      cloud.points.emplace_back(x, y, -2.0 + 0.05 * std::sin(4.0 * x) + noise(rng));
    }
  }
  cloud.width = cloud.points.size();
  PointCloud near_pair = cloud;
  near_pair.points.push_back(cloud.points[500] + Vec3(2e-10, 0.0, 0.0));
  near_pair.width = near_pair.points.size();
  const std::vector<Indication> targets = {down_at(-0.5, -0.4), down_at(0.5, 0.5)};
  surface::MeshOptions mesher;
  mesher.compute_topology = true;
  const MeshSurfaceOptions options = mesh_surface_options_for(Orientation::kSurface);
  for (const PointCloud& scan : {cloud, near_pair}) {
    const surface::MeshResult meshed = surface::build_mesh(scan, mesher);
    ASSERT_TRUE(meshed.topology);
    const auto a = make_mesh_surface(meshed.mesh, options), b = make_mesh_surface(meshed, options);
    ASSERT_EQ(a->mesh.vertices, b->mesh.vertices);
    ASSERT_EQ(a->mesh.faces, b->mesh.faces);
    ASSERT_EQ(a->mesh.vertex_normals, b->mesh.vertex_normals);
    ASSERT_EQ(a->measured_vertices, b->measured_vertices);
    ASSERT_EQ(a->topology.neighbour, b->topology.neighbour);
    ASSERT_EQ(a->face_normals, b->face_normals);
    ASSERT_EQ(a->surface_normals, b->surface_normals);
    ASSERT_EQ(a->accuracy.noise, b->accuracy.noise);
    ASSERT_EQ(a->accuracy.flatness, b->accuracy.flatness);
    EXPECT_EQ(a->faces_dropped, b->faces_dropped);
    EXPECT_EQ(a->faces_flipped, b->faces_flipped);
    TransectOptions transect;
    transect.orientation = Orientation::kSurface;
    const Trajectory ta = plan_transect(*a, targets_on_mesh(*a, targets), transect);
    const Trajectory tb = plan_transect(*b, targets_on_mesh(*b, targets), transect);
    ASSERT_GT(ta.points.size(), 20u);
    ASSERT_EQ(ta.points.size(), tb.points.size());
    for (std::size_t k = 0; k < ta.points.size(); ++k) {
      ASSERT_EQ(ta.points[k].p, tb.points[k].p) << k;
      ASSERT_EQ(ta.points[k].a, tb.points[k].a) << k;
    }
  }
  // the near pair is one vertex after the weld (the mesher keeps both: 2e-10 m apart in xy)
  const surface::MeshResult meshed = surface::build_mesh(near_pair, mesher);
  EXPECT_LT(meshed.min_separation, MeshSurfaceOptions{}.weld_tolerance);
  EXPECT_EQ(make_mesh_surface(meshed, options)->mesh.vertices.size() + 1, meshed.mesh.vertices.size());
}

// Vertical rays go to the BVH until kVerticalGridAfter of them, then to a vertical grid
// built then: the same hits either way (and the brute force's), before and after.
TEST(MeshSurface, VerticalRaysHitAsTheBvhBeforeAndAfterTheGridIsBuilt) {
  GridSpec g;
  g.nx = g.ny = 24;
  const auto surface =
      make_mesh_surface(testing::grid_mesh(g, [](double x, double y) { return 0.2 * std::sin(4.0 * x) * y; }));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-0.1, 1.1);
  int hits = 0;
  for (std::size_t k = 0; k < kVerticalGridAfter + 3000; ++k) {
    const double x = unit(rng), y = unit(rng);
    raycast::Ray ray;
    ray.origin = Vec3(x, y, k % 2 ? 3.0 : -3.0);
    ray.direction = Vec3(0.0, 0.0, k % 2 ? -1.0 : 1.0);
    const auto got = surface->first_hit_vertical(ray);
    if (k % 97 != 0 && k < kVerticalGridAfter - 2000) continue;  // check a sample, and all near and past the switch
    const auto expected = raycast::first_hit_brute_force(surface->mesh, ray);
    ASSERT_EQ(got.has_value(), expected.has_value()) << k;
    if (!got) continue;
    ++hits;
    ASSERT_EQ(got->triangle, expected->triangle) << k;
    ASSERT_EQ(got->t, expected->t) << k;
    ASSERT_EQ(got->point, expected->point) << k;
  }
  EXPECT_GT(hits, 3000);
  raycast::Ray oblique;
  oblique.direction = Vec3(0.1, 0.0, -1.0);
  EXPECT_THROW((void)surface->first_hit_vertical(oblique), InputError);
}

}  // namespace
}  // namespace aimpath::path
