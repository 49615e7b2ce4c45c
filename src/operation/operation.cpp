#include "aimpath/operation/operation.hpp"

#include <cstdio>
#include <iomanip>
#include <sstream>
#include <utility>

#include "aimpath/arm/joints_io.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/motion/timed_io.hpp"
#include "aimpath/operation/documents.hpp"

namespace aimpath::operation {
namespace {

// Thrown at a phase boundary when cancel() was called; becomes Status::kCancelled.
struct Cancelled {};

Result status_result(Status status, std::string message) {
  Result r;
  r.status = status;
  r.message = std::move(message);
  return r;
}

// Runs body, turning the library's exceptions into a Result: the message is the
// exception's, word for word (the command line prints it as it printed the exception).
template <class Body>
Result guarded(Body&& body) {
  try {
    return body();
  } catch (const Cancelled&) {
    return status_result(Status::kCancelled, "cancelled");
  } catch (const link::ControllerRefused& e) {
    return status_result(Status::kRefused, e.what());
  } catch (const InputError& e) {
    return status_result(Status::kInvalidInput, e.what());
  } catch (const IoError& e) {
    return status_result(Status::kIoError, e.what());
  } catch (const ProcessingError& e) {
    return status_result(Status::kFailed, e.what());
  }
}

PointCloud cloud_of(const std::vector<Vec3>& points) {
  PointCloud cloud;
  cloud.points = points;
  cloud.width = points.size();
  return cloud;
}

// The planner's recommended preparation for the orientation, with the user's overrides.
path::MeshSurfaceOptions mesh_options(const SurfaceOptions& options, path::Orientation orientation) {
  path::MeshSurfaceOptions out = path::mesh_surface_options_for(orientation);
  out.normals.radius = options.normal_radius;
  out.normals.min_radius = options.tool_radius;
  if (options.smooth_radius) out.normals.smooth_radius = *options.smooth_radius;
  out.estimate_normals = out.estimate_normals || out.normals.smooth_radius != 0.0;
  return out;
}

path::TrajectoryDocument plan_document(const path::PlanRequest& request, const path::PlanResult& result,
                                       const std::string& surface_file, std::vector<std::string> warnings) {
  path::TrajectoryDocument document;
  document.trajectory = result.trajectory;
  if (result.on_mesh) {
    document.surface.kind = path::SurfaceRecord::Kind::kMesh;
    document.surface.file = surface_file;
    document.surface.vertices = request.mesh->mesh.num_vertices();
    document.surface.faces = request.mesh->mesh.num_faces();
  } else {
    document.surface.kind = path::SurfaceRecord::Kind::kPlane;
    document.surface.plane = request.plane_fit->plane;
  }
  document.standoff = request.standoff;
  document.orientation = request.orientation;
  document.quality = result.quality;
  document.warnings = std::move(warnings);
  return document;
}

// A TIMED.json file's path rebuilt for the time-optimal timing: its samples (position,
// approach, travel direction, at least kRebuildSpacing apart along the arc length, and the
// last) fitted by a spline within kRebuildTolerance, far inside the smoothing tolerance
// the file was made with. The samples lie on a smooth spline already, so this stays on it.
constexpr double kRebuildSpacing = 1e-3;    // m
constexpr double kRebuildTolerance = 1e-4;  // m
// Rounds of the time-optimal timing, each with the joint limits lowered by what the last
// one's samples exceeded them by.
constexpr int kTimingRounds = 4;
// The largest limit_ratio taken for sampling between stations (a few percent over the
// limits, as arm::TimeOptimalOptions::joint_margin says); more is a path the arm cannot
// follow there, which validation reports.
constexpr double kSamplingExcess = 1.05;

motion::SmoothPath rebuilt_path(const motion::TimedTrajectory& timed, const std::string& source) {
  path::Trajectory trajectory;
  const auto& in = timed.samples;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const bool last = i + 1 == in.size();
    if (!trajectory.points.empty() && !last && in[i].s - trajectory.points.back().s < kRebuildSpacing) continue;
    if (last && !trajectory.points.empty() && in[i].s - trajectory.points.back().s < 0.5 * kRebuildSpacing &&
        trajectory.points.size() > 1)
      trajectory.points.pop_back();
    path::TrajectoryPoint pt;
    pt.p = in[i].p;
    pt.a = in[i].a;
    pt.n = in[i].n;
    pt.o = in[i].o;
    pt.s = in[i].s;
    trajectory.points.push_back(pt);
  }
  motion::SmoothOptions options;
  options.tolerance = kRebuildTolerance;
  try {
    return motion::smooth_path(trajectory, options);
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
}

// The lines that say where the time-optimal timing slows the tool below the requested
// speed, and which limit holds it there.
std::vector<std::string> slow_down_summary(const Joints& j, double requested_duration,
                                           const std::optional<motion::SmoothPath>& rebuilt,
                                           const std::string& source, double joint_margin) {
  const arm::TimeOptimalReport& r = *j.time_optimal;
  std::ostringstream head;
  head.precision(3);
  head << std::fixed << "slow-down: time-optimal under the joint limits, " << r.duration << " s (" << requested_duration
       << " s at the requested speed: x " << j.slow_down_factor << " overall); at " << r.speed << " m/s on "
       << std::setprecision(0) << 100.0 * r.at_speed_fraction << " % of the path, slower on " << r.slow.size()
       << " stretches";
  if (joint_margin != arm::TimeOptimalOptions{}.joint_margin)
    head << std::setprecision(1) << "; joint limits used at " << 100.0 * (1.0 - joint_margin)
         << " % (their 100 Hz samples exceeded them at " << 100.0 * (1.0 - arm::TimeOptimalOptions{}.joint_margin)
         << " %)";
  if (rebuilt)
    head << std::setprecision(3) << "; the path rebuilt from " << source << "'s samples (within "
         << rebuilt->max_deviation * 1e3 << " mm)";
  std::vector<std::string> lines = {head.str()};
  std::istringstream stretches(r.summary());
  for (std::string line; std::getline(stretches, line);) lines.push_back("slow: " + line);
  return lines;
}

std::vector<std::string> ik_summary(const Joints& j) {
  double max_p = 0, max_a = 0, max_r = 0;
  for (const auto& s : j.joints.samples) {
    max_p = std::max(max_p, s.position_error);
    max_a = std::max(max_a, s.approach_error);
    max_r = std::max(max_r, s.roll_residual);
  }
  std::ostringstream out;
  out.precision(3);
  out << std::fixed << "ik: arm " << j.model->name << " (" << j.model->dof() << " joints, task "
      << (j.model->dof() >= 6 ? "full pose" : "position + approach") << "), " << j.joints.samples.size()
      << " samples, " << j.timed.duration() << " s; tool error max " << max_p * 1e3 << " mm, approach max "
      << max_a * 180 / M_PI << " deg, roll residual max " << max_r * 180 / M_PI << " deg";
  return {out.str()};
}

}  // namespace

const char* to_string(Status status) {
  switch (status) {
    case Status::kOk: return "ok";
    case Status::kInvalidInput: return "invalid input";
    case Status::kIoError: return "i/o error";
    case Status::kFailed: return "failed";
    case Status::kRefused: return "refused";
    case Status::kNotReady: return "not ready";
    case Status::kCancelled: return "cancelled";
    case Status::kStale: return "stale";
  }
  return "?";
}

// Everything the operation holds. `mutex` guards every member but `step_mutex` (one step
// at a time) and `cancel_requested`. Each derived level has an epoch, increased whenever
// it is discarded or replaced; a step remembers the epoch of the level it will publish and
// publishes only if it is unchanged (else its inputs changed meanwhile: kStale).
struct Operation::State {
  mutable std::mutex mutex;
  std::mutex step_mutex;
  std::atomic<bool> cancel_requested{false};

