// The operation stage: one supervised operation driven as a front end drives it. Ground
// truth: a horizontal bottom sampled without noise, so that the fitted plane is the
// analytic one and every target is a ray–plane intersection computed here; the planner,
// the smoother and the IK called directly as the reference for what the operation
// publishes; and a reference controller on loopback for the upload.
#include <gtest/gtest.h>

#include "aimpath/arm/kinematics.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "../link/controller_thread.hpp"
#include "aimpath/arm/joints_io.hpp"
#include "aimpath/arm/validation.hpp"
#include "aimpath/link/sender.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/operation/documents.hpp"
#include "aimpath/operation/operation.hpp"
#include "aimpath/path/planner.hpp"
#include "aimpath/path/targets.hpp"
#include "aimpath/scene/sampling.hpp"
#include "aimpath/surface/mesher.hpp"

namespace aimpath::operation {
namespace {

// The bottom 1.45 m below the vehicle: the paper's arm at its default mount reaches a
// pass on it from (0.7, −0.2) to (0.9, 0.2) (tests/arm).
constexpr double kBottomZ = -1.45;
const Vec3 kCamera_V(0.30, 0.0, -0.30);
const Vec3 kAimA(0.7, -0.2, kBottomZ), kAimB(0.9, 0.2, kBottomZ);

// Noise-free samples of z = kBottomZ: the least-squares plane is exact to rounding.
Scan bottom_scan() {
  scene::Scene bottom;
  bottom.z0 = kBottomZ;
  scene::GridSampling sampling;
  sampling.noise = 0.0;
  sampling.spacing = 0.04;
  sampling.region = {0.3, 1.3, -0.5, 0.5};
  Scan scan;
  scan.source = "bottom";
  scan.cloud = scene::sample_unorganized(bottom, sampling);
  return scan;
}

path::Indication aim_at(const Vec3& p_V) {
  const auto [pan, tilt] = path::pan_tilt_deg_towards(kCamera_V, p_V);
  return path::indication_from_pan_tilt_deg(kCamera_V, pan, tilt);
}

// An operation with the bottom scan and the two indications, planning in `mode`.
void prepare(Operation& op, path::PlanMode mode) {
  op.set_scan(bottom_scan());
  op.add_indication(aim_at(kAimA));
  op.add_indication(aim_at(kAimB));
  PlanOptions options;
  options.mode = mode;
  options.step = 0.02;
  op.set_plan_options(options);
}

// prepare(op, kFlat) at 5 cm/s, planned and smoothed.
void smoothed_flat_pass(Operation& op) {
  prepare(op, path::PlanMode::kFlat);
  MotionOptions motion;
  motion.timing.speed = 0.05;
  op.set_motion_options(motion);
  ASSERT_TRUE(op.plan().ok());
  ASSERT_TRUE(op.smooth().ok());
}

// The arm at its default mount on the path alone, on the branch fitting it best (elbow up;
// from 5 cm above this path's start link 2 would come within 17.6 mm of the hull on it, so
// with the approach the elbow-down branch is chosen: TheBranchIsChosenForTheWholeMotion...).
ArmSetup path_alone() {
  ArmSetup setup;
  setup.approach.standoff = 0.0;
  return setup;
}

// Rounding of the fit and of the ray–plane intersection; far below the scan's 4 cm spacing.
constexpr double kGeometryTolerance = 1e-9;

TEST(Operation, FlatPlanHitsTheAnalyticPlaneWhereTheOperatorAimed) {
  Operation op;
  prepare(op, path::PlanMode::kFlat);
  const Result r = op.plan();
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.details.size(), 2u);
  EXPECT_EQ(r.details[0], "mode: flat (requested)");
  EXPECT_EQ(r.details[1].rfind("quality: ", 0), 0u) << r.details[1];

  const auto plan = op.plan_result();
  ASSERT_TRUE(plan && plan->result);
  const path::Trajectory& t = plan->document.trajectory;
  ASSERT_EQ(t.targets.size(), 2u);
  EXPECT_LT((t.targets[0] - kAimA).norm(), kGeometryTolerance);
  EXPECT_LT((t.targets[1] - kAimB).norm(), kGeometryTolerance);
  for (const auto& p : t.points) {
    EXPECT_NEAR(p.p.z(), kBottomZ, kGeometryTolerance);
    EXPECT_LT((p.a - Vec3(0, 0, -1)).norm(), 1e-9);  // a = m, towards the bottom
  }
  // Steps of 0.02 m over |AB| = sqrt(0.2² + 0.4²).
  EXPECT_EQ(t.points.size(), static_cast<std::size_t>(std::ceil((kAimB - kAimA).norm() / 0.02)) + 1);
  // A cloud planned flat is fitted, not meshed: nothing was computed in vain.
  ASSERT_TRUE(op.surface());
  EXPECT_TRUE(op.surface()->plane_fit);
  EXPECT_FALSE(op.surface()->mesh);
}

// A noisy bottom (5 mm, 2 cm spacing over 2 m × 2 m): its model is made along a transect only.
Scan noisy_bottom_scan() {
  scene::Scene bottom;
  bottom.z0 = kBottomZ;
  scene::GridSampling sampling;
  sampling.noise = 0.005;
  sampling.spacing = 0.02;
  sampling.region = {0.3, 2.3, -1.0, 1.0};
  Scan scan;
  scan.source = "noisy bottom";
  scan.cloud = scene::sample_unorganized(bottom, sampling);
  return scan;
}

// A console plans again, with targets 1 m away, on the model it published: a model made
// along the first transect only, which the new path leaves. It is planned again on a model
// made everywhere, and gives, point for point, the path a fresh operation plans for those
// targets on a model made along its own transect only (the same there, bit for bit).
TEST(Operation, TransectThatLeavesTheModelledStripIsPlannedAgainOnAModelMadeEverywhere) {
  PlanOptions options;
  options.mode = path::PlanMode::kTransect;
  const std::vector<path::Indication> first = {aim_at(kAimA), aim_at(kAimB)};
  const std::vector<path::Indication> second = {aim_at(Vec3(1.8, -0.6, kBottomZ)), aim_at(Vec3(1.9, 0.5, kBottomZ))};
  Operation console, fresh;
  for (Operation* op : {&console, &fresh}) {
    op->set_scan(noisy_bottom_scan());
    op->set_plan_options(options);
  }
  console.set_indications(first);
  ASSERT_TRUE(console.plan().ok());
  ASSERT_TRUE(console.surface() && console.surface()->mesh);
  ASSERT_TRUE(console.surface()->mesh->model_region);
  console.set_indications(second);
  const Result again = console.plan();
  ASSERT_TRUE(again.ok()) << again.message;
  EXPECT_FALSE(console.surface()->mesh->model_region);  // made everywhere, and published
  fresh.set_indications(second);
  ASSERT_TRUE(fresh.plan().ok());
  ASSERT_TRUE(fresh.surface()->mesh->model_region);
  const path::Trajectory& a = console.plan_result()->document.trajectory;
  const path::Trajectory& b = fresh.plan_result()->document.trajectory;
  ASSERT_GT(a.points.size(), 20u);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t k = 0; k < a.points.size(); ++k) {
    EXPECT_EQ(a.points[k].p, b.points[k].p) << k;
    EXPECT_EQ(a.points[k].a, b.points[k].a) << k;
    EXPECT_EQ(a.points[k].triangle, b.points[k].triangle) << k;
  }
}

