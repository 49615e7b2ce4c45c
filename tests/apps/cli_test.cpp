// End-to-end tests of the `aimpath` command: run the built binary on generated files
// (analytic scenes, so the expected plane and surface are known) and on malformed ones,
// and check exit codes, the one-line error contract and that failures leave no output.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "aimpath/core/error.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/link_checks/trajectory.hpp"
#include "aimpath/path/targets_io.hpp"
#include "aimpath/path/trajectory_io.hpp"
#include "aimpath/scene/sampling.hpp"
#include "aimpath/scene/scene.hpp"
#include "cli_fixture.hpp"

namespace aimpath {
namespace {

namespace fs = std::filesystem;

using testing_cli::CliFixture;
using testing_cli::Outcome;
using testing_cli::slurp;
using testing_cli::spit;

class CliTest : public CliFixture {};

// A tilted flat bottom z = z0 + s·(x, y) sampled with noise: its Eq. (1) plane is known.
struct TiltedPlane {
  double z0 = -1.5;
  Eigen::Vector2d slope{0.08, -0.05};
  double noise = 0.002;

  scene::Scene scene() const {
    scene::Scene s;
    s.z0 = z0;
    s.slope = slope;
    return s;
  }
  // -s·p_xy + z = z0, divided by the norm and flipped so that d >= 0 (z0 < 0).
  Vec3 m() const { return Vec3(slope.x(), slope.y(), -1.0).normalized(); }
  double d() const { return -z0 / Vec3(slope.x(), slope.y(), -1.0).norm(); }
};

// Plane recovery from 2,000+ points with 2 mm noise: the normal's error is ~σ / (extent ·
// √N) ~ 1e-5; 1e-3 still catches a wrong sign, frame or axis.
constexpr double kPlaneTolerance = 1e-3;

TEST_F(CliTest, HelpAndVersionExitZero) {
  const Outcome help = run({"--help"});
  EXPECT_EQ(help.exit_code, 0);
  for (const char* word : {"plane", "mesh", "demo", "Exit codes"})
    EXPECT_NE(help.out.find(word), std::string::npos) << word;
  EXPECT_TRUE(help.err.empty());
  for (const auto& [command, option] : {std::pair{"plane", "--dvl"}, std::pair{"mesh", "--max-edge"},
                                        std::pair{"demo", "--out"}}) {
    const Outcome r = run({command, "--help"});
    EXPECT_EQ(r.exit_code, 0) << command;
    EXPECT_NE(r.out.find(option), std::string::npos) << command << ": " << r.out;
  }
  const Outcome version = run({"--version"});
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.out, std::string("aimpath ") + AIMPATH_VERSION + "\n");
}

TEST_F(CliTest, PlaneOfGeneratedCloudIsTheAnalyticPlane) {
  const TiltedPlane truth;
  scene::GridSampling sampling;
  sampling.noise = truth.noise;
  sampling.spacing = 0.04;
  const PointCloud cloud = scene::sample_unorganized(truth.scene(), sampling);
  io::write_ply(path("flat.ply"), cloud);

  const Outcome r = run({"plane", path("flat.ply")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("format"), "aimpath.plane/1");
  EXPECT_EQ(j.at("frame"), "vehicle");
  const Vec3 m(j.at("normal")[0], j.at("normal")[1], j.at("normal")[2]);
  EXPECT_LT((m - truth.m()).norm(), kPlaneTolerance) << m.transpose();
  EXPECT_NEAR(j.at("d").get<double>(), truth.d(), kPlaneTolerance);
  EXPECT_EQ(j.at("points").get<std::size_t>(), cloud.size());
  EXPECT_GT(j.at("inliers").get<double>(), 0.95 * static_cast<double>(cloud.size()));
  EXPECT_NEAR(j.at("rms").get<double>(), truth.noise, 0.3 * truth.noise);  // inliers trim the tails
  EXPECT_TRUE(j.at("flat").get<bool>());
}

TEST_F(CliTest, PlaneTransformBringsNedDataIntoTheVehicleFrame) {
  const TiltedPlane truth;
  PointCloud cloud = scene::sample_unorganized(truth.scene(), {});
  for (Vec3& p : cloud.points) p = Vec3(p.x(), -p.y(), -p.z());  // NED: y right, z down
  io::write_ply(path("ned.ply"), cloud);
  const Outcome r = run({"plane", path("ned.ply"), "--transform", "ned", "--seed", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const Vec3 m(j.at("normal")[0], j.at("normal")[1], j.at("normal")[2]);
  EXPECT_LT((m - truth.m()).norm(), kPlaneTolerance);
  EXPECT_NEAR(j.at("d").get<double>(), truth.d(), kPlaneTolerance);
  // The same transform as 16 numbers.
  const Outcome r16 = run({"plane", path("ned.ply"), "--transform", "1 0 0 0  0 -1 0 0  0 0 -1 0  0 0 0 1"});
  ASSERT_EQ(r16.exit_code, 0) << r16.err;
  const auto j16 = nlohmann::json::parse(r16.out);
  EXPECT_NEAR(j16.at("d").get<double>(), truth.d(), kPlaneTolerance);
}

TEST_F(CliTest, PlaneOfSceneWithPipeIsNotFlat) {
  // The pipe stands 13 cm proud of the bottom over 15 % of the area: no 1 cm plane.
  const PointCloud cloud = scene::sample_unorganized(scene::default_scene(), {});
  io::write_ply(path("pipe.ply"), cloud);
  const Outcome r = run({"plane", path("pipe.ply")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(nlohmann::json::parse(r.out).at("flat").get<bool>());
}

TEST_F(CliTest, PlaneFromDvlBeamsWithResiduals) {
  const TiltedPlane truth;
  // Four beams from transducers on the hull, ranges to the exact plane: m·(o + r u) = d.
  nlohmann::json beams = nlohmann::json::array();
  const Vec3 origins[] = {{0.5, 0.3, -0.2}, {0.5, -0.3, -0.2}, {-0.5, 0.3, -0.2}, {-0.5, -0.3, -0.2}};
  for (const Vec3& o : origins) {
    const Vec3 u = Vec3(o.x(), o.y(), -1.0).normalized();
    const double range = (truth.d() - truth.m().dot(o)) / truth.m().dot(u);
    beams.push_back({{"origin", {o.x(), o.y(), o.z()}}, {"direction", {u.x(), u.y(), u.z()}}, {"range", range}});
  }
  spit(path("dvl.json"), nlohmann::json{{"beams", beams}}.dump());
  const Outcome r = run({"plane", "--dvl", path("dvl.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const Vec3 m(j.at("normal")[0], j.at("normal")[1], j.at("normal")[2]);
  EXPECT_LT((m - truth.m()).norm(), 1e-9);  // exact ranges: only rounding
  EXPECT_NEAR(j.at("d").get<double>(), truth.d(), 1e-9);
  ASSERT_EQ(j.at("residuals").size(), 4u);
  for (const auto& res : j.at("residuals")) EXPECT_NEAR(res.get<double>(), 0.0, 1e-9);
  EXPECT_TRUE(j.at("flat").get<bool>());
}

TEST_F(CliTest, MeshOfOrganizedScanIsReadableAndOnTheSurface) {
  const scene::Scene truth = scene::default_scene();
  scene::SonarSpec sonar;
  const PointCloud scan = scene::scan_multibeam(truth, sonar);
  io::write_ply(path("scan.ply"), scan);
  const Vec3 o = sonar.X_VS.translation();
  const std::string sensor = std::to_string(o.x()) + "," + std::to_string(o.y()) + "," + std::to_string(o.z());
  const Outcome r = run({"mesh", path("scan.ply"), "-o", path("mesh.ply"), "--sensor", sensor, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("triangles"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("format"), "aimpath.mesh-summary/1");
  EXPECT_EQ(j.at("stats").at("method"), "organized");

  const io::MeshLoad mesh = io::read_mesh(path("mesh.ply"));
  EXPECT_EQ(mesh.mesh.num_faces(), j.at("stats").at("triangles").get<std::size_t>());
  EXPECT_GT(mesh.mesh.num_faces(), 1000u);  // 31 × 31 cells × 2 minus cuts behind the pipe
  // Vertices are the scan's returns: within 6 σ (3 cm) of the analytic surface.
  for (const Vec3& v : mesh.mesh.vertices)
    EXPECT_LT(scene::distance_to_surface(truth, v), 6 * sonar.range_noise) << v.transpose();
}

TEST_F(CliTest, MeshOfUnorganizedCloudWithOptionsAscii) {
  const scene::Scene truth = scene::default_scene();
  scene::GridSampling sampling;
  sampling.outlier_fraction = 0.01;
  io::write_ply(path("cloud.ply"), scene::sample_unorganized(truth, sampling));
  const Outcome r = run({"mesh", path("cloud.ply"), "-o", path("mesh.ply"), "--method", "delaunay",
                     "--max-edge", "0.12", "--outliers", "8,2", "--view", "0,0,-1", "--ascii"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(path("mesh.ply")).find("format ascii 1.0"), 4u);  // right after "ply\n"
  const io::MeshLoad mesh = io::read_mesh(path("mesh.ply"));
  EXPECT_GT(mesh.mesh.num_faces(), 2000u);
  // The 0.1–0.5 m spikes are gone: every vertex within 6 σ of the surface.
  for (const Vec3& v : mesh.mesh.vertices)
    EXPECT_LT(scene::distance_to_surface(truth, v), 6 * sampling.noise) << v.transpose();
  // Max edge as asked.
  for (const Face& f : mesh.mesh.faces)
    for (int e = 0; e < 3; ++e)
      EXPECT_LE((mesh.mesh.vertices[f[e]] - mesh.mesh.vertices[f[(e + 1) % 3]]).norm(), 0.12 + 1e-12);
}

TEST_F(CliTest, DemoWritesFilesThatParse) {
  const Outcome r = run({"demo", "--out", path("demo"), "--seed", "4"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("NOT flat"), std::string::npos) << r.out;
  const fs::path d = dir_ / "demo";
  const io::CloudLoad organized = io::read_cloud(d / "scan_organized.ply");
  EXPECT_EQ(organized.cloud.width, 32u);
  EXPECT_EQ(organized.cloud.height, 32u);
  const io::CloudLoad unorganized = io::read_cloud(d / "scan.ply");
  EXPECT_GT(unorganized.cloud.size(), 4000u);
  const io::MeshLoad mesh_organized = io::read_mesh(d / "mesh_organized.ply");
  const io::MeshLoad mesh = io::read_mesh(d / "mesh.ply");

  const auto j = nlohmann::json::parse(slurp(d / "summary.json"));
  EXPECT_EQ(j.at("format"), "aimpath.demo/1");
  EXPECT_EQ(j.at("frame"), "vehicle");
  EXPECT_EQ(j.at("seed"), 4);
  EXPECT_FALSE(j.at("plane").at("flat").get<bool>());
  const auto& mo = j.at("meshes").at("organized");
  const auto& mu = j.at("meshes").at("unorganized");
  EXPECT_EQ(mo.at("triangles").get<std::size_t>(), mesh_organized.mesh.num_faces());
  EXPECT_EQ(mu.at("triangles").get<std::size_t>(), mesh.mesh.num_faces());
  // The meshes' vertices are noisy measurements (σ = 5 mm): their RMS distance to the
  // analytic surface is about σ; 2σ would mean outliers got through or a frame is wrong.
  EXPECT_LT(mo.at("accuracy").at("vertex_rms").get<double>(), 0.010);
  EXPECT_LT(mu.at("accuracy").at("vertex_rms").get<double>(), 0.010);
  EXPECT_GT(mo.at("accuracy").at("vertex_rms").get<double>(), 0.002);  // noise is really there
  // Recompute one figure from the files: the organized mesh's vertex RMS.
  const scene::Scene truth = scene::default_scene(4);
  double sum = 0.0;
  for (const Vec3& v : mesh_organized.mesh.vertices) sum += std::pow(scene::distance_to_surface(truth, v), 2);
  EXPECT_NEAR(std::sqrt(sum / static_cast<double>(mesh_organized.mesh.num_vertices())),
              mo.at("accuracy").at("vertex_rms").get<double>(), 1e-9);
}

// The demo's operator part: for each mode, the targets file it wrote gives, through the
// camera rays and the exact scene, the points the operator aimed at; the trajectory's
// targets lie on the scanned surface near them, its points on the true surface within
// the scan's noise, and `aimpath plan` on the demo's own files reproduces the trajectory.
TEST_F(CliTest, DemoPlansAllThreeModes) {
  const Outcome r = run({"demo", "--out", path("demo")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path d = dir_ / "demo";
  const scene::Scene truth = scene::default_scene(1);
  const auto summary = nlohmann::json::parse(slurp(d / "summary.json"));
  ASSERT_EQ(summary.at("plans").size(), 3u);
  EXPECT_EQ(summary.at("auto").at("mode"), "transect");  // the plane fit is not flat
  // σ = 5 mm scan noise; 5σ bounds a point's distance to the true surface off the bridges.
  constexpr double kNoiseBound = 0.025;
  for (const std::string mode : {"flat", "transect", "template"}) {
    SCOPED_TRACE(mode);
    const path::TrajectoryDocument doc = path::read_trajectory_json(d / ("traj_" + mode + ".json"));
    EXPECT_EQ(path::to_string(doc.trajectory.mode), mode);
    const auto indications = path::read_targets_json(d / ("targets_" + mode + ".json"));
    ASSERT_EQ(indications.size(), doc.trajectory.targets.size());
    for (std::size_t i = 0; i < indications.size(); ++i) {
      const auto aimed = scene::intersect(truth, indications[i].origin_V, indications[i].direction_V, 10.0);
      ASSERT_TRUE(aimed.has_value());
      // The flat mode's targets lie on the fitted plane, which the sinusoidal bottom
      // leaves by a few centimetres; the mesh modes' on the noisy mesh.
      EXPECT_LT((doc.trajectory.targets[i] - aimed->p_V).norm(), mode == "flat" ? 0.05 : kNoiseBound);
    }
    if (mode != "flat") {
      for (const path::TrajectoryPoint& q : doc.trajectory.points) {
        if (!q.bridge) {
          EXPECT_LT(scene::distance_to_surface(truth, q.p), kNoiseBound) << q.p.transpose();
        }
      }
    }
    EXPECT_TRUE(fs::exists(d / ("traj_" + mode + ".csv")));
    EXPECT_EQ(slurp(d / ("traj_" + mode + ".svg")).rfind("<?xml", 0), 0u);
  }
  // §6 on the paper's arm: the pass in front of the pipe lies within the arm's reach and
  // limits, so its joint motion is written; a plan the arm cannot do gets no joints file.
  for (const auto& plan : summary.at("plans")) {
    const auto& m = plan.at("motion");
    const std::string name = plan.at("name");
    const fs::path joints = d / ("joints_" + name + ".json");
    EXPECT_TRUE(fs::exists(d / ("timed_" + name + ".json"))) << name;
    EXPECT_EQ(fs::exists(joints), m.at("valid").get<bool>()) << name;
    if (m.at("valid").get<bool>()) {
      const auto j = nlohmann::json::parse(slurp(joints));
      EXPECT_EQ(j.at("format"), "aimpath.joints/1");
      EXPECT_EQ(j.at("samples").size(), m.at("samples").get<std::size_t>()) << name;
    }
  }
  EXPECT_TRUE(summary.at("plans").at(0).at("motion").at("valid").get<bool>());

  // The receiver's reach check of the demo's TIMED documents, fast (Newton steps along the
  // planner's branch, 2 threads) and by the planner's solve: the same verdict and message.
  int reached = 0;
  for (const auto& plan : summary.at("plans")) {
    const std::string name = plan.at("name");
    const std::string text = slurp(d / ("timed_" + name + ".json"));
    const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
    link_checks::TrajectoryChecks planner;
    planner.timed_reach_fast = false;
    auto verdict = [&](const link_checks::TrajectoryChecks& checks) {
      try {
        return std::pair{std::string(), link_checks::check_trajectory(bytes, "timed", checks).reached_by_newton_steps};
      } catch (const InputError& e) {
        return std::pair{std::string(e.what()), false};
      }
    };
    const auto fast = verdict({});
    EXPECT_EQ(fast.first, verdict(planner).first) << name;
    if (fast.first.empty()) {
      EXPECT_TRUE(fast.second) << name << ": accepted by the planner's solve, not by the fast path";
      ++reached;
    }
  }
  EXPECT_GE(reached, 1);  // the pass in front of the pipe (valid above) at least

  // The same operation through the command, from the demo's files.
  const Outcome again = run({"plan", "--surface", (d / "mesh.ply").string(), "--targets",
                             (d / "targets_transect.json").string(), "--mode", "transect",
                             "--bridge-gaps", "-o", path("again.json")});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const auto a = path::read_trajectory_json(path("again.json")).trajectory;
  const auto b = path::read_trajectory_json(d / "traj_transect.json").trajectory;
  ASSERT_EQ(a.points.size(), b.points.size());
  // Both planned on mesh.ply as written; TRAJ.json keeps 17 significant digits.
  for (std::size_t i = 0; i < a.points.size(); ++i) EXPECT_LT((a.points[i].p - b.points[i].p).norm(), 1e-12);

  // plan meshes a cloud with the mesher's options: they reach the mesher (whose errors name
  // the file), and are refused with a mesh file, which is not meshed again.
  const std::string scan = (d / "scan.ply").string(), targets = (d / "targets_transect.json").string();
  const Outcome voxel = run({"plan", "--surface", scan, "--targets", targets, "--mode", "transect", "--bridge-gaps",
                             "--voxel", "0.05", "-o", path("voxel.json")});
  ASSERT_EQ(voxel.exit_code, 0) << voxel.err;
  expect_error(run({"plan", "--surface", scan, "--targets", targets, "--mode", "transect", "--max-edge", "0.001",
                    "-o", path("tiny.json")}),
               5, "scan.ply: delaunay meshing: no triangle");
  expect_error(run({"plan", "--surface", scan, "--targets", targets, "--mode", "transect", "--method", "organized",
                    "-o", path("tiny.json")}),
               3, "scan.ply: organized meshing");
  expect_error(run({"plan", "--surface", (d / "mesh.ply").string(), "--targets", targets, "--max-edge", "0.1",
                    "-o", path("tiny.json")}),
               2, "mesh.ply");
  EXPECT_FALSE(fs::exists(path("tiny.json")));
}

// MeshLab's cube (tests/data/real/cube.ply) with the default orientation: two rays straight
// down onto its top face give a path on it with the tool axis straight down, also with
// --smooth-radius 0; the console says the surface was used as measured.
TEST_F(CliTest, PlanOnACleanCubeUsesItAsItIs) {
  const std::string cube = std::string(AIMPATH_REAL_DATA) + "/cube.ply";
  spit(path("targets.json"), R"({"rays": [{"origin": [0.5, -0.5, 5], "direction": [0, 0, -1]},)"
                             R"( {"origin": [-0.5, 0.5, 5], "direction": [0, 0, -1]}]})");
  for (const std::vector<std::string>& extra : {std::vector<std::string>{}, std::vector<std::string>{"--smooth-radius", "0"}}) {
    std::vector<std::string> args = {"plan", "--surface", cube, "--targets", path("targets.json"), "--mode",
                                     "transect", "-o", path("traj.json"), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const Outcome r = run(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("surface: no measurable noise"), std::string::npos) << r.err;
    const auto doc = nlohmann::json::parse(slurp(path("traj.json")));
    ASSERT_GT(doc["points"].size(), 2u);
    for (const auto& p : doc["points"]) {
      EXPECT_NEAR(p["p"][2].get<double>(), 1.0, 1e-9);
      EXPECT_NEAR(p["a"][2].get<double>(), -1.0, 1e-9);
    }
  }
}

// Progress on stderr: with AIMPATH_PROGRESS_AFTER_MS=0 every step shows (not a terminal
// here: one plain line per phase, then "done in"); --quiet and AIMPATH_QUIET=1 silence it.
// The fixture's AIMPATH_QUIET=1 is unset for the runs that show progress.
TEST_F(CliTest, ProgressLinesAndQuiet) {
  ::unsetenv("AIMPATH_QUIET");
  const std::string cube = std::string(AIMPATH_REAL_DATA) + "/cube.ply";
  spit(path("targets.json"), R"({"rays": [{"origin": [0.5, -0.5, 5], "direction": [0, 0, -1]},)"
                             R"( {"origin": [-0.5, 0.5, 5], "direction": [0, 0, -1]}]})");
  const std::vector<std::string> plan = {"plan", "--surface", cube, "--targets", path("targets.json"),
                                         "-o", path("traj.json")};
  ::setenv("AIMPATH_PROGRESS_AFTER_MS", "0", 1);
  const Outcome shown = run(plan);
  std::vector<std::string> quiet_args = plan;
  quiet_args.push_back("--quiet");
  const Outcome quiet = run(quiet_args);
  ::setenv("AIMPATH_QUIET", "1", 1);
  const Outcome quiet_env = run(plan);
  ::unsetenv("AIMPATH_QUIET");
  ::unsetenv("AIMPATH_PROGRESS_AFTER_MS");
  ASSERT_EQ(shown.exit_code, 0) << shown.err;
  EXPECT_NE(shown.err.find("aimpath: plan: preparing the surface (weld, BVH, normals) (35 %"), std::string::npos)
      << shown.err;
  EXPECT_NE(shown.err.find("aimpath: plan: planning the path (90 %"), std::string::npos) << shown.err;
  EXPECT_NE(shown.err.find("aimpath: plan: done in "), std::string::npos) << shown.err;
  for (const Outcome* r : {&quiet, &quiet_env}) {
    ASSERT_EQ(r->exit_code, 0) << r->err;
    EXPECT_EQ(r->err.find("aimpath: plan: "), std::string::npos) << r->err;
  }
  // the same report apart from the progress lines
  std::string without;
  std::istringstream lines(shown.err);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("aimpath: plan: ", 0) != 0) without += line + "\n";
  }
  EXPECT_EQ(without, quiet.err);
}

// The demo's progress: its phases as plain lines, then "done in"; --quiet silences them
// and the report on stdout is the same either way.
TEST_F(CliTest, DemoProgressLinesAndQuiet) {
  ::unsetenv("AIMPATH_QUIET");  // the fixture's; --quiet alone silences the second run
  ::setenv("AIMPATH_PROGRESS_AFTER_MS", "0", 1);
  const Outcome shown = run({"demo", "--out", path("shown")});
  const Outcome quiet = run({"demo", "--out", path("quiet"), "--quiet"});
  ::unsetenv("AIMPATH_PROGRESS_AFTER_MS");
  ::setenv("AIMPATH_QUIET", "1", 1);
  ASSERT_EQ(shown.exit_code, 0) << shown.err;
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  for (const char* line : {"aimpath: demo: scanning the scene (0 %", "aimpath: demo: meshing the scans (20 %",
                           "aimpath: demo: planning the operations and carrying them to the arm (40 %",
                           "aimpath: demo: done in "}) {
    EXPECT_NE(shown.err.find(line), std::string::npos) << line << "\n" << shown.err;
  }
  EXPECT_EQ(quiet.err.find("aimpath: demo: "), std::string::npos) << quiet.err;
  // stdout names the folder; otherwise the same report
  std::string report = shown.out;
  const std::string from = path("shown"), to = path("quiet");
  for (std::size_t at = report.find(from); at != std::string::npos; at = report.find(from, at + to.size())) report.replace(at, from.size(), to);
  EXPECT_EQ(report, quiet.out);
}

TEST_F(CliTest, MissingFileIsExit4) {
  expect_error(run({"plane", path("none.ply")}), 4, "none.ply");
  expect_error(run({"mesh", path("none.pcd"), "-o", path("m.ply")}), 4, "none.pcd");
  expect_error(run({"plane", "--dvl", path("none.json")}), 4, "none.json");
  EXPECT_FALSE(fs::exists(path("m.ply")));
}

TEST_F(CliTest, MalformedFilesAreExit3NamingTheFile) {
  spit(path("garbage.ply"), "this is not a ply\n");
  spit(path("truncated.ply"),
       "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\n"
       "property float y\nproperty float z\nend_header\n" + std::string(40, '\0'));
  spit(path("bad.xyz"), "0 0 0\n1 2 three\n");
  spit(path("bad.pcd"), "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4\n");
  spit(path("bad.json"), "{\"beams\": [ {\"origin\": [0,0,0]} ]}");
  spit(path("cloud.unknown"), "0 0 0\n");
  for (const char* name : {"garbage.ply", "truncated.ply", "bad.xyz", "bad.pcd", "cloud.unknown"}) {
    SCOPED_TRACE(name);
    expect_error(run({"plane", path(name)}), 3, name);
    expect_error(run({"mesh", path(name), "-o", path("out.ply")}), 3, name);
  }
  expect_error(run({"plane", "--dvl", path("bad.json")}), 3, "bad.json");
  EXPECT_FALSE(fs::exists(path("out.ply")));
}

TEST_F(CliTest, UsageErrorsAreExit2) {
  io::write_ply(path("cloud.ply"), scene::sample_unorganized(scene::default_scene(), {}));
  const std::string cloud = path("cloud.ply"), out = path("out.ply");
  expect_error(run({"mesh", cloud, "-o", out, "--bogus"}), 2, "--bogus");
  expect_error(run({"frobnicate"}), 2, "frobnicate");
  expect_error(run({}), 2, "subcommand");
  expect_error(run({"mesh", cloud}), 2, "--output");
  expect_error(run({"plane"}), 2, "CLOUD");
  expect_error(run({"plane", cloud, "--dvl", path("d.json")}), 2, "--dvl");
  // A bad --max-edge is a usage error (exit 2): it is checked before any file is read.
  for (const char* bad : {"-1", "0", "nan", "inf", "abc", ""}) {
    SCOPED_TRACE(bad);
    expect_error(run({"mesh", cloud, "-o", out, "--max-edge", bad}), 2, "--max-edge");
  }
  expect_error(run({"mesh", cloud, "-o", out, "--voxel", "-0.1"}), 2, "--voxel");
  expect_error(run({"mesh", cloud, "-o", out, "--method", "fast"}), 2, "--method");
  expect_error(run({"mesh", cloud, "-o", out, "--outliers", "8"}), 2, "--outliers");
  expect_error(run({"mesh", cloud, "-o", out, "--outliers", "0,1"}), 2, "--outliers");
  expect_error(run({"mesh", cloud, "-o", out, "--view", "0,0"}), 2, "--view");
  expect_error(run({"mesh", cloud, "-o", out, "--view", "0,0,0"}), 2, "--view");
  expect_error(run({"mesh", cloud, "-o", out, "--transform", "enu?"}), 2, "--transform");
  expect_error(run({"mesh", cloud, "-o", path("out.obj")}), 2, "--output");
  expect_error(run({"plane", cloud, "--threshold", "-3"}), 2, "--threshold");
  expect_error(run({"plane", cloud, "--transform", "1 2 3"}), 2, "--transform");
  expect_error(run({"demo", "--seed", "minus one"}), 2, "--seed");
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliTest, ProcessingFailureIsExit5) {
  // Collinear points: valid input, but neither a plane nor a mesh exists.
  PointCloud line;
  for (int i = 0; i < 20; ++i) line.points.emplace_back(0.1 * i, 0.0, -1.0);
  line.width = line.points.size();
  io::write_ply(path("line.ply"), line);
  expect_error(run({"plane", path("line.ply")}), 5, "collinear");
  expect_error(run({"mesh", path("line.ply"), "-o", path("out.ply")}), 5, "");
  EXPECT_FALSE(fs::exists(path("out.ply")));
}

TEST_F(CliTest, FailureLeavesNoFileAndExistingOutputUntouched) {
  spit(path("garbage.ply"), "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1\nx\n");
  spit(path("existing.ply"), "keep me");
  const Outcome r = run({"mesh", path("garbage.ply"), "-o", path("existing.ply")});
  expect_error(r, 3, "garbage.ply");
  EXPECT_EQ(slurp(path("existing.ply")), "keep me");
  // The same with a processing failure after a successful read.
  PointCloud two;
  two.points = {Vec3(0, 0, -1), Vec3(1, 0, -1)};
  two.width = 2;
  io::write_ply(path("two.ply"), two);
  expect_error(run({"mesh", path("two.ply"), "-o", path("existing.ply")}), 5, "");
  EXPECT_EQ(slurp(path("existing.ply")), "keep me");
  // No temporary or partial file was left next to the outputs.
  EXPECT_EQ(listing(), (std::vector<std::string>{"existing.ply", "garbage.ply", "two.ply"}));
}

TEST_F(CliTest, UnwritableOutputIsExit4) {
  io::write_ply(path("cloud.ply"), scene::sample_unorganized(scene::default_scene(), {}));
  expect_error(run({"mesh", path("cloud.ply"), "-o", path("no/such/dir/m.ply")}), 4, "m.ply");
  spit(path("a_file"), "x");
  expect_error(run({"demo", "--out", path("a_file")}), 4, "a_file");
}

}  // namespace
}  // namespace aimpath
