// Options shared by `aimpath ik` and `aimpath reach`: the arm (URDF, default the paper's
// built-in arm), its tool link, the mount pose on the vehicle and the current joints; what
// the arm keeps clear of (--hull, --surface, --clearance). Header-only: parsing and reading
// the meshes named, no geometry.
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/collision/checker.hpp"
#include "aimpath/core/text_numbers.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {

struct ArmArgs {
  std::string urdf_path;  // "" = the paper's arm
  std::string tool_link;
  std::string mount = arm::kDefaultMountText;
};

inline void add_arm_options(CLI::App* app, ArmArgs& args) {
  app->add_option("--arm", args.urdf_path,
                  "Arm model, URDF (default: the paper's 5-DOF arm, built in; installed as "
                  "share/aimpath/arms/paper_5dof.urdf)");
  app->add_option("--tool-link", args.tool_link, "The URDF link that is the tool (default: the only leaf link)");
  app->add_option("--mount", args.mount,
                  "Arm base pose in the vehicle frame: \"x y z roll pitch yaw\" (m, deg; URDF rpy)")
      ->capture_default_str();
}

/// Numbers separated by blanks and/or commas (parse_number_list); UsageError naming option
/// otherwise.
inline std::vector<double> parse_numbers(const std::string& text, const std::string& option) {
  try {
    return parse_number_list(text, option);
  } catch (const InputError& e) {
    throw UsageError(e.what());
  }
}

/// X_VB from --mount's "x y z roll pitch yaw" (parse_xyz_rpy_deg); UsageError otherwise.
inline Iso3 parse_mount(const std::string& text) {
  try {
    return parse_xyz_rpy_deg(text, "--mount");
  } catch (const InputError& e) {
    throw UsageError(e.what());
  }
}

inline arm::ArmModel load_arm(const ArmArgs& args) {
  arm::UrdfOptions options;
  options.tool_link = args.tool_link;
  if (args.urdf_path.empty()) {
    if (args.tool_link.empty()) return arm::paper_arm();
    return arm::parse_urdf(arm::paper_arm_urdf(), "paper_5dof.urdf", options);
  }
  return arm::load_urdf(args.urdf_path, options);
}

struct CollisionArgs {
  std::string surface_path;
  std::string hull = "box";
  double clearance = collision::Obstacles{}.clearance;
};

/// --surface, --hull, --clearance; `what` says what keeps the clearance ("every sample",
/// "the arm at every point").
inline void add_collision_options(CLI::App* app, CollisionArgs& args, const std::string& what) {
  app->add_option("--surface", args.surface_path,
                  "The scanned surface as a mesh (PLY/OBJ/STL, vehicle frame): " + what +
                      " keeps --clearance from it (the tool link's shapes may touch it on the path)");
  app->add_option("--hull", args.hull,
                  "The vehicle's hull " + what + " keeps --clearance from: box (Table 1's 1.2 x 0.9 x 1.5 m, "
                  "centred on the vehicle origin), a mesh file (vehicle frame), or none: no hull check, and "
                  "without --surface no collision check at all (unsafe: nothing keeps the links off the vehicle)")
      ->capture_default_str();
  app->add_option("--clearance", args.clearance, "Smallest distance of any link to the surface and the hull (m)")
      ->capture_default_str()
      ->check(non_negative_finite());
}

/// The obstacles the options name; nullopt for --hull none without --surface (nothing
/// checked). Throws as io::read_mesh for a mesh that cannot be read.
inline std::optional<collision::Obstacles> obstacles(const CollisionArgs& args) {
  if (args.hull == "none" && args.surface_path.empty()) return std::nullopt;
  collision::Obstacles o;
  o.clearance = args.clearance;
  if (args.hull == "box") {
    o.hull_box = collision::paper_hull();
  } else if (args.hull != "none") {
    o.hull_mesh = std::make_shared<const TriangleMesh>(io::read_mesh(args.hull).mesh);
  }
  if (!args.surface_path.empty())
    o.surface = std::make_shared<const TriangleMesh>(io::read_mesh(args.surface_path).mesh);
  return o;
}

}  // namespace aimpath::cli
