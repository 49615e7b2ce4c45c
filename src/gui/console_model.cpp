#include "aimpath/gui/console_model.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <utility>

#include "aimpath/collision/checker.hpp"
#include "aimpath/core/text_numbers.hpp"
#include "aimpath/gui/mesh_lod.hpp"
#include "aimpath/path/planner.hpp"
#include "aimpath/path/template_curve.hpp"

namespace aimpath::gui {
namespace {

std::optional<path::Orientation> orientation_from(const std::string& text) {
  if (text == "surface") return path::Orientation::kSurface;
  if (text == "face") return path::Orientation::kFace;
  if (text == "smooth") return path::Orientation::kSmooth;
  return std::nullopt;
}

// Execute waits for the run's length and this much more (as `aimpath send --execute`).
constexpr double kRunMarginS = 5.0;

operation::Result failed(operation::Status status, std::string message) {
  operation::Result r;
  r.status = status;
  r.message = std::move(message);
  return r;
}

std::string first_line(const std::string& name, const operation::Result& r) {
  std::string line = name + ": " + operation::to_string(r.status);
  if (!r.message.empty()) line += ": " + r.message;
  else if (!r.details.empty()) line += ": " + r.details.front();
  return line;
}

}  // namespace

ConsoleModel::ConsoleModel() : worker_([this] { worker_loop(); }) {}

ConsoleModel::~ConsoleModel() {
  op_.cancel();
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
    jobs_.clear();
  }
  cv_.notify_all();
  poll_cv_.notify_all();
  worker_.join();
  if (poller_.joinable()) poller_.join();
  for (std::thread& t : stoppers_) t.join();
}

void ConsoleModel::worker_loop() {
  for (;;) {
    std::pair<std::string, std::function<operation::Result()>> job;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [this] { return quit_ || !jobs_.empty(); });
      if (quit_) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
      running_job_ = true;
    }
    operation::Result result;
    try {
      result = job.second();
    } catch (const std::exception& e) {
      result = failed(operation::Status::kFailed, e.what());
    }
    record(job.first, result);
    {
      std::lock_guard lock(mutex_);
      running_job_ = false;
    }
    cv_.notify_all();
  }
}

void ConsoleModel::post(std::string name, std::function<operation::Result()> job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.emplace_back(std::move(name), std::move(job));
  }
  cv_.notify_all();
}

void ConsoleModel::record(const std::string& name, const operation::Result& result) {
  std::lock_guard lock(mutex_);
  last_ = {name, result};
  results_[name] = result;
  log_.push_back(first_line(name, result));
}

void ConsoleModel::wait_idle() {
  std::unique_lock lock(mutex_);
  cv_.wait(lock, [this] { return !running_job_ && jobs_.empty(); });
}

bool ConsoleModel::busy() const {
  std::lock_guard lock(mutex_);
  return running_job_ || !jobs_.empty();
}

operation::Progress ConsoleModel::progress() const { return op_.progress(); }

void ConsoleModel::cancel() { op_.cancel(); }

// ---- Camera ----

void ConsoleModel::set_camera_position(const Vec3& p_V) {
  std::lock_guard lock(mutex_);
  camera_V_ = p_V;
}

Vec3 ConsoleModel::camera_position() const {
  std::lock_guard lock(mutex_);
  return camera_V_;
}

void ConsoleModel::set_pan_tilt(double pan_deg, double tilt_deg) {
  std::lock_guard lock(mutex_);
  double pan = std::remainder(pan_deg, 360.0);
  if (pan <= -180.0) pan += 360.0;
  pan_deg_ = pan;
  tilt_deg_ = std::clamp(tilt_deg, -90.0, 90.0);
}

void ConsoleModel::nudge_pan_tilt(double dpan_deg, double dtilt_deg) {
  double pan, tilt;
  {
    std::lock_guard lock(mutex_);
    pan = pan_deg_ + dpan_deg;
    tilt = tilt_deg_ + dtilt_deg;
  }
  set_pan_tilt(pan, tilt);
}

