// The console's panel logic without a window: the target list, undo and clear, what is
// enabled, the check's VALID / NOT VALID state, execute only when valid and confirmed,
// STOP always; the worker thread keeps the caller free.
#include "aimpath/gui/console_model.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <unistd.h>

#include "../link/controller_thread.hpp"
#include "aimpath/arm/arm_model.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/path/targets.hpp"

namespace aimpath::gui {
namespace {

// The bottom 1.45 m below the vehicle, where the paper's arm at its default mount reaches
// a pass from (0.7, -0.2) to (0.9, 0.2) (tests/operation).
constexpr double kBottomZ = -1.45;
const Vec3 kCamera_V(0.30, 0.0, -0.30);
constexpr double kGeometryTolerance = 1e-9;  // rounding of the ray-triangle test

std::filesystem::path bottom_mesh_file() {
  const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                     ("aimpath_console_bottom_" + std::to_string(::getpid()) + ".ply");
  TriangleMesh mesh;
  const int n = 11;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) mesh.vertices.emplace_back(0.3 + 0.1 * i, -0.5 + 0.1 * j, kBottomZ);
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const std::uint32_t a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      mesh.faces.push_back({a, b, d});
      mesh.faces.push_back({a, d, c});
    }
  io::write_ply(file, mesh);
  return file;
}

void aim_at(ConsoleModel& model, double x, double y) {
  const auto [pan, tilt] = path::pan_tilt_deg_towards(kCamera_V, Vec3(x, y, kBottomZ));
  model.set_pan_tilt(pan, tilt);
}

class ConsoleModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    file_ = bottom_mesh_file();
    model_.set_camera_position(kCamera_V);
  }
  void TearDown() override { std::filesystem::remove(file_); }
  void load() {
    model_.load(file_.string());
    model_.wait_idle();
    ASSERT_TRUE(model_.result_of("load") && model_.result_of("load")->ok()) << model_.result_of("load")->message;
  }
  std::filesystem::path file_;
  ConsoleModel model_;
};

TEST_F(ConsoleModelTest, TargetsAreWhereTheCameraAxisMeetsTheScan) {
  load();
  ASSERT_TRUE(model_.scene());
  aim_at(model_, 0.7, -0.2);
  ASSERT_TRUE(model_.aim_point());
  EXPECT_LT((*model_.aim_point() - Vec3(0.7, -0.2, kBottomZ)).norm(), 1e-6);
  EXPECT_TRUE(model_.set_target());
  aim_at(model_, 0.9, 0.2);
  EXPECT_TRUE(model_.set_target());
  const std::vector<TargetRow> rows = model_.targets();
  ASSERT_EQ(rows.size(), 2u);
  ASSERT_TRUE(rows[1].point_V);
  const Plane plane{-Vec3::UnitZ(), -kBottomZ};
  EXPECT_LT((*rows[1].point_V - path::target_on_plane(plane, rows[1].indication)).norm(), kGeometryTolerance);
  EXPECT_NEAR(rows[1].pan_deg, model_.pan_deg(), 0.0);
  EXPECT_EQ(model_.operation().indications().size(), 2u);

  EXPECT_TRUE(model_.undo());
  EXPECT_EQ(model_.targets().size(), 1u);
  EXPECT_EQ(model_.operation().indications().size(), 1u);
  model_.clear();
  EXPECT_TRUE(model_.targets().empty());
  EXPECT_TRUE(model_.operation().indications().empty());
  EXPECT_FALSE(model_.undo());  // nothing left to undo
}

TEST_F(ConsoleModelTest, PanTiltIsWrappedAndClamped) {
  model_.set_pan_tilt(190.0, 120.0);
  EXPECT_NEAR(model_.pan_deg(), -170.0, 1e-12);
  EXPECT_EQ(model_.tilt_deg(), 90.0);
  model_.nudge_pan_tilt(-20.0, -200.0);
  EXPECT_NEAR(model_.pan_deg(), 170.0, 1e-12);
  EXPECT_EQ(model_.tilt_deg(), -90.0);
}

