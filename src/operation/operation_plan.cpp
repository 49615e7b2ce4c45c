// Operation::plan and load_trajectory: the surface model completed as the mode needs it,
// then targets and tool path (path::plan).
#include "aimpath/operation/operation.hpp"

#include <sstream>
#include <utility>

#include "state.hpp"

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/operation/documents.hpp"
#include "aimpath/path/targets.hpp"

namespace aimpath::operation {

using detail::Cancelled;
using detail::guarded;
using detail::status_result;

namespace {

PointCloud cloud_of(const std::vector<Vec3>& points) {
  PointCloud cloud;
  cloud.points = points;
  cloud.width = points.size();
  return cloud;
}

// The box of the scan's finite points (vertices of a mesh) in V.
Eigen::AlignedBox3d scan_bounds(const Scan& scan) {
  Eigen::AlignedBox3d box;
  const std::vector<Vec3>& points = scan.mesh ? scan.mesh->vertices : scan.cloud->points;
  for (const Vec3& p : points)
    if (p.allFinite()) box.extend(p);
  return box;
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

// Whether the mode plans a transect on the mesh (so that the model is needed only near
// the targets' line, path::transect_region).
bool transect_model(path::PlanMode mode, const SurfaceModel& model) {
  return mode == path::PlanMode::kTransect ||
         (mode == path::PlanMode::kAuto && !(model.plane_fit && model.plane_fit->flat));
}

// Whether every point of the trajectory lies on a face of the region the model was made
// for (path::modelled; always without a region).
bool on_model(const path::MeshSurface& surface, const path::Trajectory& trajectory) {
  if (!surface.model_region) return true;
  for (const path::TrajectoryPoint& point : trajectory.points) {
    if (point.triangle && !path::modelled(surface, *point.triangle)) return false;
  }
  return true;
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

}  // namespace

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
        // the mesher's result as it is (its topology and vertex separation spare the
        // surface's weld and topology), a mesh file's copied
        surface::MeshResult raw;
        if (is_mesh) {
          raw.mesh = *scan->mesh;
        } else {
          step.phase("meshing the scan", 0.15);
          surface::MeshOptions mesher = surface_options.mesher;
          mesher.compute_topology = true;
          mesher.compute_vertex_normals = false;  // the surface makes its own
          raw = surface::build_mesh(*scan->cloud, mesher, scan->source);
          model.meshing = raw.stats;
        }
        step.phase("preparing the surface (weld, BVH, normals)", 0.35);
        path::MeshSurfaceOptions prepare = mesh_options(surface_options, options.orientation);
        const bool rays_on_mesh = mode == path::PlanMode::kTransect || mode == path::PlanMode::kTemplate ||
                                  (mode == path::PlanMode::kAuto && !(model.plane_fit && model.plane_fit->flat));
        if (rays_on_mesh) {
          // The targets against the mesh as measured first: a ray that misses is said at
          // once, before the normals and the smoothing.
          const std::string what = "the mesh " + std::string(is_mesh ? "of " : "meshed from ") + scan->source +
                                   " as measured (" + std::to_string(raw.mesh.faces.size()) + " faces)";
          prepare.check_measured = [&indications, what](const raycast::Bvh& measured) {
            path::require_targets_hit(measured, indications, what);
          };
        }
        if (transect_model(mode, model)) {
          // A transect touches the surface only near the line through its targets: the
          // normals and the smoothing are made there (the same model there as made
          // everywhere); a path that strays out of it is planned again below on a model
          // made everywhere.
          prepare.model_region = [&indications](const raycast::Bvh& measured) {
            return path::transect_region(measured, indications);
          };
        }
        model.mesh = path::make_mesh_surface(std::move(raw), prepare);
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
    if (scan) request.scan_bounds_V = scan_bounds(*scan);
    path::PlanResult result = path::plan(request);
    if (result.on_mesh && !on_model(*request.mesh, result.trajectory)) {
      // The path left the region the model was made for (a cached model made for other
      // targets, or a section that wandered): the model made everywhere, and again.
      step.phase("preparing the surface everywhere", 0.7);
      const path::MeshSurface& local = *request.mesh;
      TriangleMesh measured;
      measured.vertices = local.measured_vertices.empty() ? local.mesh.vertices : local.measured_vertices;
      measured.faces = local.mesh.faces;
      model.mesh = path::make_mesh_surface(std::move(measured), mesh_options(surface_options, options.orientation));
      request.mesh = model.mesh;
      if (scan) {
        auto shared = std::make_shared<const SurfaceModel>(model);
        std::lock_guard lock(state_->mutex);
        if (state_->surface_epoch != surface_epoch) return status_result(Status::kStale, "the scan changed while planning");
        state_->surface = shared;
      }
      step.phase("planning the path", 0.9);
      result = path::plan(request);
    }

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
    if (result.on_mesh && request.mesh->noise_free && request.orientation == path::Orientation::kSurface)
      out.details.push_back(noise_free_summary(*request.mesh));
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

}  // namespace aimpath::operation