double ConsoleModel::pan_deg() const {
  std::lock_guard lock(mutex_);
  return pan_deg_;
}

double ConsoleModel::tilt_deg() const {
  std::lock_guard lock(mutex_);
  return tilt_deg_;
}

std::optional<Vec3> ConsoleModel::aim_point() const {
  std::shared_ptr<const SceneMesh> scene;
  path::Indication axis;
  {
    std::lock_guard lock(mutex_);
    scene = scene_;
    axis = path::indication_from_pan_tilt_deg(camera_V_, pan_deg_, tilt_deg_);
  }
  if (!scene || !scene->bvh) return std::nullopt;
  const std::optional<raycast::Hit> hit = scene->bvh->first_hit({axis.origin_V, axis.direction_V});
  if (!hit) return std::nullopt;
  return hit->point;
}

// ---- Scan ----

void ConsoleModel::make_scene_from(const TriangleMesh& mesh) {
  auto scene = std::make_shared<SceneMesh>();
  scene->mesh.vertices = mesh.vertices;
  scene->mesh.faces = mesh.faces;
  scene->bvh = std::make_unique<raycast::Bvh>(scene->mesh);
  for (const Vec3& v : scene->mesh.vertices) scene->bounds.extend(v);
  std::size_t faces;
  {
    std::lock_guard lock(mutex_);
    faces = display_faces_;
  }
  scene->display = display_lod(scene->mesh, faces);
  std::lock_guard lock(mutex_);
  scene_ = std::move(scene);
  // The list's points are those of the rays on the new mesh.
  for (TargetRow& row : targets_) {
    const auto hit = scene_->bvh->first_hit({row.indication.origin_V, row.indication.direction_V});
    row.point_V = hit ? std::optional<Vec3>(hit->point) : std::nullopt;
  }
}

void ConsoleModel::load(const std::string& path) {
  {
    std::lock_guard lock(mutex_);
    check_failed_ = false;
  }
  post("load", [this, path] {
    operation::Result r = op_.load_scan(path);
    if (!r.ok()) return r;
    const std::shared_ptr<const operation::Scan> scan = op_.scan();
    if (scan && scan->mesh) {
      make_scene_from(*scan->mesh);
      r.details.push_back(path + ": " + std::to_string(scan->mesh->num_faces()) + " triangles");
    } else if (scan && scan->cloud) {
      std::lock_guard lock(mutex_);
      scene_.reset();
      r.details.push_back(path + ": " + std::to_string(scan->cloud->size()) + " points (meshed by plan)");
    }
    return r;
  });
}

void ConsoleModel::set_scan(operation::Scan scan) {
  {
    std::lock_guard lock(mutex_);
    check_failed_ = false;
  }
  auto shared = std::make_shared<operation::Scan>(std::move(scan));
  post("scan", [this, shared] {
    const std::string source = shared->source;
    op_.set_scan(std::move(*shared));
    operation::Result r;
    const std::shared_ptr<const operation::Scan> now = op_.scan();
    if (now && now->mesh) {
      make_scene_from(*now->mesh);
      r.details.push_back(source + ": " + std::to_string(now->mesh->num_faces()) + " triangles");
    } else if (now && now->cloud) {
      std::lock_guard lock(mutex_);
      scene_.reset();
      r.details.push_back(source + ": " + std::to_string(now->cloud->size()) + " points (meshed by plan)");
    }
    return r;
  });
}

void ConsoleModel::set_display_faces(std::size_t faces) {
  std::lock_guard lock(mutex_);
  display_faces_ = std::max<std::size_t>(faces, 1);
}

std::shared_ptr<const SceneMesh> ConsoleModel::scene() const {
  std::lock_guard lock(mutex_);
  return scene_;
}

// ---- Targets ----