TEST(Operation, TransectEqualsThePlannerCalledDirectlyOnTheSameMesh) {
  Operation op;
  prepare(op, path::PlanMode::kTransect);
  ASSERT_TRUE(op.plan().ok());
  const auto plan = op.plan_result();

  // The reference: the same scan meshed and prepared by hand, planned by path::plan.
  const Scan scan = bottom_scan();
  path::PlanRequest request;
  request.mode = path::PlanMode::kTransect;
  request.indications = {aim_at(kAimA), aim_at(kAimB)};
  request.step = 0.02;
  request.mesh = path::make_mesh_surface(surface::build_mesh(*scan.cloud).mesh,
                                         [] {
                                           path::MeshSurfaceOptions o =
                                               path::mesh_surface_options_for(path::Orientation::kSurface);
                                           o.normals.min_radius = cloud::kDefaultToolRadius;
                                           return o;
                                         }());
  const path::PlanResult reference = path::plan(request);
  ASSERT_EQ(plan->document.trajectory.points.size(), reference.trajectory.points.size());
  for (std::size_t i = 0; i < reference.trajectory.points.size(); ++i) {
    EXPECT_EQ(plan->document.trajectory.points[i].p, reference.trajectory.points[i].p) << i;
    EXPECT_EQ(plan->document.trajectory.points[i].a, reference.trajectory.points[i].a) << i;
  }
  EXPECT_FALSE(op.surface()->plane_fit);  // a transect needs no plane
}

// MeshLab's cube (tests/data/real/cube.ply, [-1, 1]³), as `aimpath plan --surface` gives
// it: a CAD mesh without noise is planned on as it is, with the default orientation and
// with --smooth-radius 0: straight down onto the top face, the tool axis is exactly −z
// and every point on z = 1.
TEST(Operation, CleanCubePlansOnItsTopFaceAsItIs) {
  for (const std::optional<double> smooth_radius : {std::optional<double>{}, std::optional<double>{0.0}}) {
    Operation op;
    ASSERT_TRUE(op.load_scan(std::string(AIMPATH_REAL_DATA) + "/cube.ply").ok());
    SurfaceOptions surface;
    surface.smooth_radius = smooth_radius;
    op.set_surface_options(surface);
    op.set_indications({{Vec3(0.5, -0.5, 5.0), -Vec3::UnitZ()}, {Vec3(-0.5, 0.5, 5.0), -Vec3::UnitZ()}});
    PlanOptions options;
    options.mode = path::PlanMode::kTransect;
    op.set_plan_options(options);
    const Result r = op.plan();
    ASSERT_TRUE(r.ok()) << r.message;
    const auto& points = op.plan_result()->document.trajectory.points;
    ASSERT_GT(points.size(), 2u);
    for (const auto& p : points) {
      EXPECT_NEAR(p.p.z(), 1.0, 1e-12);
      EXPECT_LT((p.a + Vec3::UnitZ()).norm(), 1e-12);
    }
    bool said = false;
    for (const auto& line : r.details) said = said || line.rfind("surface: no measurable noise", 0) == 0;
    EXPECT_TRUE(said);
  }
}

// A ray that misses the scan is reported from the mesh as measured, naming it, before the
// surface is prepared.
TEST(Operation, ARayThatMissesIsReportedAgainstTheMeshAsMeasured) {
  Operation op;
  prepare(op, path::PlanMode::kTransect);
  op.add_indication({Vec3(5.0, 5.0, 0.0), -Vec3::UnitZ()});
  const Result r = op.plan();
  EXPECT_EQ(r.status, Status::kFailed);
  EXPECT_NE(r.message.find("target 3: ray misses the mesh meshed from bottom as measured ("), std::string::npos)
      << r.message;
}

TEST(Operation, CompletesTheSurfaceModelOnlyAsTheModeNeedsIt) {
  Operation op;
  prepare(op, path::PlanMode::kFlat);
  ASSERT_TRUE(op.plan().ok());
  const auto fitted = op.surface();
  ASSERT_FALSE(fitted->mesh);

  PlanOptions transect = op.plan_options();
  transect.mode = path::PlanMode::kTransect;
  op.set_plan_options(transect);
  EXPECT_FALSE(op.plan_result());  // new options: the plan is gone, the surface stays
  EXPECT_EQ(op.surface(), fitted);
  ASSERT_TRUE(op.plan().ok());
  const auto meshed = op.surface();
  ASSERT_TRUE(meshed->mesh);
  EXPECT_EQ(meshed->plane_fit->plane.m, fitted->plane_fit->plane.m);  // kept, not refitted
  for (const auto& p : op.plan_result()->document.trajectory.points)
    EXPECT_NEAR(p.p.z(), kBottomZ, kGeometryTolerance);

  // The same orientation again: the prepared mesh is reused.
  op.add_indication(aim_at(Vec3(1.0, 0.3, kBottomZ)));
  ASSERT_TRUE(op.plan().ok());
  EXPECT_EQ(op.surface()->mesh, meshed->mesh);
  // Another orientation prepares the mesh anew.
  transect.orientation = path::Orientation::kFace;
  op.set_plan_options(transect);
  ASSERT_TRUE(op.plan().ok());
  EXPECT_NE(op.surface()->mesh, meshed->mesh);
  EXPECT_TRUE(op.surface()->mesh->surface_normals.empty());  // the paper's face normals
}

