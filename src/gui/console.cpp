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
#include <filesystem>
#include <memory>
#include <numeric>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "aimpath/core/atomic_file.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/gui/camera_view.hpp"
#include "aimpath/gui/console_model.hpp"
#include "aimpath/gui/mesh_lod.hpp"
#include "aimpath/gui/script.hpp"
#include "aimpath/gui/view_math.hpp"
#include "aimpath/link/wire.hpp"
#include "aimpath/operation/documents.hpp"
#include "renderer.hpp"
#include "screenshot.hpp"

namespace aimpath::gui {
namespace {

using Clock = std::chrono::steady_clock;

// Layout of the window, pixels.
constexpr float kPanelWidth = 400.0f;
constexpr int kVideoWidth = 320, kVideoHeight = 240;
constexpr float kVideoWindowWidth = kVideoWidth + 16.0f, kVideoWindowHeight = kVideoHeight + 60.0f;

// Colours of the 3D view (0..1); the targets' is what the screenshot test looks for.
constexpr float kTargetRgb[3] = {1.0f, 0.0f, 1.0f};
constexpr float kPathRgb[3] = {1.0f, 0.55f, 0.0f};
constexpr float kAxisRgb[3] = {0.0f, 0.9f, 0.9f};
constexpr float kReachableRgb[3] = {0.1f, 0.9f, 0.2f};
constexpr float kUnreachableRgb[3] = {0.95f, 0.1f, 0.1f};
constexpr float kUncheckedRgb[3] = {0.95f, 0.95f, 0.95f};
constexpr float kPlaneRgb[3] = {0.55f, 0.6f, 0.75f};

ColouredVertex vertex(const Vec3& p, const float* c) {
  return {{float(p.x()), float(p.y()), float(p.z())}, {c[0], c[1], c[2]}};
}

ImU32 imgui_colour(const float* c) { return IM_COL32(int(c[0] * 255), int(c[1] * 255), int(c[2] * 255), 255); }

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

nlohmann::json matrix_json(const Mat4& m) {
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
  Vec3 shown_aim_ = Vec3::Constant(std::nan(""));
  std::optional<Vec3> aim_point_;
  std::size_t scan_faces_ = 0;

  unsigned video_texture_ = 0;
  CameraIntrinsics video_intrinsics_{kVideoWidth, kVideoHeight, 60.0};
  CameraPose video_pose_;
  const SceneMesh* video_scene_ = nullptr;
  bool video_valid_ = false;

  PlanForm form_;
  std::string form_error_;
  char load_path_[512] = {};
  char connect_text_[128] = {};
  char template_text_[256] = {};

  bool resynced_ = false;  // this frame rebuilt the mesh, the cloud or the camera picture
  std::vector<double> frame_ms_, frame_cpu_ms_;
};

double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
}

std::string percentiles(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  const double mean = std::accumulate(ms.begin(), ms.end(), 0.0) / double(ms.size());
  return "mean " + fixed(mean, 1) + " ms, median " + fixed(ms[ms.size() / 2], 1) + " ms, p95 " +
         fixed(ms[ms.size() * 95 / 100], 1) + " ms, max " + fixed(ms.back(), 1) + " ms";
}

void Console::set_preset(ViewPreset preset) {
  Eigen::AlignedBox3d bounds;
  if (shown_scene_) bounds = shown_scene_->bounds;
  else if (shown_scan_ && shown_scan_->cloud)
    for (const Vec3& p : shown_scan_->cloud->points) bounds.extend(p);
  view_ = preset_view(preset, bounds, model_.camera_position(), model_.pan_deg(), model_.tilt_deg());
  view_set_ = true;
}

// ---- Script ----

void Console::step_script() {
  if (!script_ || model_.busy() || screenshot_countdown_ > 0 || Clock::now() < wait_until_) return;
  if (awaiting_) {
    const ScriptAction a = *awaiting_;
    awaiting_.reset();
    const std::optional<operation::Result> r = model_.result_of(a.verb);
    if (a.verb == "check") {
      report(script_->source + ":" + std::to_string(a.line) + ": check: " + model_.validation_text());
    } else if (r && !r->ok()) {
      script_failed(a, std::string(operation::to_string(r->status)) + ": " + r->message);
    } else if (r) {
      for (const std::string& line : r->details)
        report(script_->source + ":" + std::to_string(a.line) + ": " + a.verb + ": " + line);
    }
  }
  if (next_action_ < script_->actions.size()) {
    play(script_->actions[next_action_++]);
    return;
  }
  if (!options_.screenshot.empty() && !quit_after_screenshot_) {
    pending_screenshot_ = options_.screenshot;
    screenshot_countdown_ = 2;
    quit_after_screenshot_ = true;
  }
}

void Console::apply_form(const ScriptAction& a, PlanForm form) {
  const std::string error = model_.set_form(form);
  if (!error.empty()) script_failed(a, error);
  else form_ = form;
}

void Console::play(const ScriptAction& a) {
  const std::string& v = a.verb;
  PlanForm form = model_.form();
  if (v == "load") {
    model_.load(a.args[0]);
    awaiting_ = a;
  } else if (v == "camera") {
    model_.set_camera_position(Vec3(a.number(0), a.number(1), a.number(2)));
  } else if (v == "pan_tilt") {
    model_.set_pan_tilt(a.number(0), a.number(1));
  } else if (v == "pan") {
    model_.nudge_pan_tilt(a.number(0), 0.0);
  } else if (v == "tilt") {
    model_.nudge_pan_tilt(0.0, a.number(0));
  } else if (v == "target") {
    if (!model_.set_target()) script_failed(a, "not enabled");
  } else if (v == "undo") {
    if (!model_.undo()) script_failed(a, "no target to undo");
  } else if (v == "clear") {
    model_.clear();
  } else if (v == "mode") {
    form.mode = a.args[0];
    apply_form(a, form);
  } else if (v == "template") {
    form.template_expression = a.args[0];
    apply_form(a, form);
  } else if (v == "step") {
    form.step = a.number(0);
    apply_form(a, form);
  } else if (v == "standoff") {
    form.standoff = a.number(0);
    apply_form(a, form);
  } else if (v == "orientation") {
    form.orientation = a.args[0];
    apply_form(a, form);
  } else if (v == "speed") {
    form.speed = a.number(0);
    apply_form(a, form);
  } else if (v == "bridge_gaps") {
    form.bridge_gaps = a.args[0] == "on";
    apply_form(a, form);
  } else if (v == "plan") {
    if (model_.plan()) awaiting_ = a;
    else script_failed(a, "not enabled (it needs a scan and at least one target)");
  } else if (v == "check") {
    if (model_.check()) awaiting_ = a;
    else script_failed(a, "not enabled (it needs a plan)");
  } else if (v == "execute") {
    if (model_.request_execute() && model_.confirm_execute()) awaiting_ = a;
    else script_failed(a, "not enabled (it needs VALID and --connect)");
  } else if (v == "stop") {
    model_.stop();
  } else if (v == "wait") {
    wait_until_ = Clock::now() + std::chrono::milliseconds(static_cast<long>(1000.0 * a.number(0)));
  } else if (v == "view") {
    set_preset(a.args[0] == "top" ? ViewPreset::kTop : a.args[0] == "side" ? ViewPreset::kSide
                                                                           : ViewPreset::kFromCamera);
  } else if (v == "wireframe") {
    wireframe_ = a.args[0] == "on";
  } else if (v == "save_trajectory") {
    const std::shared_ptr<const operation::Plan> plan = model_.operation().plan_result();
    if (!plan) {
      script_failed(a, "no plan to save");
      return;
    }
    try {
      const std::string json = operation::trajectory_json(*plan);
      write_file_atomic(a.args[0], [&](std::ostream& out) { out << json; });
      report(script_->source + ":" + std::to_string(a.line) + ": wrote " + a.args[0]);
    } catch (const std::exception& e) {
      script_failed(a, e.what());
    }
  } else if (v == "screenshot") {
    pending_screenshot_ = a.args[0];
    screenshot_countdown_ = 2;
  }
}

// ---- What the 3D view and the camera show ----

void Console::sync_scene() {
  const std::shared_ptr<const SceneMesh> scene = model_.scene();
  const std::shared_ptr<const operation::Scan> scan = model_.operation().scan();
  const std::shared_ptr<const operation::SurfaceModel> surface = model_.operation().surface();
  bool bounds_changed = false;
  if (scene != shown_scene_) {
    shown_scene_ = scene;
    bounds_changed = true;
    resynced_ = true;
    if (scene) {
      scan_faces_ = scene->mesh.num_faces();
      const TriangleMesh lod = display_lod(scene->mesh, options_.max_display_faces);
      renderer_->set_mesh(lod, scene->bounds.min().z(), scene->bounds.max().z());
    } else {
      renderer_->set_mesh(TriangleMesh{}, 0.0, 1.0);
      scan_faces_ = 0;
    }
    video_valid_ = false;
  }
  if (scan != shown_scan_) {
    shown_scan_ = scan;
    bounds_changed = true;
    resynced_ = true;
    std::vector<ColouredVertex> points;
    if (scan && scan->cloud) {
      Eigen::AlignedBox3d box;
      for (const Vec3& p : scan->cloud->points)
        if (p.allFinite()) box.extend(p);
      const std::size_t stride = std::max<std::size_t>(1, scan->cloud->size() / 300000);
      for (std::size_t i = 0; i < scan->cloud->size(); i += stride) {
        const Vec3& p = scan->cloud->points[i];
        if (!p.allFinite()) continue;
        const Vec3f c = height_colour(p.z(), box.min().z(), box.max().z());
        const float rgb[3] = {c.x(), c.y(), c.z()};
        points.push_back(vertex(p, rgb));
      }
    }
    renderer_->set_layer(Layer::kCloud, points);
    renderer_->set_point_size(Layer::kCloud, 2.0f);
  }
  if (surface != shown_surface_) {
    shown_surface_ = surface;
    std::vector<ColouredVertex> lines;
    Eigen::AlignedBox3d box;
    if (shown_scene_) box = shown_scene_->bounds;
    else if (scan && scan->cloud)
      for (const Vec3& p : scan->cloud->points)
        if (p.allFinite()) box.extend(p);
    if (surface && surface->plane_fit && !box.isEmpty() && std::abs(surface->plane_fit->plane.m.z()) > 1e-3) {
      const Plane& plane = surface->plane_fit->plane;
      auto on_plane = [&](double x, double y) {
        return Vec3(x, y, (plane.d - plane.m.x() * x - plane.m.y() * y) / plane.m.z());
      };
      const int n = 10;
      for (int i = 0; i <= n; ++i) {
        const double fx = box.min().x() + (box.max().x() - box.min().x()) * i / n;
        const double fy = box.min().y() + (box.max().y() - box.min().y()) * i / n;
        lines.push_back(vertex(on_plane(fx, box.min().y()), kPlaneRgb));
        lines.push_back(vertex(on_plane(fx, box.max().y()), kPlaneRgb));
        lines.push_back(vertex(on_plane(box.min().x(), fy), kPlaneRgb));
        lines.push_back(vertex(on_plane(box.max().x(), fy), kPlaneRgb));
      }
    }
    renderer_->set_layer(Layer::kSceneLines, lines);
  }
  if (bounds_changed) {
    Eigen::AlignedBox3d bounds;
    if (shown_scene_) bounds = shown_scene_->bounds;
    else if (scan && scan->cloud)
      for (const Vec3& p : scan->cloud->points)
        if (p.allFinite()) bounds.extend(p);
    if (!bounds.isEmpty()) {
      bounds.extend(model_.camera_position());
      scene_radius_ = std::max(0.5 * bounds.diagonal().norm(), 0.05);
      if (!view_set_) {
        view_ = preset_view(ViewPreset::kTop, bounds, model_.camera_position(), 0, 0);
        view_.pitch_deg = 50.0;
        view_.yaw_deg = 20.0;
        view_set_ = true;
      }
    }
  }
}

void Console::sync_overlays() {
  const std::shared_ptr<const operation::Plan> plan = model_.operation().plan_result();
  const std::shared_ptr<const operation::Reach> reach = model_.operation().reach_result();
  std::vector<Vec3> targets;
  for (const TargetRow& row : model_.targets())
    if (row.point_V) targets.push_back(*row.point_V);
  const Vec3 aim(model_.pan_deg(), model_.tilt_deg(), 0.0);
  const Vec3 camera = model_.camera_position();
  const bool aim_changed = aim != shown_aim_ || video_pose_.position_V != camera;
  if (plan == shown_plan_ && reach == shown_reach_ && targets == shown_targets_ && !aim_changed &&
      video_valid_)
    return;
  shown_plan_ = plan;
  shown_reach_ = reach;
  shown_targets_ = targets;
  shown_aim_ = aim;
  aim_point_ = model_.aim_point();

  std::vector<ColouredVertex> lines, frames, points, target_points;
  // The camera and its optical axis to where it meets the scene (or 3 m).
  const Vec3 axis_end = aim_point_ ? *aim_point_ : camera + 3.0 * path::pan_tilt_direction_deg(aim.x(), aim.y());
  lines.push_back(vertex(camera, kAxisRgb));
  lines.push_back(vertex(axis_end, kAxisRgb));
  points.push_back(vertex(camera, kAxisRgb));
  if (plan && !plan->document.trajectory.points.empty()) {
    const auto& pts = plan->document.trajectory.points;
    const double dash = 0.01;  // metres on, metres off: a bridge over a gap in the surface
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
      const Vec3 a = pts[i].p, b = pts[i + 1].p;
      if (pts[i].bridge || pts[i + 1].bridge) {
        const double length = (b - a).norm();
        for (double s = 0.0; s < length; s += 2.0 * dash) {
          lines.push_back(vertex(a + (b - a) * (s / length), kPathRgb));
          lines.push_back(vertex(a + (b - a) * (std::min(s + dash, length) / length), kPathRgb));
        }
      } else {
        lines.push_back(vertex(a, kPathRgb));
        lines.push_back(vertex(b, kPathRgb));
      }
    }
    // The tool frame (n red, o green, a blue) at about 25 places along the path.
    const double length = 0.03 * scene_radius_;
    const std::size_t every = std::max<std::size_t>(1, pts.size() / 25);
    const float red[3] = {1, 0.2f, 0.2f}, green[3] = {0.2f, 1, 0.2f}, blue[3] = {0.3f, 0.5f, 1};
    for (std::size_t i = 0; i < pts.size(); i += every) {
      const Vec3& p = pts[i].p;
      for (const auto& [axis, colour] : {std::pair{pts[i].n, red}, std::pair{pts[i].o, green},
                                          std::pair{pts[i].a, blue}}) {
        frames.push_back(vertex(p, colour));
        frames.push_back(vertex(p + length * axis, colour));
      }
    }
    const bool have_reach = reach && reach->report.points.size() == pts.size();
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const float* c = !have_reach ? kUncheckedRgb : reach->report.points[i].reachable ? kReachableRgb : kUnreachableRgb;
      points.push_back(vertex(pts[i].p, c));
    }
  }
  for (const Vec3& t : targets) target_points.push_back(vertex(t, kTargetRgb));
  renderer_->set_layer(Layer::kFrames, frames);
  renderer_->set_layer(Layer::kOverlayLines, lines);
  renderer_->set_layer(Layer::kOverlayPoints, points);
  renderer_->set_layer(Layer::kTargets, target_points);
  renderer_->set_point_size(Layer::kOverlayPoints, 4.0f);
  renderer_->set_point_size(Layer::kTargets, 14.0f);
  if (aim_changed) video_valid_ = false;
}