bool ConsoleModel::set_target() {
  if (busy()) return false;
  TargetRow row;
  std::shared_ptr<const SceneMesh> scene;
  {
    std::lock_guard lock(mutex_);
    row.pan_deg = pan_deg_;
    row.tilt_deg = tilt_deg_;
    row.indication = path::indication_from_pan_tilt_deg(camera_V_, pan_deg_, tilt_deg_);
    scene = scene_;
  }
  if (scene && scene->bvh) {
    const auto hit = scene->bvh->first_hit({row.indication.origin_V, row.indication.direction_V});
    if (hit) row.point_V = hit->point;
  }
  op_.add_indication(row.indication);
  std::lock_guard lock(mutex_);
  targets_.push_back(row);
  check_failed_ = false;
  return true;
}

bool ConsoleModel::undo() {
  if (busy()) return false;
  if (!op_.undo_indication()) return false;
  std::lock_guard lock(mutex_);
  if (!targets_.empty()) targets_.pop_back();
  check_failed_ = false;
  return true;
}

void ConsoleModel::clear() {
  if (busy()) return;
  op_.clear_indications();
  std::lock_guard lock(mutex_);
  targets_.clear();
  check_failed_ = false;
}

std::vector<TargetRow> ConsoleModel::targets() const {
  std::vector<TargetRow> rows;
  {
    std::lock_guard lock(mutex_);
    rows = targets_;
  }
  // After a plan the list shows the planner's A_i (on the surface the mode used).
  const std::shared_ptr<const operation::Plan> plan = op_.plan_result();
  if (plan && plan->result && plan->result->trajectory.targets.size() == rows.size())
    for (std::size_t i = 0; i < rows.size(); ++i) rows[i].point_V = plan->result->trajectory.targets[i];
  return rows;
}

// ---- Plan ----

std::string ConsoleModel::set_form(const PlanForm& form) {
  const std::optional<path::PlanMode> mode = path::plan_mode_from_string(form.mode);
  if (!mode) return "mode '" + form.mode + "': expected auto, flat, transect or template";
  const std::optional<path::Orientation> orientation = orientation_from(form.orientation);
  if (!orientation) return "orientation '" + form.orientation + "': expected surface, face or smooth";
  if (!(form.step >= 0.0) || !std::isfinite(form.step)) return "step: expected a number >= 0";
  if (!(form.standoff >= 0.0) || !std::isfinite(form.standoff)) return "standoff: expected a number >= 0";
  if (!(form.speed > 0.0) || !std::isfinite(form.speed)) return "speed: expected a number > 0";
  if (!(form.template_length >= 0.0) || !std::isfinite(form.template_length))
    return "template length: expected a number >= 0 (0: |A1A2|)";
  operation::PlanOptions options;
  options.mode = *mode;
  options.step = form.step;
  options.standoff = form.standoff;
  options.orientation = *orientation;
  options.bridge_gaps = form.bridge_gaps;
  if (*mode == path::PlanMode::kTemplate) {
    if (form.template_expression.empty() && form.template_points.empty())
      return "template mode needs a template expression or a file of template points";
    try {
      if (!form.template_expression.empty()) {
        path::validate_template_expression(form.template_expression);
        options.template_curve = path::TemplateCurve::from_expression(form.template_expression);
      } else {
        options.template_curve = path::read_template_points(form.template_points);
      }
    } catch (const std::exception& e) {
      return e.what();
    }
    if (form.template_length > 0.0) options.template_length = form.template_length;
    options.skip_off_surface = form.skip_off_surface;
  }
  if (busy()) return "a step is running";
  op_.set_plan_options(options);
  operation::MotionOptions motion = op_.motion_options();
  if (motion.timing.speed != form.speed) {
    motion.timing.speed = form.speed;
    op_.set_motion_options(motion);
  }
  operation::ArmSetup setup = op_.arm_setup();
  if (setup.slow_down != form.slow_down) {
    setup.slow_down = form.slow_down;
    op_.set_arm(setup);
  }
  std::lock_guard lock(mutex_);
  form_ = form;
  check_failed_ = false;
  return {};
}