TEST_F(ConsoleModelTest, PlanIsEnabledWithAScanAndTargetsAndRunsOnTheWorker) {
  EXPECT_FALSE(model_.can_plan());  // no scan, no targets
  EXPECT_FALSE(model_.plan());
  load();
  EXPECT_FALSE(model_.can_plan());  // no targets
  aim_at(model_, 0.7, -0.2);
  model_.set_target();
  EXPECT_TRUE(model_.can_plan());
  EXPECT_FALSE(model_.can_check());
  PlanForm form;
  form.mode = "flat";
  form.step = 0.02;
  ASSERT_EQ(model_.set_form(form), "");
  aim_at(model_, 0.9, 0.2);
  model_.set_target();
  ASSERT_TRUE(model_.plan());
  model_.wait_idle();
  const auto r = model_.result_of("plan");
  ASSERT_TRUE(r && r->ok()) << r->message;
  ASSERT_FALSE(r->details.empty());
  EXPECT_EQ(r->details[0], "mode: flat (requested)");
  EXPECT_EQ(model_.mode_explanation(), "The flat mode ran because it was asked for.");
  EXPECT_TRUE(model_.operation().plan_result());
  EXPECT_TRUE(model_.can_check());
  EXPECT_EQ(model_.validation(), Validation::kNotChecked);
  EXPECT_EQ(model_.validation_text(), "not checked");
  // A new target discards the plan.
  model_.set_target();
  EXPECT_FALSE(model_.operation().plan_result());
  EXPECT_FALSE(model_.can_check());
}

TEST_F(ConsoleModelTest, AutoExplainsItsDecisionInWords) {
  load();
  aim_at(model_, 0.7, -0.2);
  model_.set_target();
  aim_at(model_, 0.9, 0.2);
  model_.set_target();
  EXPECT_EQ(model_.mode_explanation(), "");  // no plan yet
  ASSERT_TRUE(model_.plan());                // auto on a flat bottom: flat
  model_.wait_idle();
  ASSERT_TRUE(model_.result_of("plan")->ok()) << model_.result_of("plan")->message;
  const path::PlanResult& r = *model_.operation().plan_result()->result;
  ASSERT_EQ(r.mode, path::Mode::kFlat);
  ASSERT_EQ(r.reason.rfind("plane fit flat: ", 0), 0u) << r.reason;
  EXPECT_EQ(model_.mode_explanation(), "Auto chose flat: the fitted plane is within the flatness limits (" +
                                           r.reason.substr(16) + "), so the path lies on the plane.");
}

TEST_F(ConsoleModelTest, TheFormCarriesTheCommandLinesTemplateTimingAndArmOptions) {
  PlanForm form;
  form.mode = "template";
  form.template_points = "/nonexistent/points.csv";
  const std::string missing = model_.set_form(form);
  EXPECT_NE(missing.find("/nonexistent/points.csv"), std::string::npos) << missing;
  const std::filesystem::path csv = std::filesystem::temp_directory_path() /
                                    ("aimpath_console_points_" + std::to_string(::getpid()) + ".csv");
  {
    std::ofstream out(csv);
    out << "x,y\n0,0\n0.1,0.02\n0.2,0\n";
  }
  form.template_points = csv.string();
  form.template_length = 0.2;
  form.skip_off_surface = true;
  form.slow_down = true;
  EXPECT_EQ(model_.set_form(form), "");
  std::filesystem::remove(csv);
  const operation::PlanOptions options = model_.operation().plan_options();
  EXPECT_EQ(options.mode, path::PlanMode::kTemplate);
  ASSERT_TRUE(options.template_length);
  EXPECT_EQ(*options.template_length, 0.2);
  EXPECT_TRUE(options.skip_off_surface);
  EXPECT_TRUE(model_.operation().arm_setup().slow_down);
  form.template_length = -1.0;
  EXPECT_EQ(model_.set_form(form), "template length: expected a number >= 0 (0: |A1A2|)");

  ArmForm arm;
  arm.mount = "0.3 0 -0.8 180 0";
  EXPECT_EQ(model_.set_arm_form(arm), "mount: expected \"x y z roll pitch yaw\" (6 numbers: m, deg), found 5");
  arm.mount = "0.3 0 -0.8 180 0 x";
  EXPECT_EQ(model_.set_arm_form(arm), "mount: yaw: 'x' is not a finite number");
  arm.mount = "0.4, 0.1, -0.7, 180, 0, 90";
  arm.urdf = "/nonexistent/arm.urdf";
  EXPECT_NE(model_.set_arm_form(arm).find("/nonexistent/arm.urdf"), std::string::npos);
  EXPECT_EQ(model_.arm_form().urdf, "");  // unchanged
  arm.urdf.clear();
  ASSERT_EQ(model_.set_arm_form(arm), "");
  EXPECT_LT((model_.operation().arm_setup().X_VB.matrix() - arm::mount_pose(0.4, 0.1, -0.7, 180, 0, 90).matrix()).norm(),
            1e-15);
  EXPECT_EQ(model_.operation().arm_model()->name, arm::paper_arm().name);
  EXPECT_EQ(model_.arm_form().mount, arm.mount);
}