void Console::sync_video() {
  const CameraPose pose{model_.camera_position(), model_.pan_deg(), model_.tilt_deg()};
  if (video_valid_ && video_scene_ == shown_scene_.get()) return;
  video_pose_ = pose;
  video_scene_ = shown_scene_.get();
  video_valid_ = true;
  resynced_ = true;
  CameraImage image;
  if (shown_scene_ && shown_scene_->bvh) {
    image = render_camera(*shown_scene_->bvh, shown_scene_->mesh, pose, video_intrinsics_,
                          shown_scene_->bounds.min().z(), shown_scene_->bounds.max().z(), 0);
  } else {
    image.width = kVideoWidth;
    image.height = kVideoHeight;
    image.rgb.resize(3 * kVideoWidth * kVideoHeight);
    for (std::size_t i = 0; i < image.rgb.size(); i += 3) std::copy(kWaterRgb, kWaterRgb + 3, &image.rgb[i]);
  }
  if (!video_texture_) glGenTextures(1, &video_texture_);
  glBindTexture(GL_TEXTURE_2D, video_texture_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, image.width, image.height, 0, GL_RGB, GL_UNSIGNED_BYTE, image.rgb.data());
  glBindTexture(GL_TEXTURE_2D, 0);
}

// ---- Panels ----