PlanForm ConsoleModel::form() const {
  std::lock_guard lock(mutex_);
  return form_;
}

std::string ConsoleModel::set_arm_form(const ArmForm& form) {
  Iso3 X_VB;
  try {
    X_VB = parse_xyz_rpy_deg(form.mount, "mount");
  } catch (const InputError& e) {
    return e.what();
  }
  std::shared_ptr<const arm::ArmModel> model;
  try {
    arm::UrdfOptions options;
    options.tool_link = form.tool_link;
    if (form.urdf.empty() && !form.tool_link.empty())
      model = std::make_shared<arm::ArmModel>(arm::parse_urdf(arm::paper_arm_urdf(), "paper_5dof.urdf", options));
    else if (!form.urdf.empty())
      model = std::make_shared<arm::ArmModel>(arm::load_urdf(form.urdf, options));
  } catch (const std::exception& e) {
    return e.what();
  }
  if (busy()) return "a step is running";
  operation::ArmSetup setup = op_.arm_setup();
  setup.model = std::move(model);
  setup.X_VB = X_VB;
  setup.solve.q_current.reset();  // the joints of another arm do not fit this one
  op_.set_arm(setup);
  std::lock_guard lock(mutex_);
  arm_form_ = form;
  check_failed_ = false;
  return {};
}

ArmForm ConsoleModel::arm_form() const {
  std::lock_guard lock(mutex_);
  return arm_form_;
}

std::vector<Eigen::Vector2d> ConsoleModel::template_preview() const {
  const PlanForm form = this->form();
  const operation::PlanOptions options = op_.plan_options();
  if (form.mode != "template" || options.mode != path::PlanMode::kTemplate) return {};
  double length = form.template_length;
  if (!(length > 0.0)) {
    const std::vector<TargetRow> rows = targets();
    length = rows.size() >= 2 && rows[0].point_V && rows[1].point_V ? (*rows[1].point_V - *rows[0].point_V).norm() : 1.0;
  }
  if (!(length > 0.0)) length = 1.0;
  try {
    return path::sample_template(options.template_curve, length, length / 200.0);
  } catch (const std::exception&) {
    return {};
  }
}

std::string ConsoleModel::mode_explanation() const {
  const std::shared_ptr<const operation::Plan> plan = op_.plan_result();
  if (!plan || !plan->result) return {};
  const path::PlanResult& r = *plan->result;
  const std::string mode = path::to_string(r.mode);
  if (!plan->request || plan->request->mode != path::PlanMode::kAuto)
    return "The " + mode + " mode ran because it was asked for.";
  auto terms_after = [&](const std::string& prefix) {
    return r.reason.rfind(prefix, 0) == 0 ? r.reason.substr(prefix.size()) : r.reason;
  };
  if (r.mode == path::Mode::kFlat)
    return "Auto chose flat: the fitted plane is within the flatness limits (" + terms_after("plane fit flat: ") +
           "), so the path lies on the plane.";
  if (r.reason.rfind("not flat: ", 0) == 0)
    return "Auto chose " + mode + ": the scan departs from its fitted plane beyond the flatness limits (" +
           terms_after("not flat: ") + "), so the path follows the scan's mesh.";
  return "Auto chose " + mode + ": " + r.reason + ".";
}

bool ConsoleModel::can_set_target() const { return !busy(); }

bool ConsoleModel::can_plan() const {
  return !busy() && op_.scan() != nullptr && !op_.indications().empty();
}

bool ConsoleModel::can_check() const { return !busy() && op_.plan_result() != nullptr; }

bool ConsoleModel::plan() {
  if (!can_plan()) return false;
  {
    std::lock_guard lock(mutex_);
    check_failed_ = false;
  }
  post("plan", [this] {
    operation::Result r = op_.plan();
    const std::shared_ptr<const operation::SurfaceModel> surface = op_.surface();
    const std::shared_ptr<const operation::Scan> scan = op_.scan();
    const bool have_scene = this->scene() != nullptr;
    if (r.ok() && !have_scene && surface && surface->mesh && scan && scan->cloud)
      make_scene_from(surface->mesh->mesh);
    return r;
  });
  return true;
}