  // Inputs.
  std::shared_ptr<const Scan> scan;
  SurfaceOptions surface_options;
  std::vector<path::Indication> indications;
  PlanOptions plan_options;
  MotionOptions motion_options;
  ArmSetup arm;
  std::shared_ptr<const arm::ArmModel> arm_model;  // arm.model or the paper's arm

  // Derived.
  std::shared_ptr<const SurfaceModel> surface;
  // The orientation the surface's mesh was prepared for; nullopt for a surface the front
  // end built (never rebuilt here).
  std::optional<path::Orientation> mesh_prepared_for;
  std::shared_ptr<const Plan> plan;
  std::shared_ptr<const Timed> timed;
  std::shared_ptr<const Reach> reach;
  std::shared_ptr<const Joints> joints;
  std::shared_ptr<const Upload> upload;
  bool upload_from_solution = false;  // upload holds solve()'s motion (else a loaded file)
  std::uint64_t upload_joints_epoch = 0;

  std::uint64_t surface_epoch = 0, plan_epoch = 0, timed_epoch = 0, joints_epoch = 0, reach_epoch = 0;

  Progress progress;
  std::function<void(const Progress&)> listener;

  // Invalidation, each with `mutex` held: a level and everything derived from it.
  void drop_surface() {
    surface.reset();
    mesh_prepared_for.reset();
    ++surface_epoch;
    drop_plan();
  }
  void drop_plan() {
    plan.reset();
    ++plan_epoch;
    drop_reach();
    drop_timed();
  }
  void drop_reach() {
    reach.reset();
    ++reach_epoch;
  }
  void drop_timed() {
    timed.reset();
    ++timed_epoch;
    drop_joints();
  }
  void drop_joints() {
    joints.reset();
    ++joints_epoch;
    if (upload_from_solution) upload.reset();
  }
};

// One step: holds the step mutex, resets the cancel flag, and reports phases.
class Operation::StepScope {
 public:
  StepScope(Operation& op, const char* step) : state_(*op.state_), lock_(state_.step_mutex) {
    state_.cancel_requested = false;
    publish({step, "", 0.0, true});
  }
  ~StepScope() {
    Progress done;
    {
      std::lock_guard lock(state_.mutex);
      done = state_.progress;
    }
    done.running = false;
    publish(done);
  }
  StepScope(const StepScope&) = delete;
  StepScope& operator=(const StepScope&) = delete;