void text_lines(const std::vector<std::string>& lines) {
  for (const std::string& line : lines) ImGui::TextWrapped("%s", line.c_str());
}

void show_result(const std::optional<operation::Result>& r) {
  if (!r) return;
  if (!r->ok())
    ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s: %s", operation::to_string(r->status), r->message.c_str());
  text_lines(r->details);
  for (const std::string& w : r->warnings) ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "warning: %s", w.c_str());
}

void Console::draw_panels() {
  const ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(0, 0));
  ImGui::SetNextWindowSize(ImVec2(kPanelWidth, io.DisplaySize.y));
  ImGui::Begin("aimpath console", nullptr,
               ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
  const bool busy = model_.busy();

  if (ImGui::CollapsingHeader("Scan", ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::InputText("##scan", load_path_, sizeof load_path_);
    ImGui::SameLine();
    ImGui::BeginDisabled(busy);
    if (ImGui::Button("Load")) model_.load(load_path_);
    ImGui::EndDisabled();
    show_result(model_.result_of("load"));
    if (shown_scene_)
      ImGui::Text("drawn: %zu of %zu triangles", renderer_->mesh_triangles(), scan_faces_);
    ImGui::Checkbox("wireframe (W)", &wireframe_);
    ImGui::SameLine();
    if (ImGui::Button("top (1)")) set_preset(ViewPreset::kTop);
    ImGui::SameLine();
    if (ImGui::Button("side (2)")) set_preset(ViewPreset::kSide);
    ImGui::SameLine();
    if (ImGui::Button("camera (3)")) set_preset(ViewPreset::kFromCamera);
  }

  if (ImGui::CollapsingHeader("Camera", ImGuiTreeNodeFlags_DefaultOpen)) {
    const Vec3 c = model_.camera_position();
    float position[3] = {float(c.x()), float(c.y()), float(c.z())};
    if (ImGui::InputFloat3("position (m)", position, "%.3f"))
      model_.set_camera_position(Vec3(position[0], position[1], position[2]));
    float pan = float(model_.pan_deg()), tilt = float(model_.tilt_deg());
    const bool a = ImGui::SliderFloat("pan (deg)", &pan, -180.0f, 180.0f, "%.2f");
    const bool b = ImGui::SliderFloat("tilt (deg)", &tilt, -90.0f, 90.0f, "%.2f");
    if (a || b) model_.set_pan_tilt(pan, tilt);
    if (aim_point_) ImGui::Text("axis meets the scan at (%.3f, %.3f, %.3f)", aim_point_->x(), aim_point_->y(), aim_point_->z());
    else ImGui::TextDisabled("axis meets no surface");
  }

  if (ImGui::CollapsingHeader("Targets", ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::BeginDisabled(!model_.can_set_target());
    if (ImGui::Button("Set target (space)")) model_.set_target();
    ImGui::SameLine();
    if (ImGui::Button("Undo")) model_.undo();
    ImGui::SameLine();
    if (ImGui::Button("Clear")) model_.clear();
    ImGui::EndDisabled();
    const std::vector<TargetRow> rows = model_.targets();
    if (ImGui::BeginTable("targets", 5, ImGuiTableFlags_Borders | ImGuiTableFlags_SizingFixedFit)) {
      ImGui::TableSetupColumn("A");
      ImGui::TableSetupColumn("pan, tilt");
      ImGui::TableSetupColumn("x");
      ImGui::TableSetupColumn("y");
      ImGui::TableSetupColumn("z");
      ImGui::TableHeadersRow();
      for (std::size_t i = 0; i < rows.size(); ++i) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::Text("%zu", i + 1);
        ImGui::TableNextColumn();
        ImGui::Text("%.2f, %.2f", rows[i].pan_deg, rows[i].tilt_deg);
        for (int k = 0; k < 3; ++k) {
          ImGui::TableNextColumn();
          if (rows[i].point_V) ImGui::Text("%.3f", (*rows[i].point_V)[k]);
          else ImGui::TextDisabled("miss");
        }
      }
      ImGui::EndTable();
    }
  }

  if (ImGui::CollapsingHeader("Plan", ImGuiTreeNodeFlags_DefaultOpen)) {
    PlanForm form = form_;
    bool changed = false;
    const char* modes[] = {"auto", "flat", "transect", "template"};
    int mode = int(std::find(std::begin(modes), std::end(modes), form.mode) - std::begin(modes));
    if (ImGui::Combo("mode", &mode, modes, 4)) {
      form.mode = modes[mode];
      changed = true;
    }
    if (form.mode == "template") {
      if (ImGui::InputText("y = f(x)", template_text_, sizeof template_text_)) {
        form.template_expression = template_text_;
        changed = true;
      }
    }
    changed |= ImGui::InputDouble("step (m)", &form.step, 0.005, 0.05, "%.3f");
    changed |= ImGui::InputDouble("standoff (m)", &form.standoff, 0.005, 0.05, "%.3f");
    const char* orientations[] = {"surface", "face", "smooth"};
    int o = int(std::find(std::begin(orientations), std::end(orientations), form.orientation) - std::begin(orientations));
    if (ImGui::Combo("orientation", &o, orientations, 3)) {
      form.orientation = orientations[o];
      changed = true;
    }
    changed |= ImGui::InputDouble("speed (m/s)", &form.speed, 0.01, 0.05, "%.3f");
    changed |= ImGui::Checkbox("bridge gaps", &form.bridge_gaps);
    if (changed) {
      form_ = form;
      form_error_ = model_.set_form(form);
    }
    if (!form_error_.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", form_error_.c_str());
    ImGui::BeginDisabled(!model_.can_plan() || !form_error_.empty());
    if (ImGui::Button("Plan")) model_.plan();
    ImGui::EndDisabled();
    if (model_.operation().plan_result()) show_result(model_.result_of("plan"));
  }

  if (ImGui::CollapsingHeader("Check", ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::BeginDisabled(!model_.can_check());
    if (ImGui::Button("Check reach and arm")) model_.check();
    ImGui::EndDisabled();
    const Validation v = model_.validation();
    ImGui::SameLine();
    if (v == Validation::kValid) ImGui::TextColored(ImVec4(0.2f, 1, 0.3f, 1), "VALID");
    else if (v == Validation::kNotValid) ImGui::TextColored(ImVec4(1, 0.25f, 0.25f, 1), "NOT VALID");
    else ImGui::TextDisabled("not checked");
    ImGui::TextWrapped("%s", model_.validation_text().c_str());
    const std::shared_ptr<const operation::Plan> plan = model_.operation().plan_result();
    const std::shared_ptr<const operation::Reach> reach = model_.operation().reach_result();
    if (plan && plan->result) {
      const path::QualityReport& q = plan->result->quality;
      const std::size_t n = plan->result->trajectory.points.size();
      const bool have_reach = reach && reach->report.points.size() == n;
      if (ImGui::BeginTable("points", 4, ImGuiTableFlags_Borders | ImGuiTableFlags_ScrollY,
                            ImVec2(0, 140))) {
        ImGui::TableSetupScrollFreeze(0, 1);
        ImGui::TableSetupColumn("T");
        ImGui::TableSetupColumn("dist (mm)");
        ImGui::TableSetupColumn("angle (deg)");
        ImGui::TableSetupColumn("reach");
        ImGui::TableHeadersRow();
        ImGuiListClipper clipper;
        clipper.Begin(static_cast<int>(n));
        while (clipper.Step())
          for (int i = clipper.DisplayStart; i < clipper.DisplayEnd; ++i) {
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            ImGui::Text("%d", i + 1);
            ImGui::TableNextColumn();
            if (std::size_t(i) < q.distance.size()) ImGui::Text("%.2f", 1e3 * q.distance[i]);
            ImGui::TableNextColumn();
            if (std::size_t(i) < q.angle_rad.size()) ImGui::Text("%.2f", q.angle_rad[i] * 180.0 / M_PI);
            ImGui::TableNextColumn();
            if (have_reach) {
              if (reach->report.points[i].reachable) ImGui::TextColored(ImVec4(0.2f, 1, 0.3f, 1), "yes");
              else ImGui::TextColored(ImVec4(1, 0.3f, 0.3f, 1), "no (%.0f mm)", 1e3 * reach->report.points[i].miss_distance);
            } else {
              ImGui::TextDisabled("-");
            }
          }
        ImGui::EndTable();
      }
    }
  }

  if (ImGui::CollapsingHeader("Execute", ImGuiTreeNodeFlags_DefaultOpen)) {
    if (!model_.connected()) {
      ImGui::InputText("HOST:PORT", connect_text_, sizeof connect_text_);
      ImGui::SameLine();
      if (ImGui::Button("Connect")) {
        const std::string error = model_.connect(connect_text_);
        if (!error.empty()) form_error_ = error;
      }
    } else {
      ImGui::Text("controller %s", model_.controller_name().c_str());
    }
    ImGui::BeginDisabled(!model_.can_execute());
    if (ImGui::Button("Execute...")) {
      if (model_.request_execute()) ImGui::OpenPopup("Execute?");
    }
    ImGui::EndDisabled();
    if (ImGui::BeginPopupModal("Execute?", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
      const std::shared_ptr<const operation::Joints> joints = model_.operation().joints();
      ImGui::Text("Upload the valid joint motion (%zu samples, %.1f s) to %s and execute it?",
                  joints ? joints->joints.samples.size() : 0, joints ? joints->timed.duration() : 0.0,
                  model_.controller_name().c_str());
      if (ImGui::Button("Execute")) {
        model_.confirm_execute();
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (ImGui::Button("Cancel")) {
        model_.cancel_execute();
        ImGui::CloseCurrentPopup();
      }
      ImGui::EndPopup();
    }
    if (const auto status = model_.controller_status())
      ImGui::Text("state: %s, progress %.0f %%%s%s", link::to_string(status->state), 100.0 * status->progress,
                  status->message.empty() ? "" : ", ", status->message.c_str());
    show_result(model_.result_of("execute"));
  }

  if (busy) {
    const operation::Progress p = model_.progress();
    ImGui::Separator();
    ImGui::Text("%s: %s", p.step.c_str(), p.phase.c_str());
    ImGui::ProgressBar(static_cast<float>(p.fraction), ImVec2(-80, 0));
    ImGui::SameLine();
    if (ImGui::Button("Cancel")) model_.cancel();
  }
  ImGui::Separator();
  const std::vector<std::string> log = model_.log();
  for (std::size_t i = log.size() > 6 ? log.size() - 6 : 0; i < log.size(); ++i)
    ImGui::TextWrapped("%s", log[i].c_str());
  ImGui::End();
}

void Console::draw_video_window() {
  const ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x - kVideoWindowWidth, io.DisplaySize.y - kVideoWindowHeight));
  ImGui::SetNextWindowSize(ImVec2(kVideoWindowWidth, kVideoWindowHeight));
  ImGui::Begin("camera", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
  ImGui::Text("pan %.2f deg  tilt %.2f deg%s", model_.pan_deg(), model_.tilt_deg(),
              model_.connected() ? "" : "  (offline)");
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::uintptr_t>(video_texture_)),
               ImVec2(kVideoWidth, kVideoHeight));
  if (ImGui::IsItemActive() && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f)) {
    const ImVec2 d = io.MouseDelta;
    model_.nudge_pan_tilt(-0.1 * d.x, 0.1 * d.y);
  }
  ImDrawList* draw = ImGui::GetWindowDrawList();
  const CameraPose pose{model_.camera_position(), model_.pan_deg(), model_.tilt_deg()};
  auto at = [&](const Vec3& p) -> std::optional<ImVec2> {
    const auto px = project(pose, video_intrinsics_, p);
    if (!px) return std::nullopt;
    return ImVec2(origin.x + float(px->x()), origin.y + float(px->y()));
  };
  draw->PushClipRect(origin, ImVec2(origin.x + kVideoWidth, origin.y + kVideoHeight), true);
  if (shown_plan_) {
    const auto& pts = shown_plan_->document.trajectory.points;
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
      const auto a = at(pts[i].p), b = at(pts[i + 1].p);
      if (a && b) draw->AddLine(*a, *b, imgui_colour(kPathRgb), 2.0f);
    }
  }
  for (const Vec3& t : shown_targets_)
    if (const auto p = at(t)) draw->AddCircle(*p, 6.0f, imgui_colour(kTargetRgb), 12, 2.0f);
  const ImVec2 c(origin.x + kVideoWidth / 2.0f, origin.y + kVideoHeight / 2.0f);
  const ImU32 cross = IM_COL32(255, 255, 255, 230);
  draw->AddLine(ImVec2(c.x - 14, c.y), ImVec2(c.x - 4, c.y), cross, 1.5f);
  draw->AddLine(ImVec2(c.x + 4, c.y), ImVec2(c.x + 14, c.y), cross, 1.5f);
  draw->AddLine(ImVec2(c.x, c.y - 14), ImVec2(c.x, c.y - 4), cross, 1.5f);
  draw->AddLine(ImVec2(c.x, c.y + 4), ImVec2(c.x, c.y + 14), cross, 1.5f);
  draw->PopClipRect();
  ImGui::End();
}

