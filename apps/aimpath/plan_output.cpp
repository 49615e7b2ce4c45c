#include "plan_output.hpp"

#include <sstream>

#include "aimpath/core/atomic_file.hpp"
#include "aimpath/path/trajectory_svg.hpp"

namespace aimpath::cli {

path::TrajectoryDocument plan_document(const path::PlanRequest& request,
                                       const path::PlanResult& result,
                                       const std::string& surface_file,
                                       std::vector<std::string> warnings) {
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

std::string plan_svg(const path::PlanRequest& request, const path::PlanResult& result,
                     const std::string& title) {
  path::SvgOptions svg;
  svg.title = title;
  return result.on_mesh ? path::trajectory_svg(result.trajectory, *request.mesh, svg)
                        : path::trajectory_svg(result.trajectory, request.plane_fit->plane, svg);
}

std::string quality_summary(const path::PlanResult& result) {
  std::ostringstream out;
  out.precision(3);
  out << std::fixed;
  out << "quality: " << result.trajectory.points.size() << " points, distance to the "
      << (result.on_mesh ? "mesh" : "plane") << " max " << result.quality.max_distance * 1e3
      << " mm mean " << result.quality.mean_distance * 1e3 << " mm, angle to the normal max "
      << result.quality.max_angle_deg << " deg mean " << result.quality.mean_angle_deg << " deg";
  return out.str();
}

void write_all(const std::vector<std::pair<std::string, std::string>>& outputs) {
  std::vector<AtomicOutput> files;
  for (const auto& [file, text] : outputs)
    if (!file.empty()) files.push_back({file, [&text = text](std::ostream& out) { out << text; }});
  write_files_atomic(files);
}

}  // namespace aimpath::cli
