// The console window, shared by its files (console.cpp: the frame loop, input, the
// script and the view; console_scene.cpp: what the 3D view and the camera show;
// console_panels.cpp: the panels). Internal: not installed.
#pragma once

#include "aimpath/gui/console.hpp"

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <numeric>
#include <optional>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "aimpath/core/atomic_file.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/arm/ik.hpp"
#include "aimpath/gui/arm_pose.hpp"
#include "aimpath/gui/camera_view.hpp"
#include "aimpath/gui/camera_worker.hpp"
#include "aimpath/gui/colour_scale.hpp"
#include "aimpath/gui/gamepad.hpp"
#include "aimpath/gui/console_model.hpp"
#include "aimpath/gui/mesh_lod.hpp"
#ifdef AIMPATH_GUI_HAS_SIM
#include "aimpath/gui/live_sim.hpp"
#endif
#include "aimpath/gui/script.hpp"
#include "aimpath/gui/view_math.hpp"
#include "aimpath/link/wire.hpp"
#include "aimpath/operation/documents.hpp"
#include "renderer.hpp"
#include "screenshot.hpp"

namespace aimpath::gui::detail {


using Clock = std::chrono::steady_clock;

// Layout of the window, pixels.
inline constexpr float kPanelWidth = 400.0f;
inline constexpr int kVideoWidth = 320, kVideoHeight = 240;
inline constexpr float kVideoWindowWidth = kVideoWidth + 16.0f, kVideoWindowHeight = kVideoHeight + 60.0f;

// Colours of the 3D view (0..1); the targets' is what the screenshot test looks for.
inline constexpr float kTargetRgb[3] = {1.0f, 0.0f, 1.0f};
inline constexpr float kPathRgb[3] = {1.0f, 0.55f, 0.0f};
inline constexpr float kAxisRgb[3] = {0.0f, 0.9f, 0.9f};
inline constexpr float kReachableRgb[3] = {0.1f, 0.9f, 0.2f};
inline constexpr float kUnreachableRgb[3] = {0.95f, 0.1f, 0.1f};
inline constexpr float kUncheckedRgb[3] = {0.95f, 0.95f, 0.95f};
inline constexpr float kPlaneRgb[3] = {0.55f, 0.6f, 0.75f};
inline constexpr float kArmNowRgb[3] = {0.78f, 0.8f, 0.86f};   // the arm where it is
inline constexpr float kArmPlannedRgb[3] = {1.0f, 0.9f, 0.1f};  // the arm at the planned time

inline ColouredVertex vertex(const Vec3& p, const float* c) {
  return {{float(p.x()), float(p.y()), float(p.z())}, {c[0], c[1], c[2]}};
}

inline ImU32 imgui_colour(const float* c) { return IM_COL32(int(c[0] * 255), int(c[1] * 255), int(c[2] * 255), 255); }

inline std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

inline nlohmann::json matrix_json(const Mat4& m) {
  nlohmann::json a = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(m(r, c));
  return a;
}

struct GlfwSession {
  GlfwSession() {
    if (!glfwInit()) throw ProcessingError("console: cannot start GLFW (is DISPLAY set?)");
  }
  ~GlfwSession() { glfwTerminate(); }
};

class Console {
 public:
  Console(const ConsoleOptions& options, std::optional<Script> script)
      : options_(options), script_(std::move(script)) {}

  int run();

 private:
  void report(const std::string& line) const {
    if (options_.report) options_.report(line);
  }
  void script_failed(const ScriptAction& a, const std::string& what) {
    report(script_->source + ":" + std::to_string(a.line) + ": " + a.verb + ": " + what);
    ++script_failures_;
  }
  void step_script();
  void play(const ScriptAction& a);
  void apply_form(const ScriptAction& a, PlanForm form);
  void sync_scene();
  void sync_overlays();
  void sync_video();
  void start_live();
  void sync_live();
  void report_arm_state(const ScriptAction& a);
  bool camera_settled() const;
  void arm_lines(std::vector<ColouredVertex>& lines, std::vector<ColouredVertex>& joints);
  void poll_gamepad(double dt_s);
  void draw_panels();
  void draw_video_window();
  void draw_stop_window();
  void handle_input();
  void write_view_json(const std::filesystem::path& png) const;
  void set_preset(ViewPreset preset);