TEST_F(ConsoleModelTest, TheTemplatePreviewIsTheCurveOverTheTargetsDistance) {
  load();
  EXPECT_TRUE(model_.template_preview().empty());  // not template mode
  aim_at(model_, 0.7, -0.2);
  model_.set_target();
  aim_at(model_, 0.9, 0.2);
  model_.set_target();
  PlanForm form;
  form.mode = "template";
  form.template_expression = "0.1*x + 0.02";
  ASSERT_EQ(model_.set_form(form), "");
  const std::vector<Eigen::Vector2d> preview = model_.template_preview();
  ASSERT_EQ(preview.size(), 201u);
  const double length = (Vec3(0.9, 0.2, kBottomZ) - Vec3(0.7, -0.2, kBottomZ)).norm();  // |A1A2| on the bottom
  EXPECT_NEAR(preview.back().x(), length, 1e-6);
  for (const Eigen::Vector2d& p : preview) EXPECT_NEAR(p.y(), 0.1 * p.x() + 0.02, 1e-12);
  form.template_length = 0.5;
  ASSERT_EQ(model_.set_form(form), "");
  EXPECT_NEAR(model_.template_preview().back().x(), 0.5, 1e-12);
}

TEST_F(ConsoleModelTest, FormErrorsAreOneLineAndLeaveTheFormAsItWas) {
  PlanForm form;
  form.mode = "template";
  EXPECT_EQ(model_.set_form(form), "template mode needs a template expression or a file of template points");
  form.template_expression = "0.05*sin(";
  EXPECT_FALSE(model_.set_form(form).empty());
  form.mode = "sideways";
  EXPECT_NE(model_.set_form(form).find("mode 'sideways'"), std::string::npos);
  form = PlanForm{};
  form.step = -1.0;
  EXPECT_EQ(model_.set_form(form), "step: expected a number >= 0");
  EXPECT_EQ(model_.form().mode, "auto");
  form = PlanForm{};
  form.mode = "template";
  form.template_expression = "0.05*sin(20*x)";
  EXPECT_EQ(model_.set_form(form), "");
  EXPECT_EQ(model_.operation().plan_options().mode, path::PlanMode::kTemplate);
}

