// What `aimpath plan` and `aimpath demo` both do with a planner result: the TRAJ.json
// document, the SVG picture and the one-line quality summary.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "aimpath/path/planner.hpp"
#include "aimpath/path/trajectory_io.hpp"

namespace aimpath::cli {

/// The TRAJ.json content for a plan: the trajectory, the surface it was planned on
/// (surface_file names the mesh file, "" for one built in memory), standoff, orientation,
/// quality and the warnings to record.
path::TrajectoryDocument plan_document(const path::PlanRequest& request,
                                       const path::PlanResult& result,
                                       const std::string& surface_file,
                                       std::vector<std::string> warnings);

/// TRAJ.json text for the plan (plan_document), with quality.accuracy — the scan's noise
/// and the expected position and approach uncertainty — when the planner estimated it
/// (orientation surface on a mesh).
std::string plan_json(const path::PlanRequest& request, const path::PlanResult& result,
                      const std::string& surface_file, std::vector<std::string> warnings);

/// "accuracy: scan noise … mm, …; expect position … mm RMS …, approach … deg RMS …".
/// @pre result.quality.has_accuracy (then request.mesh is set).
std::string accuracy_summary(const path::PlanRequest& request, const path::PlanResult& result);

/// The picture of the plan (top view and section profile) over the surface it used.
std::string plan_svg(const path::PlanRequest& request, const path::PlanResult& result,
                     const std::string& title);

/// "quality: N points, distance to the mesh max … mm mean … mm, angle to the normal …".
std::string quality_summary(const path::PlanResult& result);

}  // namespace aimpath::cli
