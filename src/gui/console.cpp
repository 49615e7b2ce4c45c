#include "console_window.hpp"

namespace aimpath::gui {
namespace detail {
namespace {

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

}  // namespace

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
  if (!script_) return;
  // Live, the script starts when the simulator's scan is the console's.
  if (live_mode_ && !live_scan_set_) {
    if (Clock::now() - live_since_ > std::chrono::seconds(120)) {
      report(script_->source + ": the simulator gave no scan within 120 s");
      ++script_failures_;
      live_scan_set_ = true;
      next_action_ = script_->actions.size();
    }
    return;
  }
  // STOP never waits: stop_after is played during the running step, SECONDS after the
  // action before it began.
  if (next_action_ < script_->actions.size() && script_->actions[next_action_].verb == "stop_after") {
    const ScriptAction& a = script_->actions[next_action_];
    if (Clock::now() < action_started_ + std::chrono::milliseconds(static_cast<long>(1000.0 * a.number(0)))) return;
    ++next_action_;
    stopped_by_script_ = awaiting_.has_value() && model_.busy();
    model_.stop();
    report(script_->source + ":" + std::to_string(a.line) + ": stop_after: STOP");
    return;
  }
  // A scripted action waits for the running step and for the camera's newest picture.
  if (model_.busy() || !camera_settled() || screenshot_countdown_ > 0 || Clock::now() < wait_until_) return;
  if (arm_report_) {
    report_arm_state(*arm_report_);
    arm_report_.reset();
  }
  if (awaiting_) {
    const ScriptAction a = *awaiting_;
    awaiting_.reset();
    const std::optional<operation::Result> r = model_.result_of(a.verb);
    const bool stopped = stopped_by_script_;
    stopped_by_script_ = false;
    if (a.verb == "check") {
      report(script_->source + ":" + std::to_string(a.line) + ": check: " + model_.validation_text());
    } else if (r && !r->ok() && stopped) {
      report(script_->source + ":" + std::to_string(a.line) + ": " + a.verb + ": stopped: " + r->message);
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
  if (!error.empty()) {
    script_failed(a, error);
    return;
  }
  form_ = form;
  // The panel's text fields show what the script set.
  std::snprintf(template_text_, sizeof template_text_, "%s", form.template_expression.c_str());
  std::snprintf(template_points_text_, sizeof template_points_text_, "%s", form.template_points.c_str());
}

// The arm as the controller reports it, against the plan's last sample (arm_state).
void Console::report_arm_state(const ScriptAction& a) {
  const std::string where = script_->source + ":" + std::to_string(a.line) + ": arm_state: ";
  const std::optional<link::StatusPayload> status = model_.controller_status();
  const std::optional<Eigen::VectorXd> q = model_.reported_joints(), qd = model_.reported_joint_speeds();
  if (!status || !q || !qd) {
    script_failed(a, "the controller reports no joints");
    return;
  }
  auto list = [](const Eigen::VectorXd& v) {
    std::string text;
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      if (i > 0) text += ' ';
      text += fixed(v[i], 5);
    }
    return text;
  };
  std::string line = where + "state " + link::to_string(status->state) + "; q " + list(*q) + " rad; speed " +
                     fixed(qd->cwiseAbs().maxCoeff(), 5) + " rad/s";
  const std::shared_ptr<const operation::Joints> joints = model_.operation().joints();
  if (joints && !joints->joints.samples.empty() && joints->joints.samples.back().q.size() == q->size()) {
    const Eigen::VectorXd& last = joints->joints.samples.back().q;
    line += "; plan's last sample " + list(last) + " rad; largest difference " +
            fixed((*q - last).cwiseAbs().maxCoeff(), 5) + " rad";
  }
  report(line);
}

void Console::play(const ScriptAction& a) {
  const std::string& v = a.verb;
  PlanForm form = model_.form();
  action_started_ = Clock::now();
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
    form.template_points.clear();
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
  } else if (v == "arm_state") {
    // A fresh STATUS first (live, it is also polled every 200 ms).
    model_.poll_status();
    arm_report_ = a;
    wait_until_ = Clock::now() + std::chrono::milliseconds(400);
  } else if (v == "wait") {
    wait_until_ = Clock::now() + std::chrono::milliseconds(static_cast<long>(1000.0 * a.number(0)));
  } else if (v == "view") {
    set_preset(a.args[0] == "top" ? ViewPreset::kTop : a.args[0] == "side" ? ViewPreset::kSide
                                                                           : ViewPreset::kFromCamera);
  } else if (v == "wireframe") {
    wireframe_ = a.args[0] == "on";
  } else if (v == "show_arm") {
    show_arm_ = a.args[0] == "on";
  } else if (v == "arm" || v == "tool_link" || v == "mount") {
    ArmForm arm = model_.arm_form();
    if (v == "arm") arm.urdf = a.args[0] == "paper" ? std::string() : a.args[0];
    if (v == "tool_link") arm.tool_link = a.args[0];
    if (v == "mount") arm.mount = a.args[0];
    const std::string error = model_.set_arm_form(arm);
    if (!error.empty()) {
      script_failed(a, error);
    } else {
      arm_form_ = arm;
      std::snprintf(arm_text_, sizeof arm_text_, "%s", arm.urdf.c_str());
      std::snprintf(tool_link_text_, sizeof tool_link_text_, "%s", arm.tool_link.c_str());
      std::snprintf(mount_text_, sizeof mount_text_, "%s", arm.mount.c_str());
    }
  } else if (v == "template_points") {
    form.template_points = a.args[0];
    form.template_expression.clear();
    apply_form(a, form);
  } else if (v == "template_length") {
    form.template_length = a.number(0);
    apply_form(a, form);
  } else if (v == "skip_off_surface") {
    form.skip_off_surface = a.args[0] == "on";
    apply_form(a, form);
  } else if (v == "slow_down") {
    form.slow_down = a.args[0] == "on";
    apply_form(a, form);
  } else if (v == "pose_time") {
    planned_time_ = a.number(0);
  } else if (v == "points") {
    colour_by_accuracy_ = a.args[0] == "accuracy";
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

// The first joystick with a gamepad mapping turns the camera and sets targets (gamepad.hpp).
void Console::poll_gamepad(double dt_s) {
  if (gamepad_id_ < 0 || !glfwJoystickIsGamepad(gamepad_id_)) {
    gamepad_id_ = -1;
    gamepad_.reset();
    for (int j = GLFW_JOYSTICK_1; j <= GLFW_JOYSTICK_LAST; ++j)
      if (glfwJoystickIsGamepad(j)) {
        gamepad_id_ = j;
        break;
      }
    if (gamepad_id_ < 0) return;
  }
  GLFWgamepadstate glfw_state;
  if (!glfwGetGamepadState(gamepad_id_, &glfw_state)) return;
  GamepadState state;
  std::copy(std::begin(glfw_state.buttons), std::end(glfw_state.buttons), state.buttons);
  std::copy(std::begin(glfw_state.axes), std::end(glfw_state.axes), state.axes);
  const GamepadCommand c = gamepad_.update(state, dt_s);
  if (c.stop) model_.stop();
  if (c.dpan_deg != 0.0 || c.dtilt_deg != 0.0) model_.nudge_pan_tilt(c.dpan_deg, c.dtilt_deg);
  if (c.set_target) model_.set_target();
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
  auto rgb = [](const float* c) {
    return nlohmann::json::array({int(c[0] * 255 + 0.5f), int(c[1] * 255 + 0.5f), int(c[2] * 255 + 0.5f)});
  };
  j["path_rgb"] = {int(kPathRgb[0] * 255), int(kPathRgb[1] * 255), int(kPathRgb[2] * 255)};
  j["arm_now_rgb"] = rgb(kArmNowRgb);
  j["arm_planned_rgb"] = rgb(kArmPlannedRgb);
  std::filesystem::path out = png;
  out.replace_extension(".view.json");
  write_file_atomic(out, [&](std::ostream& s) { s << j.dump(2) << "\n"; }, false);
}

// Live: the simulator starts, and the console connects to its controller when it has bound
// its port (at once: before its hover); the camera is the scenario's, and the check starts
// the motion where the controller reports the arm.
void Console::start_live() {
#ifdef AIMPATH_GUI_HAS_SIM
  live_ = std::make_unique<LiveSim>(options_.sim->empty() ? std::string("pipeline-cleaning") : *options_.sim,
                                    [this](const std::string& line) { report(line); });
  for (int i = 0; i < 1000 && live_->port() == 0 && live_->running(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (live_->port() == 0) throw ProcessingError("console: --sim: the simulator did not start: " + live_->failure());
  options_.connect = "127.0.0.1:" + std::to_string(live_->port());
  model_.set_camera_position(live_->scenario().camera.p_V);
  model_.set_start_at_reported_joints(true);
  live_mode_ = true;
  live_since_ = Clock::now();
#else
  throw InputError("console: --sim: this build has no simulator (configure with AIMPATH_BUILD_SIM=ON)");
#endif
}

// Live, every frame: the scan once the sweep is done, the controller's STATUS (with the
// arm's joints) every 200 ms between steps, and what ended the simulator.
void Console::sync_live() {
#ifdef AIMPATH_GUI_HAS_SIM
  if (!live_) return;
  if (!live_scan_set_) {
    try {
      if (std::optional<operation::Scan> scan = live_->take_scan()) {
        model_.set_scan(std::move(*scan));
        live_scan_set_ = true;
      }
    } catch (const std::exception& e) {
      report(std::string("sim: scan: ") + e.what());
      ++script_failures_;
      live_scan_set_ = true;
    }
  }
  const Clock::time_point now = Clock::now();
  if (now - last_poll_ >= std::chrono::milliseconds(200) && model_.poll_status()) last_poll_ = now;
  if (!live_->running() && !live_failure_reported_) {
    live_failure_reported_ = true;
    report("sim: " + live_->failure());
  }
#endif
}

int Console::run() {
  if (options_.sim) start_live();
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

  model_.set_display_faces(options_.max_display_faces);
  std::snprintf(load_path_, sizeof load_path_, "%s", options_.surface.c_str());
  std::snprintf(connect_text_, sizeof connect_text_, "%s", options_.connect.empty() ? "127.0.0.1:47000" : options_.connect.c_str());
  if (!options_.surface.empty()) model_.load(options_.surface);
  form_ = model_.form();
  arm_form_ = model_.arm_form();
  std::snprintf(mount_text_, sizeof mount_text_, "%s", arm_form_.mount.c_str());

  bool done = false;
  Clock::time_point last_start = Clock::now();
  while (!done && !glfwWindowShouldClose(window_)) {
    const Clock::time_point start = Clock::now();
    const double cpu_start = process_cpu_ms();
    resynced_ = false;
    glfwPollEvents();
    poll_gamepad(std::chrono::duration<double>(start - last_start).count());
    last_start = start;
    sync_live();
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

}  // namespace detail

int run_console(const ConsoleOptions& options) {
  using detail::Console;
  std::optional<Script> script;
  if (!options.script.empty()) script = read_script(options.script);
  Console console(options, std::move(script));
  return console.run();
}

}  // namespace aimpath::gui
