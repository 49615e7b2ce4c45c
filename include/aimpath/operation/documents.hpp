// The files an operation's results are written as, and the report lines that describe
// them: TRAJ.json with its accuracy block, pictures, TIMED.json, JOINTS.json, the reach
// report. Text only: the front end decides where it goes (write_files_atomic).
#pragma once

#include <string>

#include "aimpath/operation/operation.hpp"

namespace aimpath::operation {

/// TRAJ.json of the plan (path::trajectory_to_json), with quality.accuracy (the scan's
/// noise, the normal radius and the expected position and approach errors) when it was
/// planned here on a mesh with the accuracy model. Throws ProcessingError as
/// trajectory_to_json does for a value that is not finite.
std::string trajectory_json(const Plan& plan);

/// The plan's points as CSV (path::trajectory_to_csv).
std::string trajectory_csv(const Plan& plan);

/// A picture of the plan (top view and section profile, path::trajectory_svg) on the
/// surface it was planned on, or of the path alone when it was read from TRAJ.json; with
/// `reach` (for this plan's points) the path is coloured by which points the arm reaches.
/// Throws InputError if reach has another point count than the plan.
std::string trajectory_svg(const Plan& plan, const std::string& title, const Reach* reach = nullptr);

/// "quality: N points, distance to the scan (or plane) max ... mm mean ... mm, angle to the
/// normal max ... deg mean ... deg" over the points on the surface, and with bridges
/// "; B bridge points (not in those figures) up to ... mm off the scan".
std::string quality_summary(const path::PlanResult& result);

/// "accuracy: scan noise ... mm, ...; expect position ... mm RMS (max ...), approach ...
/// deg RMS (max ...)". @pre result.quality.has_accuracy and request.mesh.
std::string accuracy_summary(const path::PlanRequest& request, const path::PlanResult& result);

/// "surface: no measurable noise (flatness F of the edge lengths): used as measured, the
/// approach from its faces, edges kept sharp". @pre surface.noise_free.
std::string noise_free_summary(const path::MeshSurface& surface);

/// TIMED.json of the timed path (motion::timed_to_json) and its CSV.
std::string timed_json(const motion::TimedTrajectory& timed);
std::string timed_csv(const motion::TimedTrajectory& timed);

/// JOINTS.json of the joint motion (arm::joints_to_json: arm, mount, speed, slow-down)
/// and its CSV.
std::string joints_json(const Joints& joints);
std::string joints_csv(const Joints& joints);

/// The reach report (aimpath.reach/1) for the operation's arm and mount, and its CSV; with
/// reach.place its "place" object (the move and the reach from the moved vehicle).
std::string reach_json(const Reach& reach);
std::string reach_csv(const Reach& reach);

/// TRAJ.json of the plan as seen from the vehicle moved by X_VVm (arm::moved_trajectory):
/// points and targets mapped, a plane record mapped (Eq. 1 kept: d >= 0), and a warning
/// saying the move and, for a mesh record, that the mesh file is in the frame before the
/// move. Throws as trajectory_json.
std::string moved_trajectory_json(const Plan& plan, const Iso3& X_VVm);

}  // namespace aimpath::operation