TEST(Operation, EachChangeDiscardsExactlyWhatDependsOnIt) {
  Operation op;
  prepare(op, path::PlanMode::kFlat);
  MotionOptions motion;
  motion.timing.speed = 0.05;
  op.set_motion_options(motion);
  op.set_arm(path_alone());
  auto run_all = [&] {
    ASSERT_TRUE(op.plan().ok());
    ASSERT_TRUE(op.reach().ok());
    const Result solved = op.smooth_and_solve();
    ASSERT_TRUE(solved.ok()) << solved.message;
  };
  run_all();
  ASSERT_TRUE(op.surface() && op.plan_result() && op.timed() && op.joints() && op.reach_result());
  EXPECT_TRUE(op.joints()->valid());

  // A new mount re-solves: the plan and the timed path stay.
  ArmSetup moved = path_alone();
  moved.X_VB = arm::mount_pose(0.4, 0.0, -0.25, 180.0, 0.0, 0.0);
  op.set_arm(moved);
  EXPECT_TRUE(op.plan_result() && op.timed());
  EXPECT_FALSE(op.joints());
  EXPECT_FALSE(op.reach_result());

  // New timing re-times and re-solves.
  op.set_arm(path_alone());
  run_all();
  op.set_motion_options(motion);
  EXPECT_TRUE(op.plan_result() && op.reach_result());
  EXPECT_FALSE(op.timed() || op.joints());

  // A new indication re-plans.
  run_all();
  op.add_indication(aim_at(Vec3(1.0, 0.3, kBottomZ)));
  EXPECT_TRUE(op.surface());
  EXPECT_FALSE(op.plan_result() || op.timed() || op.joints() || op.reach_result());
  EXPECT_TRUE(op.undo_indication());
  EXPECT_EQ(op.indications().size(), 2u);

  // A new scan discards the surface model and everything planned on it.
  run_all();
  op.set_scan(bottom_scan());
  EXPECT_FALSE(op.surface() || op.plan_result() || op.timed() || op.joints());

  // Clearing the indications leaves nothing to plan.
  op.clear_indications();
  EXPECT_FALSE(op.undo_indication());
  EXPECT_EQ(op.plan().status, Status::kNotReady);
}

TEST(Operation, StepsSayWhatTheyNeedAndFileErrorsKeepTheirKind) {
  Operation op;
  Result r = op.plan();
  EXPECT_EQ(r.status, Status::kNotReady);
  EXPECT_NE(r.message.find("no scan"), std::string::npos) << r.message;
  EXPECT_EQ(op.smooth().status, Status::kNotReady);
  EXPECT_EQ(op.solve().status, Status::kNotReady);
  EXPECT_EQ(op.reach().status, Status::kNotReady);
  op.set_scan(bottom_scan());
  r = op.plan();
  EXPECT_EQ(r.status, Status::kNotReady);
  EXPECT_NE(r.message.find("no targets"), std::string::npos) << r.message;

  r = op.load_scan("/nonexistent/scan.ply");
  EXPECT_EQ(r.status, Status::kIoError);
  EXPECT_NE(r.message.find("/nonexistent/scan.ply"), std::string::npos) << r.message;
  EXPECT_TRUE(op.scan());  // a failed load keeps the scan there was

  // A ray that misses the bottom (pointing up) fails and names the target.
  op.add_indication({kCamera_V, Vec3(0, 0, 1)});
  PlanOptions flat;
  flat.mode = path::PlanMode::kFlat;
  op.set_plan_options(flat);
  r = op.plan();
  EXPECT_EQ(r.status, Status::kFailed);
  EXPECT_NE(r.message.find("target 1"), std::string::npos) << r.message;
  EXPECT_FALSE(op.plan_result());

  r = op.load_document({'{', '}'}, "doc.json");
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("doc.json"), std::string::npos) << r.message;
}

TEST(Operation, ProgressIsReportedPhaseByPhaseAndEndsNotRunning) {
  Operation op;
  prepare(op, path::PlanMode::kTransect);
  std::vector<Progress> seen;
  op.set_progress_listener([&](const Progress& p) { seen.push_back(p); });
  ASSERT_TRUE(op.plan().ok());
  ASSERT_GE(seen.size(), 4u);
  EXPECT_TRUE(seen.front().running);
  EXPECT_EQ(seen.front().step, "plan");
  std::vector<std::string> phases;
  for (std::size_t i = 1; i < seen.size(); ++i) {
    EXPECT_GE(seen[i].fraction, seen[i - 1].fraction);
    if (seen[i].running) phases.push_back(seen[i].phase);
  }
  EXPECT_EQ(phases, (std::vector<std::string>{"meshing the scan", "preparing the surface (weld, BVH, normals)",
                                              "planning the path"}));
  EXPECT_FALSE(seen.back().running);
  EXPECT_FALSE(op.progress().running);
}

TEST(Operation, AnInputChangedWhileAStepRunsMakesItsResultStale) {
  Operation op;
  prepare(op, path::PlanMode::kFlat);
  ASSERT_TRUE(op.plan().ok());
  const auto first = op.plan_result();
  bool changed = false;
  bool read_during_step = false;
  op.set_progress_listener([&](const Progress& p) {
    if (p.phase != "planning the path" || changed) return;
    // A console draws (reads) and the operator presses the button (an input) mid-step.
    read_during_step = op.plan_result() == nullptr;  // the re-plan was asked for: none yet
    op.add_indication(aim_at(Vec3(1.0, 0.3, kBottomZ)));
    changed = true;
  });
  op.add_indication(aim_at(Vec3(1.0, -0.3, kBottomZ)));
  const Result r = op.plan();
  EXPECT_TRUE(changed);
  EXPECT_TRUE(read_during_step);
  EXPECT_EQ(r.status, Status::kStale) << r.message;
  EXPECT_FALSE(op.plan_result());  // nothing stale is published
  op.set_progress_listener({});
  ASSERT_TRUE(op.plan().ok());
  EXPECT_EQ(op.plan_result()->document.trajectory.targets.size(), 4u);
  EXPECT_NE(op.plan_result(), first);
}