bool ConsoleModel::check() {
  if (!can_check()) return false;
  post("check", [this] {
    bool start_at_reported;
    {
      std::lock_guard lock(mutex_);
      start_at_reported = start_at_reported_;
    }
    if (start_at_reported) {
      operation::ArmSetup setup = op_.arm_setup();
      const std::optional<Eigen::VectorXd> q = reported_joints();
      if (!q) {
        std::lock_guard lock(mutex_);
        check_failed_ = true;
        check_message_ = "the controller reports no joints yet: the motion cannot start where the arm is";
        return failed(operation::Status::kNotReady, check_message_);
      }
      setup.solve.q_current = *q;
      setup.validation.q_current = *q;
      collision::Obstacles obstacles;
      obstacles.hull_box = collision::paper_hull();
      setup.collision = obstacles;
      setup.transit_from = *q;
      setup.transit_back = *q;
      op_.set_arm(setup);
    }
    operation::Result reach = op_.reach();
    operation::Result solved = op_.smooth_and_solve();
    if (!reach.ok() && solved.ok()) solved.warnings.push_back(reach.message);
    if (reach.ok()) solved.details.insert(solved.details.begin(), reach.details.begin(), reach.details.end());
    std::lock_guard lock(mutex_);
    check_failed_ = !op_.joints();
    check_message_ = solved.message;
    if (solved.ok())
      for (const std::string& line : solved.details)
        if (line.rfind("valid:", 0) == 0) check_message_ = line;
    return solved;
  });
  return true;
}

Validation ConsoleModel::validation() const {
  const std::shared_ptr<const operation::Joints> joints = op_.joints();
  if (joints) return joints->valid() ? Validation::kValid : Validation::kNotValid;
  std::lock_guard lock(mutex_);
  return check_failed_ ? Validation::kNotValid : Validation::kNotChecked;
}

std::string ConsoleModel::validation_text() const {
  const std::shared_ptr<const operation::Joints> joints = op_.joints();
  std::string message;
  {
    std::lock_guard lock(mutex_);
    message = check_message_;
  }
  switch (validation()) {
    case Validation::kValid: return "VALID: " + message;
    case Validation::kNotValid:
      return "NOT VALID: " + (joints && joints->issue ? joints->issue->message() : message);
    case Validation::kNotChecked: break;
  }
  return "not checked";
}

// ---- Controller ----

std::string ConsoleModel::connect(const std::string& host_port) {
  if (busy()) return "a step is running";
  try {
    const link::Endpoint to = link::parse_endpoint(host_port);
    auto socket = std::make_unique<link::UdpSocket>();
    auto stop_socket = std::make_unique<link::UdpSocket>();
    auto poll_socket = std::make_unique<link::UdpSocket>();
    auto client = std::make_unique<link::ControllerClient>(*socket, to);
    auto stop_client = std::make_unique<link::ControllerClient>(*stop_socket, to);
    auto poll_client = std::make_unique<link::ControllerClient>(*poll_socket, to);
    // The arm's joints in every STATUS from a controller that knows them.
    client->request_joint_state(true);
    stop_client->request_joint_state(true);
    poll_client->request_joint_state(true);
    std::lock_guard lock(mutex_);
    if (polling_ || poll_wanted_) return "a status request is under way";
    socket_ = std::move(socket);
    stop_socket_ = std::move(stop_socket);
    client_ = std::move(client);
    stop_client_ = std::move(stop_client);
    poll_socket_ = std::move(poll_socket);
    poll_client_ = std::move(poll_client);
    if (!poller_.joinable()) poller_ = std::thread([this] { poll_loop(); });
    return {};
  } catch (const std::exception& e) {
    return e.what();
  }
}

bool ConsoleModel::connected() const {
  std::lock_guard lock(mutex_);
  return client_ != nullptr;
}