void Console::draw_stop_window() {
  const ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x - 150, 10));
  ImGui::SetNextWindowSize(ImVec2(140, 70));
  ImGui::Begin("##stop", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoFocusOnAppearing);
  ImGui::PushStyleColor(ImGuiCol_Button, ImVec4(0.8f, 0.05f, 0.05f, 1));
  ImGui::PushStyleColor(ImGuiCol_ButtonHovered, ImVec4(1.0f, 0.15f, 0.15f, 1));
  if (ImGui::Button("STOP (Esc)", ImVec2(124, 54))) model_.stop();
  ImGui::PopStyleColor(2);
  ImGui::End();
}

void Console::handle_input() {
  const ImGuiIO& io = ImGui::GetIO();
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape))) model_.stop();
  if (!io.WantCaptureKeyboard) {
    const double step = io.KeyShift ? 5.0 : 0.5;
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_LeftArrow))) model_.nudge_pan_tilt(step, 0);
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_RightArrow))) model_.nudge_pan_tilt(-step, 0);
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_UpArrow))) model_.nudge_pan_tilt(0, -step);
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_DownArrow))) model_.nudge_pan_tilt(0, step);
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Space))) model_.set_target();
    if (ImGui::IsKeyPressed(GLFW_KEY_W)) wireframe_ = !wireframe_;
    if (ImGui::IsKeyPressed(GLFW_KEY_1)) set_preset(ViewPreset::kTop);
    if (ImGui::IsKeyPressed(GLFW_KEY_2)) set_preset(ViewPreset::kSide);
    if (ImGui::IsKeyPressed(GLFW_KEY_3)) set_preset(ViewPreset::kFromCamera);
  }
  if (!io.WantCaptureMouse) {
    if (ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f)) orbit(view_, io.MouseDelta.x, io.MouseDelta.y);
    if (ImGui::IsMouseDragging(ImGuiMouseButton_Right, 0.0f) || ImGui::IsMouseDragging(ImGuiMouseButton_Middle, 0.0f))
      pan(view_, io.MouseDelta.x, io.MouseDelta.y, view_h_);
    if (io.MouseWheel != 0.0f) zoom(view_, std::pow(0.9, io.MouseWheel));
  }
}