TEST(Operation, ReadsAnswerFromAnotherThreadWhileAStepRuns) {
  Operation op;
  prepare(op, path::PlanMode::kTransect);
  std::atomic<bool> in_step{false}, release{false}, done{false};
  op.set_progress_listener([&](const Progress& p) {
    if (p.phase != "planning the path") return;
    in_step = true;
    for (int i = 0; i < 2000 && !release; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  std::thread worker([&] {
    EXPECT_TRUE(op.plan().ok());
    done = true;
  });
  struct Join {  // the worker ends whatever the checks below find
    std::atomic<bool>& release;
    std::thread& worker;
    ~Join() {
      release = true;
      worker.join();
    }
  } join{release, worker};
  for (int i = 0; i < 20000 && !in_step; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_TRUE(in_step);
  // The step holds its lock; reads do not wait for it.
  EXPECT_TRUE(op.progress().running);
  EXPECT_EQ(op.progress().phase, "planning the path");
  ASSERT_TRUE(op.surface());
  EXPECT_TRUE(op.surface()->mesh);  // the surface is published before the path is planned
  EXPECT_EQ(op.indications().size(), 2u);
  EXPECT_FALSE(done);
  release = true;
  for (int i = 0; i < 20000 && !done; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_TRUE(op.plan_result());
}

TEST(Operation, CancelStopsAStepAtItsNextPhaseAndPublishesNothing) {
  Operation op;
  prepare(op, path::PlanMode::kTransect);
  op.set_progress_listener([&](const Progress& p) {
    if (p.phase == "meshing the scan") op.cancel();
  });
  const Result r = op.plan();
  EXPECT_EQ(r.status, Status::kCancelled);
  EXPECT_FALSE(op.surface());
  EXPECT_FALSE(op.plan_result());
  op.set_progress_listener({});
  EXPECT_TRUE(op.plan().ok());  // the next step starts afresh
}

TEST(Operation, SolveEqualsTheArmStageAndReportsANotValidMotionWithItsFirstSample) {
  Operation op;
  prepare(op, path::PlanMode::kFlat);
  MotionOptions motion;
  motion.timing.speed = 0.05;
  op.set_motion_options(motion);
  op.set_arm(path_alone());
  ASSERT_TRUE(op.plan().ok());
  ASSERT_TRUE(op.smooth().ok());
  const Result solved = op.solve();
  ASSERT_TRUE(solved.ok()) << solved.message;
  ASSERT_EQ(solved.details.size(), 3u);
  EXPECT_EQ(solved.details[1].rfind("clearance: smallest ", 0), 0u) << solved.details[1];
  EXPECT_EQ(solved.details[2],
            "valid: every sample reachable, joints within position, velocity and acceleration limits, clear of the hull");

  // The reference: the arm stage on the same timed path.
  const arm::JointTrajectory reference =
      arm::solve_joint_trajectory(arm::paper_arm(), arm::default_mount(), op.timed()->timed);
  ASSERT_EQ(op.joints()->joints.samples.size(), reference.samples.size());
  for (std::size_t i = 0; i < reference.samples.size(); ++i)
    EXPECT_EQ(op.joints()->joints.samples[i].q, reference.samples[i].q) << i;

  // With the approach and retreat (the default): the same path's joints between them,
  // every sample naming its phase, tool samples and joint samples one for one, and the
  // JOINTS.json the controller gets read by the link's reader as before, sample for sample.
  // (Without the collision check: on this branch, from 5 cm above this path link 2 comes
  // within 17.6 mm of the hull; with it another branch is chosen,
  // TheBranchIsChosenForTheWholeMotionWithItsApproachAndRetreat asserts it.)
  ArmSetup with_approach;
  with_approach.collision.reset();
  op.set_arm(with_approach);
  const Result whole = op.solve();
  ASSERT_TRUE(whole.ok()) << whole.message;
  ASSERT_EQ(whole.details.size(), 4u);
  EXPECT_EQ(whole.details[2].rfind("collisions: not checked", 0), 0u) << whole.details[2];
  EXPECT_EQ(whole.details[1].rfind("approach: 0.050 m along a in ", 0), 0u) << whole.details[1];
  const auto joints = op.joints();
  ASSERT_EQ(joints->timed.samples.size(), joints->joints.samples.size());
  std::size_t first_path = 0;
  while (joints->joints.samples[first_path].phase == arm::Phase::kApproach) ++first_path;
  ASSERT_GT(first_path, 0u);
  for (std::size_t i = 0; i + 1 < reference.samples.size(); ++i) {
    const arm::JointSample& s = joints->joints.samples[first_path + i];
    EXPECT_EQ(s.phase, arm::Phase::kPath) << i;
    EXPECT_EQ(s.q, reference.samples[i].q) << i;
    EXPECT_EQ(joints->timed.samples[first_path + i].phase, arm::Phase::kPath) << i;
  }
  EXPECT_EQ(joints->joints.samples.back().phase, arm::Phase::kRetreat);
  const std::string text = joints_json(*joints);
  const link::ReceivedDocument doc = link::read_document(
      std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), "joints.json");
  ASSERT_EQ(doc.setpoints.size(), joints->joints.samples.size());
  for (std::size_t i = 0; i < doc.setpoints.size(); ++i) {
    EXPECT_EQ(doc.setpoints[i].t, joints->joints.samples[i].t) << i;
    EXPECT_EQ(doc.setpoints[i].q[0], joints->joints.samples[i].q[0]) << i;
  }

  // From a mount 3 m away nothing is reachable: published NOT valid, failing at sample 0.
  ArmSetup away;
  away.X_VB = arm::mount_pose(3.0, 0.0, 0.0, 180.0, 0.0, 0.0);
  op.set_arm(away);
  const Result refused = op.solve();
  EXPECT_EQ(refused.status, Status::kFailed);
  EXPECT_EQ(refused.message.rfind("sample 0 (t = 0.000 s): ", 0), 0u) << refused.message;
  ASSERT_TRUE(op.joints());
  EXPECT_FALSE(op.joints()->valid());
}

TEST(Operation, SlowDownIsTimeOptimalAndSaysWhereAndWhy) {
  // The pass far too fast for the arm's joints (1.5 m/s): slowed where they ask.
  Operation op;
  prepare(op, path::PlanMode::kFlat);
  MotionOptions motion;
  motion.timing.speed = 1.5;
  motion.timing.accel = 4.0;
  op.set_motion_options(motion);
  ArmSetup setup;
  setup.slow_down = true;
  setup.approach.standoff = 0.0;  // the path's timing alone
  op.set_arm(setup);
  ASSERT_TRUE(op.plan().ok());
  const Result solved = op.smooth_and_solve();
  ASSERT_TRUE(solved.ok()) << solved.message;
  const auto joints = op.joints();
  ASSERT_TRUE(joints && joints->valid() && joints->time_optimal);
  const arm::TimeOptimalReport& report = *joints->time_optimal;
  EXPECT_NEAR(joints->timed.timing.speed, 1.5, 1e-12);  // the requested speed, not a lowered one
  EXPECT_NEAR(report.duration, joints->timed.duration(), 1e-9);
  EXPECT_NEAR(joints->slow_down_factor, op.timed()->timed.duration() / joints->timed.duration(), 1e-12);
  EXPECT_LT(joints->slow_down_factor, 1.0);
  // The report's lines: the head, one "slow: " line per stretch, a joint named among them.
  std::size_t slow_lines = 0;
  bool head = false, joint = false;
  for (const std::string& line : solved.details) {
    head = head || line.rfind("slow-down: time-optimal under the joint limits, ", 0) == 0;
    if (line.rfind("slow: ", 0) != 0) continue;
    ++slow_lines;
    joint = joint || line.find("joint '") != std::string::npos;
  }
  EXPECT_TRUE(head);
  EXPECT_EQ(slow_lines, report.slow.size());
  EXPECT_TRUE(joint) << report.summary();
  // No slower than the uniform slow-down of the same timed path.
  const arm::SlowDownResult uniform =
      arm::slow_down(*op.arm_model(), setup.X_VB, op.timed()->timed, setup.solve);
  EXPECT_LE(joints->timed.duration(), uniform.timed.duration() * (1 + 1e-3));

  // The same path from its TIMED.json (no SmoothPath): rebuilt from the samples, timed
  // alike. 1 %: the rebuilt spline is within 0.1 mm of the first, its stations differ.
  const std::string file = (std::filesystem::temp_directory_path() / "operation_slow_down_timed.json").string();
  {
    std::ofstream out(file);
    out << timed_json(op.timed()->timed);
  }
  Operation from_file;
  from_file.set_arm(setup);
  ASSERT_TRUE(from_file.load_timed(file).ok());
  const Result again = from_file.solve();
  std::filesystem::remove(file);
  ASSERT_TRUE(again.ok()) << again.message;
  ASSERT_TRUE(from_file.joints() && from_file.joints()->time_optimal);
  EXPECT_NEAR(from_file.joints()->timed.duration(), joints->timed.duration(), 0.01 * joints->timed.duration());
  bool rebuilt = false;
  for (const std::string& line : again.details) rebuilt = rebuilt || line.find("the path rebuilt from ") != std::string::npos;
  EXPECT_TRUE(rebuilt);
  std::printf("slow-down: time-optimal %.3f s (x %.3f overall), uniform %.3f s (x %.3f); from TIMED.json %.3f s\n%s",
              joints->timed.duration(), joints->slow_down_factor, uniform.timed.duration(), uniform.factor,
              from_file.joints()->timed.duration(), report.summary().c_str());
}

TEST(Operation, UploadsOnlyAValidCurrentMotionAndNeverExecutesAStaleOne) {
  link::test_support::ControllerThread controller;
  link::UdpSocket socket(0, "127.0.0.1");
  link::ControllerClient client(socket, controller.endpoint());

  Operation op;
  prepare(op, path::PlanMode::kFlat);
  MotionOptions motion;
  motion.timing.speed = 0.05;
  op.set_motion_options(motion);
  EXPECT_EQ(op.upload(client).status, Status::kNotReady);  // nothing solved yet
  op.set_arm(path_alone());
  ASSERT_TRUE(op.plan().ok());
  ASSERT_TRUE(op.smooth_and_solve().ok());
  EXPECT_EQ(op.execute(client).status, Status::kNotReady);  // nothing uploaded yet

  const Result uploaded = op.upload(client);
  ASSERT_TRUE(uploaded.ok()) << uploaded.message;
  ASSERT_TRUE(op.upload_state() && op.upload_state()->accepted);
  // What went out is the JOINTS.json of the solution, byte for byte.
  const std::string expected = joints_json(*op.joints());
  EXPECT_EQ(std::string(op.upload_state()->bytes.begin(), op.upload_state()->bytes.end()), expected);
  EXPECT_NE(uploaded.details.at(0).find("accepted by 127.0.0.1:"), std::string::npos) << uploaded.details[0];

  // The mount changes after the upload: the controller holds a motion for the old mount,
  // and the operation refuses to run it.
  ArmSetup moved;
  moved.X_VB = arm::mount_pose(0.31, 0.0, -0.25, 180.0, 0.0, 0.0);
  op.set_arm(moved);
  const Result stale = op.execute(client);
  EXPECT_EQ(stale.status, Status::kNotReady);
  EXPECT_NE(stale.message.find("upload"), std::string::npos) << stale.message;

  // STOP works whatever the state.
  const Result stopped = op.stop(client);
  EXPECT_TRUE(stopped.ok()) << stopped.message;
}

TEST(Operation, StatusNames) {
  EXPECT_STREQ(to_string(Status::kOk), "ok");
  EXPECT_STREQ(to_string(Status::kStale), "stale");
  EXPECT_STREQ(to_string(Status::kRefused), "refused");
}

}  // namespace
}  // namespace aimpath::operation

namespace aimpath::operation {
namespace {

TEST(Operation, SolveChecksCollisionsAndAddsTransitsFromStowAndBack) {
  Operation op;
  ASSERT_NO_FATAL_FAILURE(smoothed_flat_pass(op));

  // The hull, and transits from the stow pose and back: valid, in three phases.
  ArmSetup setup;
  setup.collision = collision::Obstacles{};
  setup.collision->hull_box = collision::paper_hull();
  setup.transit_from = collision::paper_arm_stow();
  setup.transit_back = collision::paper_arm_stow();
  setup.approach.standoff = 0.0;  // the path alone, on its elbow-up branch
  op.set_arm(setup);
  const Result solved = op.solve();
  ASSERT_TRUE(solved.ok()) << solved.message;
  const auto joints = op.joints();
  ASSERT_TRUE(joints && joints->transit_in && joints->transit_out && joints->collision);
  const std::size_t path = joints->timed.samples.size();
  const auto& samples = joints->joints.samples;
  ASSERT_EQ(samples.size(), joints->transit_in->samples.size() - 1 + path + joints->transit_out->samples.size() - 1);
  ASSERT_EQ(joints->phases.size(), samples.size());
  EXPECT_EQ(samples.front().q, collision::paper_arm_stow());
  EXPECT_EQ(samples.back().q, collision::paper_arm_stow());
  for (std::size_t i = 1; i < samples.size(); ++i) ASSERT_GT(samples[i].t, samples[i - 1].t) << i;
  EXPECT_EQ(joints->phases.front(), collision::Phase::kTransit);
  EXPECT_EQ(joints->phases[joints->transit_in->samples.size() - 1], collision::Phase::kPath);
  for (std::size_t i = 0; i < samples.size(); ++i) EXPECT_EQ(samples[i].phase, joints->phases[i]) << i;
  EXPECT_EQ(joints->phases.back(), collision::Phase::kTransit);
  EXPECT_TRUE(joints->collision->collision_free());
  bool clearance_line = false;
  for (const std::string& line : solved.details) clearance_line = clearance_line || line.rfind("clearance: smallest ", 0) == 0;
  EXPECT_TRUE(clearance_line);
  EXPECT_EQ(solved.details.back(), "valid: every sample reachable, joints within position, velocity and acceleration "
                                   "limits, clear of the hull");

  // A surface 0.2 m above the path's start: the wrist and the forearm go through it. Refused,
  // naming the phase, the sample and its time, the link and what it hits; published not valid.
  const double z = op.timed()->timed.samples.front().p.z() + 0.2;
  TriangleMesh lid;
  lid.vertices = {Vec3(-5, -5, z), Vec3(5, -5, z), Vec3(5, 5, z), Vec3(-5, 5, z)};
  lid.faces = {Face{0, 1, 2}, Face{0, 2, 3}};
  setup.collision->surface = std::make_shared<const TriangleMesh>(lid);
  setup.transit_from.reset();
  setup.transit_back.reset();
  op.set_arm(setup);
  const Result refused = op.solve();
  EXPECT_EQ(refused.status, Status::kFailed);
  EXPECT_EQ(refused.message.rfind("sample 0 (t = 0.000 s): collision in the path phase: link '", 0), 0u)
      << refused.message;
  EXPECT_NE(refused.message.find("touches or enters the surface (clearance 20.0 mm)"), std::string::npos)
      << refused.message;
  ASSERT_TRUE(op.joints());
  EXPECT_FALSE(op.joints()->valid());
  EXPECT_EQ(op.joints()->issue->kind, arm::ValidationIssue::Kind::kCollision);

  // The same with a transit from stow asked for and the arm known to be there: none is
  // added to a path that collides, and what is said is that collision, not the distance
  // of the path's first sample from where the arm is.
  setup.transit_from = collision::paper_arm_stow();
  setup.validation.q_current = collision::paper_arm_stow();
  op.set_arm(setup);
  const Result kept_out = op.solve();
  EXPECT_EQ(kept_out.status, Status::kFailed);
  EXPECT_EQ(kept_out.message.rfind("sample 0 (t = 0.000 s): collision in the path phase: link '", 0), 0u)
      << kept_out.message;
  ASSERT_TRUE(op.joints());
  EXPECT_FALSE(op.joints()->transit_in);
}

}  // namespace
}  // namespace aimpath::operation

namespace aimpath::operation {
namespace {

TEST(Operation, CollisionsAreCheckedAgainstTheHullByDefaultAndNotCheckedOnlyWhenUnset) {
  Operation op;
  ASSERT_NO_FATAL_FAILURE(smoothed_flat_pass(op));
  ArmSetup setup;
  ASSERT_TRUE(setup.collision && setup.collision->hull_box && !setup.collision->surface);
  EXPECT_EQ(setup.collision->hull_box->size, collision::paper_hull().size);
  EXPECT_EQ(setup.collision->clearance, 0.02);
  setup.approach.standoff = 0.0;
  op.set_arm(setup);
  const Result solved = op.solve();
  ASSERT_TRUE(solved.ok()) << solved.message;
  ASSERT_TRUE(op.joints()->collision);
  EXPECT_TRUE(op.joints()->collision_hull);
  EXPECT_EQ(solved.details.back(), "valid: every sample reachable, joints within position, velocity and acceleration "
                                   "limits, clear of the hull");
  // The hull's exact distance, checked by a checker of its own at the closest sample.
  const collision::MotionPlace& closest = *op.joints()->collision->closest;
  const collision::Checker hull_only(*op.arm_model(), setup.X_VB, default_obstacles());
  EXPECT_NEAR(hull_only
                  .query(op.joints()->joints.samples[closest.sample].q, closest.phase, collision::Pairs::kObstacles)
                  .distance,
              closest.clearance.distance, 1e-9);

  // Unset: nothing checked, and the report says so.
  setup.collision.reset();
  op.set_arm(setup);
  const Result unchecked = op.solve();
  ASSERT_TRUE(unchecked.ok()) << unchecked.message;
  EXPECT_FALSE(op.joints()->collision);
  bool said = false;
  for (const std::string& line : unchecked.details) said = said || line.rfind("collisions: not checked (unsafe", 0) == 0;
  EXPECT_TRUE(said);
}

// The elbow joint's origin in V at joints q (the chain up to it).
Vec3 elbow_at(const arm::ArmModel& model, const Iso3& X_VB, const Eigen::VectorXd& q) {
  arm::ArmModel to_elbow = model;
  to_elbow.joints.resize(2);
  to_elbow.X_LT = model.joints[2].X_PJ;
  to_elbow.collision.clear();
  return arm::forward_kinematics(to_elbow, X_VB, q.head(2)).translation();
}

// Every sample's phase, as the collision stage takes them.
std::vector<collision::Phase> phases_of(const arm::JointTrajectory& joints) {
  std::vector<collision::Phase> phases;
  for (const arm::JointSample& s : joints.samples) phases.push_back(s.phase);
  return phases;
}

// The flat pass: on the branch that fits the path best by itself (elbow up, clear of the
// hull all along the path), the approach from 5 cm above its start lifts link 2 to 17.6 mm
// from the hull; the elbow-down branch is clear all the way. The branch is chosen on the
// whole motion, and the choice is checked here by the collision stage on its own.
TEST(Operation, TheBranchIsChosenForTheWholeMotionWithItsApproachAndRetreat) {
  Operation op;
  ASSERT_NO_FATAL_FAILURE(smoothed_flat_pass(op));
  const std::shared_ptr<const arm::ArmModel> held = op.arm_model();
  const arm::ArmModel& model = *held;
  ArmSetup setup;  // the hull of Table 1, 2 cm, the approach and retreat 5 cm
  ASSERT_EQ(setup.approach.standoff, 0.05);
  const collision::Checker hull(model, setup.X_VB, default_obstacles());

  // The branch the path alone picks (clear of the hull at every path sample), then its
  // approach and retreat: the approach hits the hull.
  arm::SolveOptions path_only;
  path_only.collision_free = [&](const Eigen::VectorXd& q) { return hull.clear(Iso3::Identity(), q, collision::Phase::kPath); };
  const motion::TimedTrajectory& timed = op.timed()->timed;
  arm::TimeOptimalOptions timing;
  timing.solve = path_only;
  const arm::ToolJointMotion by_path = arm::with_approach_and_retreat(
      model, setup.X_VB, {timed, arm::solve_joint_trajectory(model, setup.X_VB, timed, path_only)}, setup.approach,
      false, timing);
  std::vector<collision::Phase> phases = phases_of(by_path.joints);
  const collision::MotionCheck by_path_check = collision::check_motion(hull, by_path.joints.samples, phases);
  ASSERT_FALSE(by_path_check.collision_free());
  EXPECT_EQ(by_path_check.first_hit->phase, collision::Phase::kApproach);
  EXPECT_EQ(by_path_check.first_hit->clearance.link, "link2");
  EXPECT_EQ(by_path_check.first_hit->clearance.obstacle, "hull");
  const Vec3 elbow_up = elbow_at(model, setup.X_VB, by_path.joints.samples.front().q);

  op.set_arm(setup);
  const Result solved = op.solve();
  ASSERT_TRUE(solved.ok()) << solved.message;
  const arm::JointTrajectory& joints = op.joints()->joints;
  ASSERT_EQ(joints.samples.front().phase, arm::Phase::kApproach);
  ASSERT_EQ(joints.samples.back().phase, arm::Phase::kRetreat);
  // Independently: the whole motion keeps the margin from the hull, between the samples
  // too, and is within the limits; on another branch (the elbow 0.3 m or more lower).
  phases = phases_of(joints);
  const collision::MotionCheck check = collision::check_motion(hull, joints.samples, phases);
  EXPECT_TRUE(check.collision_free()) << check.message();
  EXPECT_GE(check.closest->clearance.distance, 0.02);
  EXPECT_FALSE(arm::find_violation(model, joints, setup.validation)) << arm::find_violation(model, joints, setup.validation)->message();
  const Vec3 elbow = elbow_at(model, setup.X_VB, joints.samples.front().q);
  EXPECT_LT(elbow.z(), elbow_up.z() - 0.3) << elbow.transpose() << " vs " << elbow_up.transpose();

  // A post (a vertical square 0.12 m wide, the scan's surface) where the elbow-down
  // branch's elbow is halfway along the path: now no branch is clear all the way, and
  // the verdict is the best branch's, the elbow-up one's approach into the hull.
  const Vec3 e = elbow_at(model, setup.X_VB, joints.samples[joints.samples.size() / 2].q);
  auto post = std::make_shared<TriangleMesh>();
  post->vertices = {e + Vec3(0, -0.06, -0.06), e + Vec3(0, 0.06, -0.06), e + Vec3(0, 0.06, 0.06), e + Vec3(0, -0.06, 0.06)};
  post->faces = {Face{0, 1, 2}, Face{0, 2, 3}};
  ArmSetup blocked = setup;
  blocked.collision->surface = post;
  op.set_arm(blocked);
  const Result refused = op.solve();
  EXPECT_EQ(refused.status, Status::kFailed);
  EXPECT_NE(refused.message.find("collision in the approach phase"), std::string::npos) << refused.message;
  EXPECT_NE(refused.message.find("link 'link2' is 17.6 mm from the hull (clearance 20.0 mm)"), std::string::npos)
      << refused.message;
}

TEST(Operation, PlaceKeepsTheArmClearOfWhatTheCollisionBlindPoseHits) {
  Operation op;
  prepare(op, path::PlanMode::kFlat);
  ASSERT_TRUE(op.plan().ok());
  arm::PlaceOptions options;
  options.bounds = arm::PlaceBounds{0.3, 0.3, 0.1, 0.0};
  // Collision-blind: no collision check at all.
  ArmSetup blind;
  blind.collision.reset();
  op.set_arm(blind);
  const Result free = op.place(options);
  ASSERT_TRUE(free.ok()) << free.message;
  const arm::PlaceResult blind_place = *op.reach_result()->place;
  EXPECT_FALSE(blind_place.collisions_checked);

  // A post (a vertical square 0.12 m wide) where the elbow is at the first point from the
  // blind pose, in the current vehicle frame.
  const std::shared_ptr<const arm::ArmModel> held = op.arm_model();
  const arm::ArmModel& model = *held;
  const Iso3 X_VBm = blind_place.X_VVm * blind.X_VB;
  const Eigen::VectorXd q0 = blind_place.reach.points.front().q;
  ASSERT_EQ(q0.size(), 5);
  arm::ArmModel to_elbow = model;  // the chain up to the elbow joint's origin
  to_elbow.joints.resize(2);
  to_elbow.X_LT = model.joints[2].X_PJ;
  to_elbow.collision.clear();
  const Vec3 elbow = arm::forward_kinematics(to_elbow, X_VBm, q0.head(2)).translation();
  auto post = std::make_shared<TriangleMesh>();
  post->vertices = {elbow + Vec3(0, -0.06, -0.06), elbow + Vec3(0, 0.06, -0.06), elbow + Vec3(0, 0.06, 0.06),
                    elbow + Vec3(0, -0.06, 0.06)};
  post->faces = {Face{0, 1, 2}, Face{0, 2, 3}};
  collision::Obstacles obstacles = default_obstacles();
  obstacles.surface = post;
  // Checked by the collision stage on its own: the blind pose puts the elbow in the post.
  const auto check = [&](const arm::PlaceResult& p) {
    collision::Obstacles moved = obstacles;
    moved.hull_box->X_VH = p.X_VVm * moved.hull_box->X_VH;  // the hull moves with the vehicle
    const collision::Checker checker(model, p.X_VVm * blind.X_VB, moved);
    std::size_t hits = 0;
    for (const arm::ReachPoint& point : p.reach.points) hits += checker.query(point.q, collision::Phase::kPath).collision;
    return hits;
  };
  EXPECT_GT(check(blind_place), 0u);

  ArmSetup seeing;
  seeing.collision = obstacles;
  op.set_arm(seeing);
  const Result placed = op.place(options);
  ASSERT_TRUE(placed.ok()) << placed.message;
  const arm::PlaceResult& p = *op.reach_result()->place;
  EXPECT_TRUE(p.collisions_checked);
  EXPECT_TRUE(p.found);
  EXPECT_GT((p.move_xyz - blind_place.move_xyz).norm(), 1e-3);
  EXPECT_EQ(check(p), 0u);
  ASSERT_EQ(placed.details.size(), 3u);
  EXPECT_NE(placed.details[1].find("clear at every point of the hull and the surface"), std::string::npos)
      << placed.details[1];
  EXPECT_TRUE(p.verified);
  EXPECT_EQ(placed.details[2].rfind("verified: the whole motion from the moved vehicle", 0), 0u) << placed.details[2];
}

}  // namespace
}  // namespace aimpath::operation

namespace aimpath::operation {
namespace {

// The plan's TRAJ.json in a file of the temporary folder; its path.
std::string write_plan(const Operation& op, const std::string& name, const Iso3& X_VVm = Iso3::Identity()) {
  const std::string file = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream out(file);
  out << moved_trajectory_json(*op.plan_result(), X_VVm);
  return file;
}

// The whole motion from the vehicle moved by X_VVm, as an operator runs it there: the moved
// trajectory (TRAJ.json as `reach --moved` writes it) smoothed and solved by an operation of
// its own, the obstacles in the moved frame (the hull moves with the vehicle, the scan does
// not), then checked by the collision stage and the limits' validation here.
struct FromThere {
  bool solved = false;
  std::string message;
  std::optional<collision::MotionCheck> check;
  std::optional<arm::ValidationIssue> violation;
};
FromThere run_from_there(const Operation& op, const Iso3& X_VVm, const collision::Obstacles& obstacles_V,
                         const MotionOptions& motion, const std::string& name) {
  const std::string file = write_plan(op, name, X_VVm);
  collision::Obstacles in_Vm = obstacles_V;
  if (obstacles_V.surface) {
    auto mesh = std::make_shared<TriangleMesh>(*obstacles_V.surface);
    for (Vec3& v : mesh->vertices) v = X_VVm.inverse() * v;
    in_Vm.surface = mesh;
  }
  Operation there;
  ArmSetup setup;
  setup.collision = in_Vm;
  there.set_arm(setup);
  there.set_motion_options(motion);
  FromThere out;
  if (!there.load_trajectory(file).ok()) return out;
  std::filesystem::remove(file);
  const Result r = there.smooth_and_solve();
  out.solved = r.ok();
  out.message = r.message;
  if (!there.joints()) return out;
  const arm::JointTrajectory& joints = there.joints()->joints;
  const collision::Checker checker(*there.arm_model(), setup.X_VB, in_Vm);
  out.check = collision::check_motion(checker, joints.samples, phases_of(joints));
  out.violation = arm::find_violation(*there.arm_model(), joints, setup.validation);
  return out;
}

// The flat pass through its two targets alone: posts (small squares, the scan's surface)
// where link 3 is halfway along the path from the pose the point-wise search picks, on
// every branch the motion from there could take. No point's joints come near them, so the
// point-wise search keeps that pose; the swept motion between the points runs the forearm
// into a post. place() verifies the whole motion and moves on to a pose from which it is
// clear, and an operation run from there (and the collision stage on its own) says so.
TEST(Operation, PlaceVerifiesTheWholeMotionAndLeavesAPoseWhoseSweepHitsAPost) {
  Operation op;
  prepare(op, path::PlanMode::kFlat);
  PlanOptions plan = op.plan_options();
  plan.step = 0.0;  // the two targets only
  op.set_plan_options(plan);
  MotionOptions motion;
  motion.timing.speed = 0.05;
  op.set_motion_options(motion);
  ASSERT_TRUE(op.plan().ok());
  ASSERT_EQ(op.plan_result()->document.trajectory.points.size(), 2u);
  const std::shared_ptr<const arm::ArmModel> held = op.arm_model();
  const arm::ArmModel& model = *held;
  const path::Trajectory& trajectory = op.plan_result()->document.trajectory;
  arm::PlaceOptions options;
  options.bounds = arm::PlaceBounds{0.3, 0.3, 0.1, 0.0};
  ArmSetup setup;

  // The point-wise search's pick, with a collision hook of the collision stage's own.
  const auto point_wise = [&](const collision::Obstacles& obstacles) {
    const collision::Checker checker(model, setup.X_VB, obstacles);
    arm::PlaceOptions o = options;
    o.collision_free = [&](const Iso3& X_VVm, const Eigen::VectorXd& q, long) {
      return checker.clear(X_VVm, q, collision::Phase::kPath);
    };
    return arm::find_place(model, setup.X_VB, trajectory, o);
  };
  const collision::Obstacles hull = default_obstacles();
  const arm::PlaceResult open = point_wise(hull);
  ASSERT_TRUE(open.found);
  const FromThere open_run = run_from_there(op, open.X_VVm, hull, motion, "place_open.json");
  ASSERT_TRUE(open_run.solved) << open_run.message;

  // The posts (vertical squares 2 cm wide), in V: where the forearm's middle is halfway
  // along the motion from there, on the branch the motion is solved on; again while a branch
  // clear of the posts is left (at most 4: elbow up and down, each with its wrist flipped).
  collision::Obstacles posted = hull;
  auto posts = std::make_shared<TriangleMesh>();
  for (int round = 0; round < 4; ++round) {
    Operation there;
    ArmSetup s;
    if (!posts->faces.empty()) s.collision->surface = posts;  // in V: the test's pose moves only the hull
    s.X_VB = open.X_VVm * setup.X_VB;
    s.collision->hull_box->X_VH = open.X_VVm * s.collision->hull_box->X_VH;
    there.set_arm(s);
    there.set_motion_options(motion);
    const std::string file = write_plan(op, "place_post.json");
    ASSERT_TRUE(there.load_trajectory(file).ok());
    std::filesystem::remove(file);
    if (!there.smooth_and_solve().ok()) break;  // no branch left clear
    const arm::JointTrajectory& joints = there.joints()->joints;
    std::size_t first = 0, last = 0;
    for (std::size_t i = 0; i < joints.samples.size(); ++i)
      if (joints.samples[i].phase == arm::Phase::kPath) {
        if (last == 0) first = i;
        last = i;
      }
    const Eigen::VectorXd& q = joints.samples[(first + last) / 2].q;
    arm::ArmModel to_wrist = model;  // the chain up to the wrist's origin
    to_wrist.joints.resize(3);
    to_wrist.X_LT = model.joints[3].X_PJ;
    to_wrist.collision.clear();
    const Vec3 forearm =
        0.5 * (elbow_at(model, s.X_VB, q) + arm::forward_kinematics(to_wrist, s.X_VB, q.head(3)).translation());
    const auto base = static_cast<std::uint32_t>(posts->vertices.size());
    for (const Vec3& corner : {Vec3(0, -0.01, -0.01), Vec3(0, 0.01, -0.01), Vec3(0, 0.01, 0.01), Vec3(0, -0.01, 0.01)})
      posts->vertices.push_back(forearm + corner);
    posts->faces.push_back(Face{base, base + 1, base + 2});
    posts->faces.push_back(Face{base, base + 2, base + 3});
  }
  ASSERT_FALSE(posts->faces.empty());
  posted.surface = posts;

  // Point-wise, the post changes nothing: the same pose, clear at every point.
  const arm::PlaceResult blind = point_wise(posted);
  ASSERT_TRUE(blind.found);
  EXPECT_EQ(blind.move_xyz, open.move_xyz);
  const FromThere blind_run = run_from_there(op, blind.X_VVm, posted, motion, "place_blind.json");
  ASSERT_TRUE(blind_run.check);
  EXPECT_FALSE(blind_run.check->collision_free());
  EXPECT_FALSE(blind_run.solved);
  ASSERT_TRUE(blind_run.check->first_hit);
  EXPECT_EQ(blind_run.check->first_hit->phase, collision::Phase::kPath);

  // place() verifies the whole motion: another pose, whose motion is clear and valid.
  setup.collision = posted;
  op.set_arm(setup);
  const Result placed = op.place(options);
  ASSERT_TRUE(placed.ok()) << placed.message;
  const arm::PlaceResult& p = *op.reach_result()->place;
  EXPECT_TRUE(p.found);
  EXPECT_TRUE(p.verified);
  EXPECT_GE(p.verified_candidates, 2u);
  EXPECT_GT((p.move_xyz - blind.move_xyz).norm(), 1e-3);
  const FromThere run = run_from_there(op, p.X_VVm, posted, motion, "place_verified.json");
  EXPECT_TRUE(run.solved) << run.message;
  ASSERT_TRUE(run.check);
  EXPECT_TRUE(run.check->collision_free()) << run.check->message();
  EXPECT_FALSE(run.violation) << run.violation->message();
  ASSERT_EQ(placed.details.size(), 3u);
  EXPECT_EQ(placed.details[2].rfind("verified: the whole motion from the moved vehicle is valid", 0), 0u)
      << placed.details[2];
  EXPECT_NE(placed.details[2].find("clear of the hull and the surface between the samples too; " +
                                   std::to_string(p.verified_candidates) + " poses verified"),
            std::string::npos)
      << placed.details[2];
}

}  // namespace
}  // namespace aimpath::operation
