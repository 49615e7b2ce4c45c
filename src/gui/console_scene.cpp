// The console: what the 3D view and the camera show.
#include "console_window.hpp"

namespace aimpath::gui::detail {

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
      renderer_->set_mesh(scene->display, scene->bounds.min().z(), scene->bounds.max().z());
    } else {
      renderer_->set_mesh(TriangleMesh{}, 0.0, 1.0);
      scan_faces_ = 0;
    }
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

namespace {

bool same(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() && (a.size() == 0 || a == b);
}

}  // namespace

// The arm now (light grey: the joints the controller reports, else from its progress along
// the motion it was sent, else home) and, when a joint motion is solved, at planned_time_ along it (yellow), with
// that pose's tool frame.
void Console::arm_lines(std::vector<ColouredVertex>& lines, std::vector<ColouredVertex>& joints) {
  const operation::Operation& op = model_.operation();
  const std::shared_ptr<const operation::Joints> solved = op.joints();
  const std::shared_ptr<const operation::Upload> upload = op.upload_state();
  const std::shared_ptr<const arm::ArmModel> arm_model = solved && solved->model ? solved->model : op.arm_model();
  const Iso3 X_VB = solved ? solved->X_VB : op.arm_setup().X_VB;
  shown_q_now_ = arm::home(*arm_model);
  if (const auto q = model_.reported_joints(); q && q->size() == static_cast<Eigen::Index>(arm_model->dof()))
    shown_q_now_ = *q;  // the controller's own report of its encoders
  else if (solved && upload && upload->accepted && upload->name == "joints")
    if (const auto q = current_joints(solved->joints, upload->report.document_crc, model_.controller_status()))
      shown_q_now_ = *q;
  shown_q_planned_.resize(0);
  if (solved)
    if (const auto q = joints_at(solved->joints, planned_time_)) shown_q_planned_ = *q;
  if (!show_arm_) return;
  auto draw = [&](const Eigen::VectorXd& q, const float* colour) {
    const ArmSkeleton s = arm_skeleton(*arm_model, X_VB, q);
    for (std::size_t i = 0; i + 1 < s.points_V.size(); ++i) {
      lines.push_back(vertex(s.points_V[i], colour));
      lines.push_back(vertex(s.points_V[i + 1], colour));
    }
    for (const Vec3& p : s.points_V) joints.push_back(vertex(p, colour));
    return s;
  };
  draw(shown_q_now_, kArmNowRgb);
  if (shown_q_planned_.size() > 0) {
    const ArmSkeleton s = draw(shown_q_planned_, kArmPlannedRgb);
    const float red[3] = {1, 0.2f, 0.2f}, green[3] = {0.2f, 1, 0.2f}, blue[3] = {0.3f, 0.5f, 1};
    const double length = 0.06 * scene_radius_;
    const Vec3 p = s.X_VT.translation();
    int k = 0;
    for (const float* c : {red, green, blue}) {
      lines.push_back(vertex(p, c));
      lines.push_back(vertex(p + length * s.X_VT.linear().col(k++), c));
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
  const Eigen::VectorXd q_now = shown_q_now_, q_planned = shown_q_planned_;
  std::vector<ColouredVertex> arm, arm_joints;
  arm_lines(arm, arm_joints);
  const bool arm_changed = !same(q_now, shown_q_now_) || !same(q_planned, shown_q_planned_) ||
                           show_arm_ != shown_show_arm_;
  if (arm_changed || !shown_once_) {
    renderer_->set_layer(Layer::kArm, arm);
    renderer_->set_layer(Layer::kArmJoints, arm_joints);
    shown_show_arm_ = show_arm_;
  }
  const bool aim_changed = aim != shown_aim_ || camera != shown_camera_;
  if (shown_once_ && plan == shown_plan_ && reach == shown_reach_ && targets == shown_targets_ && !aim_changed &&
      colour_by_accuracy_ == shown_by_accuracy_)
    return;
  shown_once_ = true;
  shown_plan_ = plan;
  shown_reach_ = reach;
  shown_targets_ = targets;
  shown_aim_ = aim;
  shown_camera_ = camera;
  shown_by_accuracy_ = colour_by_accuracy_;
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
    // The points by reach (green, red; white before the check) or by the accuracy the scan
    // allows (the approach's expected error: green 0 .. red at the warning threshold).
    const bool have_reach = reach && reach->report.points.size() == pts.size();
    const path::QualityReport* quality = plan->result ? &plan->result->quality : nullptr;
    const bool have_accuracy = quality && quality->has_accuracy && quality->angle_sigma_rad.size() == pts.size();
    for (std::size_t i = 0; i < pts.size(); ++i) {
      float rgb[3];
      const float* c = kUncheckedRgb;
      if (colour_by_accuracy_) {
        if (have_accuracy) {
          const Vec3f a = accuracy_colour(quality->angle_sigma_rad[i] * 180.0 / M_PI, path::kAccuracyWarnAngleDeg);
          rgb[0] = a.x();
          rgb[1] = a.y();
          rgb[2] = a.z();
          c = rgb;
        }
      } else if (have_reach) {
        c = reach->report.points[i].reachable ? kReachableRgb : kUnreachableRgb;
      }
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
}

// The camera's picture is made on camera_worker_ (a BVH ray cast per pixel takes longer
// than a frame on a large scan): a new one is asked for whenever the scene or the aim
// changes, and the newest finished one is shown; the window never waits for it.
void Console::sync_video() {
  CameraRequest want{shown_scene_, CameraPose{model_.camera_position(), model_.pan_deg(), model_.tilt_deg()},
                     video_intrinsics_, {}};
  const Clock::time_point now = Clock::now();
  // Live, the picture is the simulator's camera on the moving vehicle: made anew at most
  // every 100 ms while the worker is idle (the drawing never waits for it), and at once
  // when the aim changes.
  bool stale = false;
#ifdef AIMPATH_GUI_HAS_SIM
  if (live_) {
    LiveSim* sim = live_.get();
    want.source = [sim](const CameraPose& pose, const CameraIntrinsics& intrinsics) {
      return sim->render(pose.pan_deg, pose.tilt_deg, intrinsics);
    };
    stale = camera_worker_.idle() && now - last_video_request_ >= std::chrono::milliseconds(100);
  }
#endif
  const bool changed = !video_requested_ || video_requested_->scene != want.scene ||
                       video_requested_->pose.position_V != want.pose.position_V ||
                       video_requested_->pose.pan_deg != want.pose.pan_deg ||
                       video_requested_->pose.tilt_deg != want.pose.tilt_deg;
  if (changed || stale) {
    video_requested_id_ = camera_worker_.request(want);
    if (changed) video_aim_id_ = video_requested_id_;
    video_requested_ = std::move(want);
    last_video_request_ = now;
  }
  const std::optional<CameraFrame> frame = camera_worker_.take_newer(video_seen_);
  if (!frame) return;
  video_pose_ = frame->request.pose;
  video_shown_ = true;
  if (!video_texture_) glGenTextures(1, &video_texture_);
  glBindTexture(GL_TEXTURE_2D, video_texture_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, frame->image.width, frame->image.height, 0, GL_RGB, GL_UNSIGNED_BYTE,
               frame->image.rgb.data());
  glBindTexture(GL_TEXTURE_2D, 0);
}

// The picture of the aim as it is now is shown (live, the refreshes that follow it are not
// waited for: they never stop).
bool Console::camera_settled() const {
  if (live_mode_) return video_seen_ >= video_aim_id_;
  return camera_worker_.idle() && video_seen_ >= video_requested_id_;
}

}  // namespace aimpath::gui::detail