void Console::write_view_json(const std::filesystem::path& png) const {
  const ImGuiIO& io = ImGui::GetIO();
  nlohmann::json j;
  j["format"] = "aimpath.console-view/1";
  j["frame"] = "vehicle";
  j["window"] = {int(io.DisplaySize.x), int(io.DisplaySize.y)};
  j["viewport"] = {view_x_, view_y_, view_w_, view_h_};
  j["view"] = matrix_json(matrices_.view);
  j["projection"] = matrix_json(matrices_.projection);
  j["panels"] = nlohmann::json::array(
      {{0, 0, int(kPanelWidth), int(io.DisplaySize.y)},
       {int(io.DisplaySize.x - kVideoWindowWidth), int(io.DisplaySize.y - kVideoWindowHeight),
        int(kVideoWindowWidth), int(kVideoWindowHeight)},
       {int(io.DisplaySize.x - 150), 10, 140, 70}});
  j["target_rgb"] = {255, 0, 255};
  j["path_rgb"] = {int(kPathRgb[0] * 255), int(kPathRgb[1] * 255), int(kPathRgb[2] * 255)};
  std::filesystem::path out = png;
  out.replace_extension(".view.json");
  write_file_atomic(out, [&](std::ostream& s) { s << j.dump(2) << "\n"; }, false);
}