std::string ConsoleModel::controller_name() const {
  std::lock_guard lock(mutex_);
  return client_ ? client_->controller().to_string() : std::string();
}

bool ConsoleModel::can_execute() const {
  if (validation() != Validation::kValid || busy()) return false;
  std::lock_guard lock(mutex_);
  return client_ != nullptr && !confirming_;
}

bool ConsoleModel::request_execute() {
  if (!can_execute()) return false;
  std::lock_guard lock(mutex_);
  confirming_ = true;
  return true;
}

bool ConsoleModel::awaiting_confirmation() const {
  std::lock_guard lock(mutex_);
  return confirming_;
}

void ConsoleModel::cancel_execute() {
  std::lock_guard lock(mutex_);
  confirming_ = false;
}

bool ConsoleModel::confirm_execute() {
  {
    std::lock_guard lock(mutex_);
    if (!confirming_) return false;
    confirming_ = false;
  }
  if (!can_execute()) return false;
  post("execute", [this] {
    link::ControllerClient* client;
    {
      std::lock_guard lock(mutex_);
      client = client_.get();
    }
    operation::Result up = op_.upload(*client);
    if (!up.ok()) return up;
    // The run's whole length and a margin, as `aimpath send --execute` waits.
    link::ExecuteOptions run_options;
    if (const std::shared_ptr<const operation::Joints> joints = op_.joints(); joints && !joints->joints.samples.empty())
      run_options.timeout = std::chrono::milliseconds(static_cast<long long>(
          1e3 * (joints->joints.samples.back().t - joints->joints.samples.front().t + kRunMarginS)));
    operation::Result run = op_.execute(*client, run_options, [this](const link::StatusPayload& s) {
      std::lock_guard lock(mutex_);
      status_ = s;
    });
    run.details.insert(run.details.begin(), up.details.begin(), up.details.end());
    return run;
  });
  return true;
}

void ConsoleModel::stop() {
  op_.cancel();
  std::lock_guard lock(mutex_);
  confirming_ = false;
  log_.push_back("STOP");
  if (!stop_client_) return;
  link::ControllerClient* client = stop_client_.get();
  stoppers_.emplace_back([this, client] {
    operation::Result r = op_.stop(*client);
    std::optional<link::StatusPayload> status;
    if (r.ok()) {
      try {  // the state STOP left (HOLD), so that the panel offers ARM
        link::SendOptions options;
        options.timeout = std::chrono::milliseconds(1000);
        status = client->command(link::MessageType::kHeartbeat, options);
      } catch (const std::exception&) {
      }
    }
    std::lock_guard lock(mutex_);
    if (status) status_ = status;
    log_.push_back(first_line("stop", r));
  });
}

void ConsoleModel::poll_loop() {
  for (;;) {
    link::ControllerClient* client;
    {
      std::unique_lock lock(mutex_);
      poll_cv_.wait(lock, [this] { return quit_ || poll_wanted_; });
      if (quit_) return;
      poll_wanted_ = false;
      polling_ = true;
      client = poll_client_.get();
    }
    std::optional<link::StatusPayload> status;
    try {
      link::SendOptions options;
      options.timeout = std::chrono::milliseconds(200);
      status = client->command(link::MessageType::kHeartbeat, options);
    } catch (const std::exception&) {
    }
    std::lock_guard lock(mutex_);
    // A step that started meanwhile reports its own statuses.
    if (status && !running_job_ && jobs_.empty()) status_ = status;
    polling_ = false;
  }
}

bool ConsoleModel::command_async(link::MessageType type, const std::string& name) {
  std::lock_guard lock(mutex_);
  if (!stop_client_) return false;
  link::ControllerClient* client = stop_client_.get();
  stoppers_.emplace_back([this, client, type, name] {
    std::string line;
    try {
      link::SendOptions options;
      options.timeout = std::chrono::milliseconds(2000);
      const link::StatusPayload status = client->command(type, options);
      line = name + ": ok: controller " + link::to_string(status.state) +
             (status.message.empty() ? std::string() : " (" + status.message + ")");
      std::lock_guard lock(mutex_);
      status_ = status;
    } catch (const std::exception& e) {
      line = name + ": failed: " + e.what();
    }
    std::lock_guard lock(mutex_);
    log_.push_back(line);
  });
  return true;
}

