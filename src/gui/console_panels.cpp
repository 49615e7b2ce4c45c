// The console: its panels (ImGui).
#include "console_window.hpp"

namespace aimpath::gui::detail {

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
    ImGui::Checkbox("arm", &show_arm_);
    ImGui::TextDisabled("path points by");
    ImGui::SameLine();
    if (ImGui::RadioButton("reach", !colour_by_accuracy_)) colour_by_accuracy_ = false;
    ImGui::SameLine();
    if (ImGui::RadioButton("accuracy", colour_by_accuracy_)) colour_by_accuracy_ = true;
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
      if (ImGui::InputText("or points (x,y CSV)", template_points_text_, sizeof template_points_text_,
                           ImGuiInputTextFlags_EnterReturnsTrue)) {
        form.template_points = template_points_text_;
        if (!form.template_points.empty()) form.template_expression.clear();
        changed = true;
      }
      // The preview: the template in its plane (x along A1A2, y to the left), axes to scale
      // apart (the y range is stretched to the box).
      const std::vector<Eigen::Vector2d> preview = model_.template_preview();
      if (preview.size() >= 2) {
        Eigen::AlignedBox2d box;
        for (const Eigen::Vector2d& p : preview) box.extend(p);
        const ImVec2 origin = ImGui::GetCursorScreenPos();
        const ImVec2 size(kPanelWidth - 40.0f, 70.0f);
        ImGui::InvisibleButton("##template_preview", size);
        ImDrawList* draw = ImGui::GetWindowDrawList();
        draw->AddRectFilled(origin, ImVec2(origin.x + size.x, origin.y + size.y), IM_COL32(20, 30, 45, 255));
        const double sx = box.sizes().x() > 0 ? (size.x - 8) / box.sizes().x() : 1.0;
        const double sy = box.sizes().y() > 0 ? (size.y - 8) / box.sizes().y() : 0.0;
        auto px = [&](const Eigen::Vector2d& p) {
          return ImVec2(origin.x + 4 + float((p.x() - box.min().x()) * sx),
                        origin.y + size.y - 4 - float(sy > 0 ? (p.y() - box.min().y()) * sy : 0.5 * (size.y - 8)));
        };
        for (std::size_t i = 0; i + 1 < preview.size(); ++i)
          draw->AddLine(px(preview[i]), px(preview[i + 1]), imgui_colour(kPathRgb), 1.5f);
        ImGui::TextDisabled("x 0 .. %.3f m, y %.3f .. %.3f m", box.max().x(), box.min().y(), box.max().y());
      }
      changed |= ImGui::InputDouble("length (m, 0: |A1A2|)", &form.template_length, 0.01, 0.1, "%.3f");
      changed |= ImGui::Checkbox("skip samples off the surface", &form.skip_off_surface);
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
    ImGui::SameLine();
    changed |= ImGui::Checkbox("slow down at joint limits", &form.slow_down);
    if (changed) {
      form_ = form;
      form_error_ = model_.set_form(form);
    }
    if (!form_error_.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", form_error_.c_str());
    ImGui::BeginDisabled(!model_.can_plan() || !form_error_.empty());
    if (ImGui::Button("Plan")) model_.plan();
    ImGui::EndDisabled();
    if (model_.operation().plan_result()) {
      const std::string why = model_.mode_explanation();
      if (!why.empty()) ImGui::TextWrapped("%s", why.c_str());
      show_result(model_.result_of("plan"));
    }
    if (ImGui::TreeNode("Arm")) {
      // The arm the check solves for, as `aimpath ik --arm --tool-link --mount`.
      ImGui::InputText("URDF (empty: the paper's)", arm_text_, sizeof arm_text_);
      ImGui::InputText("tool link", tool_link_text_, sizeof tool_link_text_);
      ImGui::InputText("mount x y z r p y", mount_text_, sizeof mount_text_);
      ImGui::BeginDisabled(busy);
      if (ImGui::Button("Apply arm")) {
        ArmForm arm{arm_text_, tool_link_text_, mount_text_};
        arm_error_ = model_.set_arm_form(arm);
        if (arm_error_.empty()) arm_form_ = arm;
      }
      ImGui::EndDisabled();
      if (!arm_error_.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", arm_error_.c_str());
      ImGui::TextDisabled("arm: %s, mount %s", arm_form_.urdf.empty() ? "the paper's 5-DOF" : arm_form_.urdf.c_str(),
                          arm_form_.mount.c_str());
      ImGui::TreePop();
    }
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
    if (const std::shared_ptr<const operation::Joints> joints = model_.operation().joints();
        joints && !joints->joints.samples.empty()) {
      // Scrub the planned pose (yellow in the 3D view) along the joint motion.
      const double duration = joints->joints.samples.back().t;
      float t = static_cast<float>(std::clamp(planned_time_, 0.0, duration));
      if (ImGui::SliderFloat("planned pose at (s)", &t, 0.0f, static_cast<float>(duration), "%.2f")) planned_time_ = t;
    }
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
    if (model_.connected()) {
      ImGui::BeginDisabled(busy);
      if (ImGui::Button("Status")) model_.query_status();
      ImGui::EndDisabled();
      if (model_.can_rearm()) {
        ImGui::SameLine();
        if (ImGui::Button("Re-arm (after HOLD)")) model_.rearm();
      }
    }
    if (const auto status = model_.controller_status()) {
      ImGui::Text("state: %s, progress %.0f %%, %u datagrams dropped", link::to_string(status->state),
                  100.0 * status->progress, static_cast<unsigned>(status->dropped));
      if (!status->message.empty()) ImGui::TextWrapped("%s", status->message.c_str());
    }
    if (const auto q = model_.reported_joints()) {
      std::string text = "arm (reported) q =";
      for (Eigen::Index i = 0; i < q->size(); ++i) {
        text += ' ';
        text += fixed((*q)[i], 3);
      }
      text += " rad";
      if (const auto qd = model_.reported_joint_speeds()) {
        text += ", |qd| max ";
        text += fixed(qd->cwiseAbs().maxCoeff(), 3);
        text += " rad/s";
      }
      ImGui::TextWrapped("%s", text.c_str());
    }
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
              !model_.connected() ? "  (offline)" : live_mode_ ? "  (live)" : "");
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  if (video_shown_)
    ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::uintptr_t>(video_texture_)),
                 ImVec2(kVideoWidth, kVideoHeight));
  else
    ImGui::InvisibleButton("##video", ImVec2(kVideoWidth, kVideoHeight));
  if (ImGui::IsItemActive() && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f)) {
    const ImVec2 d = io.MouseDelta;
    model_.nudge_pan_tilt(-0.1 * d.x, 0.1 * d.y);
  }
  ImDrawList* draw = ImGui::GetWindowDrawList();
  // The overlay goes with the picture shown (made on the camera's worker), so the path and
  // the targets sit on the surface as the picture shows it while a newer one is made.
  const CameraPose pose = video_pose_;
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

}  // namespace aimpath::gui::detail