int Console::run() {
  if (!options_.connect.empty()) {
    const std::string error = model_.connect(options_.connect);
    if (!error.empty()) throw InputError("console: --connect " + options_.connect + ": " + error);
  }
  GlfwSession glfw;
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
  window_ = glfwCreateWindow(options_.width, options_.height, "aimpath console", nullptr, nullptr);
  if (!window_) throw ProcessingError("console: cannot open a window with OpenGL 3.3 core");
  glfwMakeContextCurrent(window_);
  glfwSwapInterval(options_.frame_stats || script_ ? 0 : 1);

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window_, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");
  // GL objects and ImGui go before the window and GLFW, also when something throws.
  struct Teardown {
    Console& c;
    ~Teardown() {
      if (c.video_texture_) glDeleteTextures(1, &c.video_texture_);
      c.renderer_.reset();
      ImGui_ImplOpenGL3_Shutdown();
      ImGui_ImplGlfw_Shutdown();
      ImGui::DestroyContext();
      glfwDestroyWindow(c.window_);
    }
  } teardown{*this};
  renderer_ = std::make_unique<Renderer>();

  std::snprintf(load_path_, sizeof load_path_, "%s", options_.surface.c_str());
  std::snprintf(connect_text_, sizeof connect_text_, "%s", options_.connect.empty() ? "127.0.0.1:47000" : options_.connect.c_str());
  if (!options_.surface.empty()) model_.load(options_.surface);
  form_ = model_.form();

  bool done = false;
  while (!done && !glfwWindowShouldClose(window_)) {
    const Clock::time_point start = Clock::now();
    const double cpu_start = process_cpu_ms();
    resynced_ = false;
    glfwPollEvents();
    step_script();
    sync_scene();
    sync_overlays();
    sync_video();

    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    draw_panels();
    draw_video_window();
    draw_stop_window();
    handle_input();
    ImGui::Render();

    int fb_w = 0, fb_h = 0;
    glfwGetFramebufferSize(window_, &fb_w, &fb_h);
    view_x_ = int(kPanelWidth);
    view_y_ = 0;
    view_w_ = std::max(fb_w - view_x_, 1);
    view_h_ = std::max(fb_h, 1);
    glViewport(0, 0, fb_w, fb_h);
    glClearColor(0.08f, 0.08f, 0.1f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    matrices_ = view_matrices(view_, double(view_w_) / view_h_, scene_radius_);
    if (options_.frame_stats) renderer_->invalidate();  // measure drawing, as while orbiting
    renderer_->draw(matrices_, view_x_, fb_h - (view_y_ + view_h_), view_w_, view_h_, wireframe_);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());

    if (!pending_screenshot_.empty() && --screenshot_countdown_ <= 0) {
      try {
        write_screenshot(pending_screenshot_, fb_w, fb_h);
        write_view_json(pending_screenshot_);
        report("wrote " + pending_screenshot_);
      } catch (const std::exception& e) {
        report(std::string("screenshot: ") + e.what());
        ++script_failures_;
      }
      pending_screenshot_.clear();
      screenshot_countdown_ = 0;
      if (quit_after_screenshot_) done = true;
    }
    glfwSwapBuffers(window_);
    if (!model_.busy() && !resynced_) {
      frame_ms_.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
      frame_cpu_ms_.push_back(process_cpu_ms() - cpu_start);
    }
  }

  if (options_.frame_stats && !frame_ms_.empty()) {
    // Frames in which nothing ran and nothing was rebuilt: the cost of drawing itself.
    // Wall time depends on what else the machine runs; CPU time is this process's (all
    // its threads, llvmpipe's included).
    report("frame time: " + std::to_string(frame_ms_.size()) + " drawing frames at " +
           std::to_string(options_.width) + "x" + std::to_string(options_.height) + ", wall " +
           percentiles(frame_ms_) + "; CPU " + percentiles(frame_cpu_ms_) + "; mesh " +
           std::to_string(scan_faces_) + " triangles, drawn " + std::to_string(renderer_->mesh_triangles()) +
           " (renderer: " + reinterpret_cast<const char*>(glGetString(GL_RENDERER)) + ")");
  }
  model_.cancel();
  return script_failures_ > 0 ? 5 : 0;
}

}  // namespace

int run_console(const ConsoleOptions& options) {
  std::optional<Script> script;
  if (!options.script.empty()) script = read_script(options.script);
  Console console(options, std::move(script));
  return console.run();
}

}  // namespace aimpath::gui
