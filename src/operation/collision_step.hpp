// The solve step's collision part (operation_collision.cpp): transits to and from the path
// and the check of the whole motion. Internal: not installed.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "aimpath/operation/operation.hpp"

namespace aimpath::operation::detail {

/// With setup.collision set: plans the transits asked for (when the path's own samples are
/// valid and clear), prepends and appends them to joints.joints, fills joints.phases,
/// joints.collision and the transits, and returns the report lines ("transit: ...",
/// "clearance: ..."). The collision issue, if any, is returned for the caller to publish
/// after the limits' validation. Throws ProcessingError when a transit cannot be planned.
/// checker: of joints.model at joints.X_VB against obstacles_with_surface(*setup.collision,
/// surface), built once by the caller.
std::vector<std::string> add_transits_and_check(Joints& joints, const ArmSetup& setup,
                                                const collision::Checker& checker,
                                                std::optional<arm::ValidationIssue>& collision_issue);

/// The obstacles of setup.collision (set) with the operation's surface model's mesh when
/// they name no surface of their own.
collision::Obstacles obstacles_with_surface(const collision::Obstacles& obstacles,
                                            const std::shared_ptr<const SurfaceModel>& surface);

/// What a check kept clear of: "the hull", "the surface", "the hull and the surface"
/// (at least one of hull and surface).
std::string obstacles_text(bool hull, bool surface);

}  // namespace aimpath::operation::detail