TEST_F(ConsoleModelTest, ExecuteOnlyWhenValidConnectedAndConfirmed) {
  link::test_support::ControllerThread controller;
  load();
  aim_at(model_, 0.7, -0.2);
  model_.set_target();
  aim_at(model_, 0.9, 0.2);
  model_.set_target();
  // The path alone (on the branch fitting this line best, elbow up; an approach from 5 cm
  // above its start would take the elbow-down branch, clear of the hull).
  operation::ArmSetup setup = model_.operation().arm_setup();
  setup.approach.standoff = 0.0;
  model_.operation().set_arm(setup);
  PlanForm form;
  form.mode = "flat";
  form.step = 0.02;
  ASSERT_EQ(model_.set_form(form), "");
  ASSERT_TRUE(model_.plan());
  model_.wait_idle();
  EXPECT_FALSE(model_.can_execute());  // not checked
  ASSERT_TRUE(model_.check());
  model_.wait_idle();
  ASSERT_EQ(model_.validation(), Validation::kValid) << model_.validation_text();
  EXPECT_EQ(model_.validation_text().rfind("VALID: valid: ", 0), 0u) << model_.validation_text();
  const auto reach = model_.operation().reach_result();
  ASSERT_TRUE(reach);
  EXPECT_EQ(reach->report.points.size(), model_.operation().plan_result()->document.trajectory.points.size());
  EXPECT_FALSE(model_.can_execute());  // not connected
  EXPECT_FALSE(model_.request_execute());
  EXPECT_NE(model_.connect("no-port"), "");
  ASSERT_EQ(model_.connect(controller.endpoint().to_string()), "");
  EXPECT_TRUE(model_.can_execute());
  EXPECT_FALSE(model_.confirm_execute());  // nothing asked yet
  ASSERT_TRUE(model_.request_execute());
  EXPECT_TRUE(model_.awaiting_confirmation());
  EXPECT_FALSE(model_.can_execute());  // while asking
  model_.cancel_execute();
  EXPECT_FALSE(model_.awaiting_confirmation());
  ASSERT_TRUE(model_.request_execute());
  ASSERT_TRUE(model_.confirm_execute());
  model_.wait_idle();
  const auto run = model_.result_of("execute");
  ASSERT_TRUE(run && run->ok()) << run->message;
  EXPECT_TRUE(model_.operation().upload_state() && model_.operation().upload_state()->accepted);
  ASSERT_TRUE(model_.controller_status());

  // Changing the targets discards the check: no longer valid, execute disabled.
  EXPECT_TRUE(model_.undo());
  EXPECT_EQ(model_.validation(), Validation::kNotChecked);
  EXPECT_FALSE(model_.can_execute());
  EXPECT_FALSE(model_.request_execute());

  // STOP is always enabled and reaches the controller.
  EXPECT_TRUE(model_.can_stop());
  model_.stop();
  for (int i = 0; i < 5000 && model_.log().back().rfind("stop: ", 0) != 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(model_.log().back().rfind("stop: ok", 0), 0u) << model_.log().back();
  // STOP leaves the controller in HOLD; ARM re-arms it (READY: its trajectory stays accepted).
  ASSERT_TRUE(model_.controller_status());
  EXPECT_EQ(model_.controller_status()->state, link::ControllerState::kHold);
  EXPECT_TRUE(model_.can_rearm());
  ASSERT_TRUE(model_.rearm());
  for (int i = 0; i < 5000 && model_.log().back().rfind("rearm: ", 0) != 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(model_.log().back(), "rearm: ok: controller " + controller.endpoint().to_string() + " in state READY")
      << model_.log().back();
  EXPECT_EQ(model_.controller_status()->state, link::ControllerState::kReady);
  EXPECT_FALSE(model_.can_rearm());
  ASSERT_TRUE(model_.query_status());
  for (int i = 0; i < 5000 && model_.log().back().rfind("status: ", 0) != 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(model_.log().back(), "status: ok: controller READY");
}

// Live: the joints the controller reports (STATUS with the joint state) are the model's,
// and the check starts the motion there and ends it there (transits from and back to
// them, clear of the hull and the scan), as a controller that checks the first sample
// against its encoders requires.
TEST_F(ConsoleModelTest, LiveTheCheckStartsWhereTheControllerReportsTheArm) {
  const std::vector<double> q = {0.05, -0.9, 1.5, 0.0, 0.9}, qd = {0.0, 0.0, 0.0, 0.0, 0.0};
  link::test_support::ControllerThread controller({}, [&](link::Controller& c) { c.set_joint_state(q, qd); });
  ASSERT_EQ(model_.connect(controller.endpoint().to_string()), "");
  EXPECT_FALSE(model_.reported_joints());
  for (int i = 0; i < 200 && !model_.reported_joints(); ++i) {
    model_.poll_status();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const std::optional<Eigen::VectorXd> reported = model_.reported_joints();
  ASSERT_TRUE(reported);
  for (int i = 0; i < 5; ++i) EXPECT_EQ((*reported)[i], q[i]);
  ASSERT_TRUE(model_.reported_joint_speeds());
  EXPECT_EQ(model_.reported_joint_speeds()->norm(), 0.0);
  EXPECT_TRUE(model_.log().empty());  // polling writes no log line

  model_.set_start_at_reported_joints(true);
  load();
  aim_at(model_, 0.7, -0.2);
  model_.set_target();
  aim_at(model_, 0.9, 0.2);
  model_.set_target();
  PlanForm form;
  form.mode = "flat";
  form.step = 0.02;
  ASSERT_EQ(model_.set_form(form), "");
  ASSERT_TRUE(model_.plan());
  model_.wait_idle();
  ASSERT_TRUE(model_.check());
  model_.wait_idle();
  ASSERT_EQ(model_.validation(), Validation::kValid) << model_.validation_text();
  const auto joints = model_.operation().joints();
  ASSERT_TRUE(joints && !joints->joints.samples.empty());
  EXPECT_EQ(joints->joints.samples.front().phase, motion::Phase::kTransit);
  EXPECT_LT((joints->joints.samples.front().q - *reported).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((joints->joints.samples.back().q - *reported).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_F(ConsoleModelTest, LiveWithoutReportedJointsTheCheckIsNotValidSayingWhy) {
  link::test_support::ControllerThread controller;  // knows no joints
  ASSERT_EQ(model_.connect(controller.endpoint().to_string()), "");
  model_.set_start_at_reported_joints(true);
  load();
  aim_at(model_, 0.7, -0.2);
  model_.set_target();
  aim_at(model_, 0.9, 0.2);
  model_.set_target();
  ASSERT_TRUE(model_.plan());
  model_.wait_idle();
  ASSERT_TRUE(model_.check());
  model_.wait_idle();
  EXPECT_EQ(model_.validation(), Validation::kNotValid);
  EXPECT_NE(model_.validation_text().find("reports no joints"), std::string::npos) << model_.validation_text();
  EXPECT_FALSE(model_.can_execute());
}

TEST_F(ConsoleModelTest, ANotValidMotionShowsItsFirstFailingSampleAsTheCommandLineDoes) {
  load();
  aim_at(model_, 0.7, -0.2);
  model_.set_target();
  aim_at(model_, 0.9, 0.2);
  model_.set_target();
  PlanForm form;
  form.mode = "flat";
  form.step = 0.02;
  ASSERT_EQ(model_.set_form(form), "");
  operation::ArmSetup away;  // from 3 m away nothing is reachable
  away.X_VB = arm::mount_pose(3.0, 0.0, 0.0, 180.0, 0.0, 0.0);
  model_.operation().set_arm(away);
  ASSERT_TRUE(model_.plan());
  model_.wait_idle();
  ASSERT_TRUE(model_.check());
  model_.wait_idle();
  ASSERT_EQ(model_.validation(), Validation::kNotValid);
  const auto joints = model_.operation().joints();
  ASSERT_TRUE(joints && joints->issue);
  // `aimpath ik` prints the solve's message: the issue's, "sample K (t = ...): reason".
  EXPECT_EQ(model_.validation_text(), "NOT VALID: " + joints->issue->message());
  EXPECT_EQ(model_.result_of("check")->message, joints->issue->message());
  EXPECT_FALSE(model_.can_execute());
}

TEST_F(ConsoleModelTest, APlanRunsOnTheWorkerWithProgressAndCanBeCancelled) {
  load();
  aim_at(model_, 0.7, -0.2);
  model_.set_target();
  aim_at(model_, 0.9, 0.2);
  model_.set_target();
  std::atomic<int> phases{0};
  std::atomic<bool> off_caller{false};
  const std::thread::id caller = std::this_thread::get_id();
  model_.operation().set_progress_listener([&](const operation::Progress& p) {
    ++phases;
    off_caller = std::this_thread::get_id() != caller;
    if (p.running) model_.cancel();
  });
  ASSERT_TRUE(model_.plan());
  model_.wait_idle();
  model_.operation().set_progress_listener({});
  EXPECT_GT(phases.load(), 0);
  EXPECT_TRUE(off_caller.load());
  ASSERT_TRUE(model_.result_of("plan"));
  EXPECT_EQ(model_.result_of("plan")->status, operation::Status::kCancelled);
  EXPECT_FALSE(model_.operation().plan_result());  // nothing published
  EXPECT_FALSE(model_.busy());
  ASSERT_TRUE(model_.plan());  // the next one starts afresh
  model_.wait_idle();
  EXPECT_TRUE(model_.result_of("plan")->ok()) << model_.result_of("plan")->message;
}

TEST_F(ConsoleModelTest, StopIsAlwaysEnabledAndHarmlessOffline) {
  load();
  EXPECT_TRUE(model_.can_stop());
  model_.stop();  // offline and idle: nothing to stop, no harm
  EXPECT_EQ(model_.log().back(), "STOP");
  EXPECT_FALSE(model_.busy());
  EXPECT_FALSE(model_.connected());
  EXPECT_FALSE(model_.can_rearm());  // offline: nothing to re-arm or ask
  EXPECT_FALSE(model_.rearm());
  EXPECT_FALSE(model_.query_status());
}

}  // namespace
}  // namespace aimpath::gui
