// Trajectory files: TRAJ.json (the planner's product, read back by later stages) and a
// CSV of the same points for MATLAB/Simulink. Numbers are written in the shortest form
// that reads back to the same double (round trip to the last bit).
//
// TRAJ.json:
//   {"format": "aimpath.trajectory/1", "frame": "vehicle", "mode": "template",
//    "surface": {"kind": "plane", "normal": [a, b, c], "d": d}
//             | {"kind": "mesh", "file": "scan.ply", "vertices": N, "faces": M},
//    "standoff": s, "orientation": "face" | "smooth",
//    "targets": [[x, y, z], …],
//    "points": [{"p": […], "a": […], "n": […], "o": […], "s": s, "segment": i,
//                "triangle": k | null, "bridge": false}, …],
//    "quality": {"max_distance_m", "mean_distance_m", "max_angle_deg", "mean_angle_deg",
//                "distance_m": […], "angle_rad": […]},
//    "warnings": ["…", …]}
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/path/quality.hpp"
#include "aimpath/path/surface_model.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::path {

/// What a trajectory was planned on, as TRAJ.json records it.
struct SurfaceRecord {
  enum class Kind { kPlane, kMesh };
  Kind kind = Kind::kPlane;
  Plane plane;               // kPlane: Eq. (1)
  std::string file;          // kMesh: the file it was read from ("" when built in memory)
  std::size_t vertices = 0;  // kMesh
  std::size_t faces = 0;     // kMesh
};

/// The content of one TRAJ.json.
struct TrajectoryDocument {
  Trajectory trajectory;
  SurfaceRecord surface;
  double standoff = 0.0;                   // metres the tool is held off the surface
  Orientation orientation = Orientation::kFace;
  std::optional<QualityReport> quality;
  std::vector<std::string> warnings;
};

/// "face" / "smooth" / "surface" and back (nullopt for any other text).
std::string to_string(Orientation orientation);
std::optional<Orientation> orientation_from_string(std::string_view text);

/// TRAJ.json text. Throws ProcessingError naming the point when a value is not finite
/// (the file would not read back, and no controller should get it).
std::string trajectory_to_json(const TrajectoryDocument& document);

/// Writes TRAJ.json with write_file_atomic. Throws as trajectory_to_json, IoError.
void write_trajectory_json(const std::filesystem::path& path, const TrajectoryDocument& document);

/// Parses TRAJ.json text; name stands for the file in messages. Throws InputError naming
/// the file and the JSON path ("traj.json: points[3].a: expected 3 numbers"), also for a
/// wrong format tag or frame, a non-unit a, or s decreasing.
TrajectoryDocument parse_trajectory_json(std::string_view text, std::string_view name);

/// Reads TRAJ.json. Throws IoError when the file cannot be read, else as above.
TrajectoryDocument read_trajectory_json(const std::filesystem::path& path);

/// The CSV columns, in order: px,py,pz,ax,ay,az,nx,ny,nz,ox,oy,oz,s,segment,triangle,bridge
/// (triangle −1 when the point lies on no triangle; bridge 0 or 1).
std::string_view trajectory_csv_header();

/// One header line, then one row per point. Throws ProcessingError as trajectory_to_json.
std::string trajectory_to_csv(const Trajectory& trajectory);

/// Writes the CSV with write_file_atomic. Throws as trajectory_to_csv, IoError.
void write_trajectory_csv(const std::filesystem::path& path, const Trajectory& trajectory);

}  // namespace aimpath::path