  /// Enters a phase; throws Cancelled when cancel() was called.
  void phase(const char* name, double fraction) {
    if (state_.cancel_requested) throw Cancelled{};
    Progress p;
    {
      std::lock_guard lock(state_.mutex);
      p = state_.progress;
    }
    p.phase = name;
    p.fraction = fraction;
    publish(p);
  }

 private:
  void publish(const Progress& p) {
    std::function<void(const Progress&)> listener;
    {
      std::lock_guard lock(state_.mutex);
      state_.progress = p;
      listener = state_.listener;
    }
    if (listener) listener(p);
  }

  State& state_;
  std::unique_lock<std::mutex> lock_;
};

Operation::Operation() : state_(std::make_unique<State>()) {
  state_->arm_model = std::make_shared<const arm::ArmModel>(arm::paper_arm());
}

Operation::~Operation() = default;

// ---- The scan ----

Result Operation::load_scan(const std::string& path, const io::LoadOptions& options) {
  return guarded([&]() -> Result {
    auto scan = std::make_shared<Scan>();
    scan->source = path;
    if (io::is_mesh_file(path)) {
      io::MeshLoad loaded = io::read_mesh(path, options);
      scan->mesh = std::move(loaded.mesh);
      scan->warnings = std::move(loaded.warnings);
    } else {
      io::CloudLoad loaded = io::read_cloud(path, options);
      scan->cloud = std::move(loaded.cloud);
      scan->warnings = std::move(loaded.warnings);
    }
    set_scan(std::move(*scan));
    return Result{};
  });
}

void Operation::set_scan(Scan scan) {
  auto shared = std::make_shared<const Scan>(std::move(scan));
  std::lock_guard lock(state_->mutex);
  state_->drop_surface();
  state_->scan = std::move(shared);
}

void Operation::set_surface(SurfaceModel surface) {
  auto shared = std::make_shared<const SurfaceModel>(std::move(surface));
  std::lock_guard lock(state_->mutex);
  state_->drop_surface();
  state_->scan.reset();
  state_->surface = std::move(shared);
}

void Operation::set_surface_options(const SurfaceOptions& options) {
  std::lock_guard lock(state_->mutex);
  state_->surface_options = options;
  if (state_->scan) state_->drop_surface();  // a surface the front end built stays
  else state_->drop_plan();
}

// ---- Indications ----

void Operation::add_indication(const path::Indication& indication) {
  std::lock_guard lock(state_->mutex);
  state_->indications.push_back(indication);
  state_->drop_plan();
}

bool Operation::undo_indication() {
  std::lock_guard lock(state_->mutex);
  if (state_->indications.empty()) return false;
  state_->indications.pop_back();
  state_->drop_plan();
  return true;
}

void Operation::clear_indications() {
  std::lock_guard lock(state_->mutex);
  state_->indications.clear();
  state_->drop_plan();
}

void Operation::set_indications(std::vector<path::Indication> indications) {
  std::lock_guard lock(state_->mutex);
  state_->indications = std::move(indications);
  state_->drop_plan();
}

// ---- The plan ----

void Operation::set_plan_options(const PlanOptions& options) {
  std::lock_guard lock(state_->mutex);
  state_->plan_options = options;
  state_->drop_plan();
}

Result Operation::plan() {
  StepScope step(*this, "plan");
  return guarded([&]() -> Result {
    std::shared_ptr<const Scan> scan;
    std::shared_ptr<const SurfaceModel> surface;
    std::optional<path::Orientation> prepared_for;
    SurfaceOptions surface_options;
    PlanOptions options;
    std::vector<path::Indication> indications;
    std::uint64_t surface_epoch = 0, plan_epoch = 0;
    {
      std::lock_guard lock(state_->mutex);
      plan_epoch = state_->plan_epoch;
      scan = state_->scan;
      surface = state_->surface;
      prepared_for = state_->mesh_prepared_for;
      surface_options = state_->surface_options;
      options = state_->plan_options;
      indications = state_->indications;
      surface_epoch = state_->surface_epoch;
    }
    if (!scan && !surface) return status_result(Status::kNotReady, "no scan: load a scan or give a surface first");
    if (indications.empty())
      return status_result(Status::kNotReady, "no targets: indicate at least one with the camera");

    // What the mode needs of the surface model, made from the scan where it is missing.
    SurfaceModel model = surface ? *surface : SurfaceModel{};
    bool completed = false;
    if (scan) {
      model.source = scan->source;
      const bool is_mesh = scan->mesh.has_value();
      const path::PlanMode mode = options.mode;
      // A mesh's flat verdict comes from a plane fitted to its vertices; a template on a
      // mesh needs none.
      const bool wants_plane = mode != path::PlanMode::kTransect && !(is_mesh && mode == path::PlanMode::kTemplate);
      if (wants_plane && !model.plane_fit) {
        step.phase("fitting the plane", 0.05);
        model.plane_fit = surface::fit_plane(is_mesh ? cloud_of(scan->mesh->vertices) : *scan->cloud,
                                             surface_options.plane_fit);
        completed = true;
      }
      const bool wants_mesh = is_mesh || mode == path::PlanMode::kTransect || mode == path::PlanMode::kTemplate ||
                              (mode == path::PlanMode::kAuto && !model.plane_fit->flat);
      if (wants_mesh && (!model.mesh || prepared_for != options.orientation)) {
        TriangleMesh raw;
        if (is_mesh) {
          raw = *scan->mesh;
        } else {
          step.phase("meshing the scan", 0.15);
          surface::MeshResult meshed = surface::build_mesh(*scan->cloud, surface_options.mesher, scan->source);
          model.meshing = meshed.stats;
          raw = std::move(meshed.mesh);
        }
        step.phase("preparing the surface (weld, BVH, normals)", 0.35);
        model.mesh = path::make_mesh_surface(std::move(raw), mesh_options(surface_options, options.orientation));
        model.warnings.clear();
        if (model.mesh->faces_dropped > 0)
          model.warnings.push_back(scan->source + ": " + std::to_string(model.mesh->faces_dropped) +
                                   " degenerate faces dropped");
        prepared_for = options.orientation;
        completed = true;
      }
    }
    if (completed) {
      // The completed model is published even if planning fails: it is the same surface,
      // with more of it prepared, and a console shows it.
      auto shared = std::make_shared<const SurfaceModel>(model);
      std::lock_guard lock(state_->mutex);
      if (state_->surface_epoch != surface_epoch) return status_result(Status::kStale, "the scan changed while planning");
      state_->surface = shared;
      state_->mesh_prepared_for = prepared_for;
    }
    step.phase("planning the path", 0.9);

    path::PlanRequest request;
    request.mode = options.mode;
    request.indications = std::move(indications);
    request.plane_fit = model.plane_fit;
    request.mesh = model.mesh;
    request.flat_rms = surface_options.plane_fit.flat_rms;
    request.flat_inlier_fraction = surface_options.plane_fit.flat_inlier_fraction;
    request.step = options.step;
    request.orientation = options.orientation;
    request.standoff = options.standoff;
    request.bridge_gaps = options.bridge_gaps;
    request.template_curve = options.template_curve;
    request.template_length = options.template_length;
    request.skip_off_surface = options.skip_off_surface;
    path::PlanResult result = path::plan(request);

    auto plan = std::make_shared<Plan>();
    if (scan) plan->warnings = scan->warnings;
    plan->warnings.insert(plan->warnings.end(), model.warnings.begin(), model.warnings.end());
    plan->warnings.insert(plan->warnings.end(), result.warnings.begin(), result.warnings.end());
    plan->document = plan_document(request, result, model.source, plan->warnings);
    Result out;
    out.warnings = plan->warnings;
    out.details.push_back("mode: " + path::to_string(result.mode) + " (" + result.reason + ")");
    out.details.push_back(quality_summary(result));
    if (result.quality.has_accuracy) out.details.push_back(accuracy_summary(request, result));
    plan->request = std::move(request);
    plan->result = std::move(result);

    std::lock_guard lock(state_->mutex);
    if (state_->plan_epoch != plan_epoch) return status_result(Status::kStale, "an input changed while planning");
    state_->drop_plan();
    state_->plan = std::move(plan);
    return out;
  });
}

Result Operation::load_trajectory(const std::string& path) {
  return guarded([&]() -> Result {
    auto plan = std::make_shared<Plan>();
    plan->source = path;
    plan->document = path::read_trajectory_json(path);
    if (plan->document.trajectory.points.empty())
      throw InputError(path + ": points: the trajectory has no points");
    plan->warnings = plan->document.warnings;
    std::lock_guard lock(state_->mutex);
    state_->drop_plan();
    state_->plan = std::move(plan);
    return Result{};
  });
}

// ---- Smoothing and timing ----

void Operation::set_motion_options(const MotionOptions& options) {
  std::lock_guard lock(state_->mutex);
  state_->motion_options = options;
  state_->drop_timed();
}

Result Operation::smooth() {
  StepScope step(*this, "smooth");
  return guarded([&]() -> Result { return smooth_step(step); });
}

Result Operation::load_timed(const std::string& path) {
  return guarded([&]() -> Result {
    auto timed = std::make_shared<Timed>();
    timed->source = path;
    timed->timed = motion::read_timed_json(path);
    std::lock_guard lock(state_->mutex);
    state_->drop_timed();
    state_->timed = std::move(timed);
    return Result{};
  });
}

// ---- The arm ----

void Operation::set_arm(ArmSetup setup) {
  auto model = setup.model ? setup.model : std::make_shared<const arm::ArmModel>(arm::paper_arm());
  std::lock_guard lock(state_->mutex);
  state_->arm = std::move(setup);
  state_->arm_model = std::move(model);
  state_->drop_reach();
  state_->drop_joints();
}

Result Operation::reach() {
  StepScope step(*this, "reach");
  return guarded([&]() -> Result {
    std::shared_ptr<const Plan> plan;
    auto reach = std::make_shared<Reach>();
    std::uint64_t epoch = 0;
    {
      std::lock_guard lock(state_->mutex);
      plan = state_->plan;
      reach->model = state_->arm_model;
      reach->X_VB = state_->arm.X_VB;
      epoch = state_->reach_epoch;
    }
    if (!plan) return status_result(Status::kNotReady, "no plan: plan a path first");
    step.phase("solving every planned point", 0.0);
    reach->report = arm::check_reach(*reach->model, reach->X_VB, plan->document.trajectory);
    const arm::ReachReport& report = reach->report;
    std::ostringstream summary;
    summary.precision(1);
    summary << std::fixed << "reach: " << report.reachable << " of " << report.points.size()
            << " planned points reachable by " << reach->model->name;
    if (report.reachable < report.points.size()) {
      summary << "; first unreachable: point " << report.first_unreachable << ", largest miss "
              << report.max_miss * 1e3 << " mm";
    }
    Result out;
    out.details.push_back(summary.str());
    std::lock_guard lock(state_->mutex);
    if (state_->reach_epoch != epoch) return status_result(Status::kStale, "an input changed while checking reach");
    state_->reach = std::move(reach);
    return out;
  });
}

Result Operation::solve() {
  StepScope step(*this, "solve");
  return guarded([&]() -> Result { return solve_step(step); });
}

Result Operation::smooth_and_solve() {
  StepScope step(*this, "smooth and solve");
  return guarded([&]() -> Result {
    Result smoothed = smooth_step(step);
    if (!smoothed.ok()) return smoothed;
    Result solved = solve_step(step);
    solved.details.insert(solved.details.begin(), smoothed.details.begin(), smoothed.details.end());
    return solved;
  });
}

// ---- The controller ----

Result Operation::load_document(std::vector<std::uint8_t> bytes, const std::string& name) {
  return guarded([&]() -> Result {
    auto upload = std::make_shared<Upload>();
    upload->summary = link::inspect_document(bytes, name);
    upload->name = name;
    upload->bytes = std::move(bytes);
    std::lock_guard lock(state_->mutex);
    state_->upload = std::move(upload);
    state_->upload_from_solution = false;
    return Result{};
  });
}

Result Operation::upload(link::ControllerClient& client, const link::SendOptions& options) {
  StepScope step(*this, "upload");
  return guarded([&]() -> Result {
    std::shared_ptr<const Upload> current;
    std::shared_ptr<const Joints> joints;
    bool from_solution = false;
    std::uint64_t joints_epoch = 0;
    {
      std::lock_guard lock(state_->mutex);
      current = state_->upload;
      from_solution = !current || state_->upload_from_solution;
      joints = state_->joints;
      joints_epoch = state_->joints_epoch;
    }
    auto upload = std::make_shared<Upload>();
    if (from_solution) {
      if (!joints) return status_result(Status::kNotReady, "no joint motion: solve the arm's motion first");
      if (!joints->valid())
        return status_result(Status::kNotReady, "the joint motion is NOT valid: " + joints->issue->message());
      const std::string text = joints_json(*joints);
      upload->name = "joints";
      upload->bytes.assign(text.begin(), text.end());
      upload->summary = link::inspect_document(upload->bytes, upload->name);
    } else {
      *upload = *current;
    }
    step.phase("uploading", 0.0);
    upload->report = client.upload(upload->bytes, options);
    upload->accepted = true;
    std::ostringstream line;
    line << upload->name << " (" << upload->summary.format << ", " << upload->summary.samples << " samples, "
         << upload->bytes.size() << " bytes, crc32 0x" << std::hex << upload->report.document_crc << std::dec
         << ") accepted by " << client.controller().to_string() << " in " << upload->report.chunks << " chunks, "
         << upload->report.retransmissions << " retransmitted";
    Result out;
    out.details.push_back(line.str());
    std::lock_guard lock(state_->mutex);
    if (from_solution && state_->joints_epoch != joints_epoch)
      return status_result(Status::kStale, "the joint motion changed while uploading: upload again");
    state_->upload = std::move(upload);
    state_->upload_from_solution = from_solution;
    state_->upload_joints_epoch = joints_epoch;
    return out;
  });
}

Result Operation::execute(link::ControllerClient& client, const link::ExecuteOptions& options,
                          const std::function<void(const link::StatusPayload&)>& on_status) {
  StepScope step(*this, "execute");
  return guarded([&]() -> Result {
    std::shared_ptr<const Upload> upload;
    {
      std::lock_guard lock(state_->mutex);
      upload = state_->upload;
      if (!upload || !upload->accepted)
        return status_result(Status::kNotReady, "nothing accepted by the controller: upload first");
      if (state_->upload_from_solution && state_->upload_joints_epoch != state_->joints_epoch)
        return status_result(Status::kNotReady, "the uploaded motion is stale: upload again");
    }
    auto record = [&](const link::StatusPayload& s) {
      {
        std::lock_guard lock(state_->mutex);
        auto updated = std::make_shared<Upload>(*state_->upload);
        updated->status = s;
        state_->upload = std::move(updated);
        state_->progress.phase = link::to_string(s.state);
        state_->progress.fraction = s.progress;
      }
      if (on_status) on_status(s);
    };
    const link::ExecutionReport done = client.execute(upload->report.document_crc, options, record);
    std::ostringstream end;
    end << "executed by " << client.controller().to_string() << " in " << done.elapsed_s << " s ("
        << done.heartbeats << " heartbeats); state " << link::to_string(done.final_status.state);
    Result out;
    out.details.push_back(end.str());
    return out;
  });
}

Result Operation::stop(link::ControllerClient& client, const link::SendOptions& options) {
  return guarded([&]() -> Result {
    const link::StatusPayload s = client.command(link::MessageType::kStop, options);
    Result out;
    out.details.push_back("stop: controller " + client.controller().to_string() + " in state " +
                          link::to_string(s.state));
    std::lock_guard lock(state_->mutex);
    if (state_->upload) {
      auto updated = std::make_shared<Upload>(*state_->upload);
      updated->status = s;
      state_->upload = std::move(updated);
    }
    return out;
  });
}

// ---- Steps shared by the public ones ----

Result Operation::smooth_step(StepScope& step) {
  std::shared_ptr<const Plan> plan;
  MotionOptions options;
  std::uint64_t epoch = 0;
  {
    std::lock_guard lock(state_->mutex);
    plan = state_->plan;
    options = state_->motion_options;
    epoch = state_->timed_epoch;
  }
  if (!plan) return status_result(Status::kNotReady, "no plan: plan a path first");
  step.phase("smoothing the path", 0.0);
  auto timed = std::make_shared<Timed>();
  try {
    timed->smoothed = motion::smooth_path(plan->document.trajectory, options.smooth);
  } catch (const InputError& e) {
    if (plan->source.empty()) throw;
    throw InputError(plan->source + ": " + e.what());
  }
  step.phase("timing the path", 0.3);
  timed->timed = motion::time_path(*timed->smoothed, options.timing);
  const motion::TimedTrajectory& t = timed->timed;
  std::ostringstream summary;
  summary.precision(3);
  summary << std::fixed << "smooth: " << plan->document.trajectory.points.size() << " points ("
          << timed->smoothed->duplicates_removed << " duplicates merged), length " << t.length
          << " m, deviation max " << t.max_deviation * 1e3 << " mm (tolerance " << options.smooth.tolerance * 1e3
          << " mm), approach smoothed by max " << t.max_approach_deviation * 180.0 / M_PI << " deg";
  std::ostringstream timing;
  timing.precision(3);
  timing << std::fixed << "timing: " << t.samples.size() << " samples at " << options.timing.rate
         << " Hz, duration " << t.duration() << " s, speed " << options.timing.speed << " m/s, accel "
         << options.timing.accel << " m/s^2";
  Result out;
  out.details = {summary.str(), timing.str()};
  std::lock_guard lock(state_->mutex);
  if (state_->timed_epoch != epoch) return status_result(Status::kStale, "an input changed while smoothing");
  state_->drop_timed();
  state_->timed = std::move(timed);
  return out;
}

Result Operation::solve_step(StepScope& step) {
  std::shared_ptr<const Timed> timed;
  ArmSetup setup;
  auto joints = std::make_shared<Joints>();
  std::uint64_t epoch = 0;
  {
    std::lock_guard lock(state_->mutex);
    timed = state_->timed;
    setup = state_->arm;
    joints->model = state_->arm_model;
    epoch = state_->joints_epoch;
  }
  if (!timed) return status_result(Status::kNotReady, "no timed path: smooth the plan first");
  joints->X_VB = setup.X_VB;
  std::vector<std::string> slow_lines;
  double joint_margin = arm::TimeOptimalOptions{}.joint_margin;
  if (setup.slow_down) {
    // Time-optimal along the smoothed path: at the timed path's speed, acceleration and
    // rate wherever the joints allow, slower only where they do not.
    std::optional<motion::SmoothPath> rebuilt;
    if (!timed->smoothed) {
      step.phase("rebuilding the path from its samples", 0.2);
      rebuilt = rebuilt_path(timed->timed, timed->source);
    }
    step.phase("timing to the joint limits", 0.3);
    arm::TimeOptimalOptions options;
    options.speed = timed->timed.timing.speed;
    options.accel = timed->timed.timing.accel;
    options.rate = timed->timed.timing.rate;
    options.solve = setup.solve;
    // The joint limits hold at the stations; between them, in the 100 Hz samples, they
    // may be exceeded by a little more than the margin leaves (seen on a path rebuilt from
    // a file). Then the limits are lowered by the excess and the path timed again; a
    // larger excess, or stations IK cannot solve, are left to validation.
    arm::TimeOptimalResult optimal;
    for (int round = 1;; ++round) {
      optimal = arm::time_optimal(rebuilt ? *rebuilt : *timed->smoothed, *joints->model, setup.X_VB, options);
      const std::optional<arm::ValidationIssue> issue =
          arm::find_violation(*joints->model, optimal.joints, setup.validation);
      const bool over = issue && (issue->kind == arm::ValidationIssue::Kind::kVelocity ||
                                  issue->kind == arm::ValidationIssue::Kind::kAcceleration);
      if (!over || round == kTimingRounds || optimal.report.unreachable_stations > 0) break;
      const double ratio = arm::limit_ratio(*joints->model, optimal.joints);
      if (ratio > kSamplingExcess) break;  // not the samples between stations: validation says what
      options.joint_margin = 1.0 - (1.0 - options.joint_margin) * 0.99 / std::max(1.0, ratio * ratio);
    }
    joint_margin = options.joint_margin;
    joints->timed = std::move(optimal.timed);
    if (rebuilt) {
      // Against the planned path: the file's smoothing plus the rebuilt spline's (bounds add).
      joints->timed.tolerance = timed->timed.tolerance;
      joints->timed.max_deviation = timed->timed.max_deviation + rebuilt->max_deviation;
      joints->timed.max_approach_deviation = timed->timed.max_approach_deviation + rebuilt->max_approach_deviation;
    }
    joints->joints = std::move(optimal.joints);
    joints->time_optimal = std::move(optimal.report);
    const double requested = timed->timed.duration();
    const double actual = joints->timed.duration();
    joints->slow_down_factor = actual > requested ? requested / actual : 1.0;
    slow_lines = slow_down_summary(*joints, requested, rebuilt, timed->source, joint_margin);
  } else {
    step.phase("solving the joints", 0.5);
    joints->timed = timed->timed;
    joints->joints = arm::solve_joint_trajectory(*joints->model, setup.X_VB, timed->timed, setup.solve);
  }
  step.phase("validating", 0.95);
  joints->issue = arm::find_violation(*joints->model, joints->joints, setup.validation);
  Result out;
  if (joints->issue) {
    out = status_result(Status::kFailed, joints->issue->message());
  } else {
    out.details = ik_summary(*joints);
    out.details.insert(out.details.end(), slow_lines.begin(), slow_lines.end());
    out.details.push_back("valid: every sample reachable, joints within position, velocity and acceleration limits");
  }
  std::lock_guard lock(state_->mutex);
  if (state_->joints_epoch != epoch) return status_result(Status::kStale, "an input changed while solving");
  state_->drop_joints();
  state_->joints = std::move(joints);
  return out;
}

// ---- Progress ----

Progress Operation::progress() const {
  std::lock_guard lock(state_->mutex);
  return state_->progress;
}

void Operation::set_progress_listener(std::function<void(const Progress&)> listener) {
  std::lock_guard lock(state_->mutex);
  state_->listener = std::move(listener);
}

void Operation::cancel() { state_->cancel_requested = true; }

// ---- Reads ----

#define AIMPATH_OPERATION_READ(type, name, member) \
  type Operation::name() const {                   \
    std::lock_guard lock(state_->mutex);           \
    return state_->member;                         \
  }
AIMPATH_OPERATION_READ(std::shared_ptr<const Scan>, scan, scan)
AIMPATH_OPERATION_READ(SurfaceOptions, surface_options, surface_options)
AIMPATH_OPERATION_READ(std::shared_ptr<const SurfaceModel>, surface, surface)
AIMPATH_OPERATION_READ(std::vector<path::Indication>, indications, indications)
AIMPATH_OPERATION_READ(PlanOptions, plan_options, plan_options)
AIMPATH_OPERATION_READ(std::shared_ptr<const Plan>, plan_result, plan)
AIMPATH_OPERATION_READ(MotionOptions, motion_options, motion_options)
AIMPATH_OPERATION_READ(std::shared_ptr<const Timed>, timed, timed)
AIMPATH_OPERATION_READ(ArmSetup, arm_setup, arm)
AIMPATH_OPERATION_READ(std::shared_ptr<const arm::ArmModel>, arm_model, arm_model)
AIMPATH_OPERATION_READ(std::shared_ptr<const Reach>, reach_result, reach)
AIMPATH_OPERATION_READ(std::shared_ptr<const Joints>, joints, joints)
AIMPATH_OPERATION_READ(std::shared_ptr<const Upload>, upload_state, upload)
#undef AIMPATH_OPERATION_READ

}  // namespace aimpath::operation