bool ConsoleModel::rearm() {
  std::lock_guard lock(mutex_);
  if (!stop_client_) return false;
  link::ControllerClient* client = stop_client_.get();
  stoppers_.emplace_back([this, client] {
    const operation::Result r = op_.rearm(*client);
    std::optional<link::StatusPayload> status;
    try {  // the state ARM left, for the panel (no run is supervised in HOLD)
      link::SendOptions options;
      options.timeout = std::chrono::milliseconds(1000);
      status = client->command(link::MessageType::kHeartbeat, options);
    } catch (const std::exception&) {
    }
    std::lock_guard lock(mutex_);
    if (status) status_ = status;
    log_.push_back(r.ok() && !r.details.empty() ? "rearm: ok: " + r.details.front().substr(7) : first_line("rearm", r));
  });
  return true;
}

bool ConsoleModel::query_status() {
  // A HEARTBEAT feeds the controller's watchdog: never from here while a run is supervised
  // by the worker's own heartbeats, so that a stalled run still trips it.
  if (busy()) return false;
  return command_async(link::MessageType::kHeartbeat, "status");
}

bool ConsoleModel::poll_status() {
  if (busy()) return false;
  std::lock_guard lock(mutex_);
  if (!poll_client_ || poll_wanted_ || polling_) return false;
  poll_wanted_ = true;
  poll_cv_.notify_all();
  return true;
}

std::optional<Eigen::VectorXd> ConsoleModel::reported_joints() const {
  const std::optional<link::StatusPayload> status = controller_status();
  const std::size_t dof = op_.arm_model()->dof();
  if (!status || !status->joints || status->joints->joint_count != dof) return std::nullopt;
  Eigen::VectorXd q(static_cast<Eigen::Index>(dof));
  for (std::size_t i = 0; i < dof; ++i) q[static_cast<Eigen::Index>(i)] = status->joints->q[i];
  return q;
}

std::optional<Eigen::VectorXd> ConsoleModel::reported_joint_speeds() const {
  const std::optional<link::StatusPayload> status = controller_status();
  const std::size_t dof = op_.arm_model()->dof();
  if (!status || !status->joints || status->joints->joint_count != dof) return std::nullopt;
  Eigen::VectorXd qd(static_cast<Eigen::Index>(dof));
  for (std::size_t i = 0; i < dof; ++i) qd[static_cast<Eigen::Index>(i)] = status->joints->qd[i];
  return qd;
}

void ConsoleModel::set_start_at_reported_joints(bool on) {
  std::lock_guard lock(mutex_);
  start_at_reported_ = on;
}

bool ConsoleModel::can_rearm() const {
  const std::optional<link::StatusPayload> status = controller_status();
  std::lock_guard lock(mutex_);
  return stop_client_ && status && status->state == link::ControllerState::kHold;
}

std::optional<link::StatusPayload> ConsoleModel::controller_status() const {
  const std::shared_ptr<const operation::Upload> upload = op_.upload_state();
  std::lock_guard lock(mutex_);
  if (status_) return status_;
  if (upload && upload->status) return upload->status;
  return std::nullopt;
}

std::pair<std::string, operation::Result> ConsoleModel::last_result() const {
  std::lock_guard lock(mutex_);
  return last_;
}

std::optional<operation::Result> ConsoleModel::result_of(const std::string& name) const {
  std::lock_guard lock(mutex_);
  const auto it = results_.find(name);
  if (it == results_.end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> ConsoleModel::log() const {
  std::lock_guard lock(mutex_);
  return log_;
}

}  // namespace aimpath::gui