  ConsoleOptions options_;
  std::optional<Script> script_;
  std::size_t next_action_ = 0;
  std::optional<ScriptAction> awaiting_;  // a step started by the script, judged when done
  Clock::time_point wait_until_{};
  int script_failures_ = 0;
  std::string pending_screenshot_;
  int screenshot_countdown_ = 0;
  bool quit_after_screenshot_ = false;

  GLFWwindow* window_ = nullptr;
  std::unique_ptr<Renderer> renderer_;
  ConsoleModel model_;
#ifdef AIMPATH_GUI_HAS_SIM
  std::unique_ptr<LiveSim> live_;  // before camera_worker_, whose requests render from it
#endif
  bool live_mode_ = false;
  bool live_scan_set_ = false;
  bool live_failure_reported_ = false;
  Clock::time_point live_since_{}, last_poll_{}, last_video_request_{};
  Clock::time_point action_started_{};     // when the last scripted action was played
  std::optional<ScriptAction> arm_report_;  // arm_state: report when its wait is over
  bool stopped_by_script_ = false;          // stop_after: the awaited step's end is expected
  OrbitView view_;
  bool view_set_ = false;
  bool wireframe_ = false;
  ViewMatrices matrices_;
  int view_x_ = 0, view_y_ = 0, view_w_ = 1, view_h_ = 1;  // the 3D view, from the top-left
  double scene_radius_ = 1.0;

  std::shared_ptr<const SceneMesh> shown_scene_;
  std::shared_ptr<const operation::Scan> shown_scan_;
  std::shared_ptr<const operation::SurfaceModel> shown_surface_;
  std::shared_ptr<const operation::Plan> shown_plan_;
  std::shared_ptr<const operation::Reach> shown_reach_;
  std::vector<Vec3> shown_targets_;
  Vec3 shown_aim_ = Vec3::Constant(std::nan("")), shown_camera_ = Vec3::Constant(std::nan(""));
  bool shown_once_ = false;
  std::optional<Vec3> aim_point_;
  std::size_t scan_faces_ = 0;

  unsigned video_texture_ = 0;
  CameraIntrinsics video_intrinsics_{kVideoWidth, kVideoHeight, 60.0};
  CameraWorker camera_worker_{2};
  std::optional<CameraRequest> video_requested_;  // the newest picture asked for
  std::uint64_t video_requested_id_ = 0, video_seen_ = 0;
  std::uint64_t video_aim_id_ = 0;  // the request made when the aim or the scene last changed
  CameraPose video_pose_;  // the pose of the picture shown (its overlay's)
  bool video_shown_ = false;

  // The arm: the planned pose at planned_time_ s along the joint motion; what is drawn.
  double planned_time_ = 0.0;
  bool show_arm_ = true;
  bool colour_by_accuracy_ = false;
  Eigen::VectorXd shown_q_now_, shown_q_planned_;
  bool shown_show_arm_ = true, shown_by_accuracy_ = false;

  GamepadInput gamepad_;
  int gamepad_id_ = -1;  // the joystick read as a gamepad, -1: none

  PlanForm form_;
  ArmForm arm_form_;
  std::string form_error_, arm_error_;
  char template_points_text_[512] = {};
  char arm_text_[512] = {};
  char tool_link_text_[128] = {};
  char mount_text_[128] = {};
  char load_path_[512] = {};
  char connect_text_[128] = {};
  char template_text_[256] = {};

  bool resynced_ = false;  // this frame rebuilt the mesh, the cloud or the camera picture
  std::vector<double> frame_ms_, frame_cpu_ms_;
};


}  // namespace aimpath::gui::detail
