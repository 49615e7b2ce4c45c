// The rigid transform applied while a scan is loaded: data recorded in a sensor or
// navigation frame S (camera optical frame, NED, FRD) is brought into the vehicle frame V
// (x forward, y left, z up) so that nothing downstream ever holds z-down data.
#pragma once

#include <array>
#include <optional>
#include <string_view>

#include "aimpath/core/types.hpp"

namespace aimpath::io {

/// Options for read_cloud / read_mesh.
struct LoadOptions {
  /// Pose of the file's frame S in the vehicle frame V: p_V = X_VS * p_S. Empty = identity.
  std::optional<Iso3> X_VS;
};

/// Largest |R^T R - I| entry accepted for a rotation given by the user: a 4×4 printed with
/// 7+ significant digits passes, a scaled or sheared matrix does not.
inline constexpr double kRotationOrthonormalTol = 1e-6;

/// A rigid transform from 16 numbers, row-major 4×4. Throws InputError naming `what` when
/// a value is not finite, the last row is not 0 0 0 1, the rotation is not orthonormal
/// within kRotationOrthonormalTol, or its determinant is not +1 (a reflection).
Iso3 rigid_from_row_major(const std::array<double, 16>& m, std::string_view what);

/// Parses 16 numbers separated by spaces and/or commas, then as rigid_from_row_major.
/// Throws InputError naming `what` on a non-numeric token or a count other than 16.
Iso3 parse_rigid_matrix(std::string_view text, std::string_view what);


/// A named frame conversion, case-insensitive: "identity"; "ned" and "frd" (z down) are a
/// rotation of 180° about x, (x, y, z) -> (x, -y, -z); "optical" (REP-103 camera optical
/// frame: z forward, x right, y down) is (x, y, z) -> (z, -x, -y), a camera looking along
/// the vehicle's x. Throws InputError naming `what` and listing the known names otherwise.
Iso3 named_frame_conversion(std::string_view name, std::string_view what);

/// The form a CLI option takes: a name (named_frame_conversion), 6 numbers "x y z roll
/// pitch yaw" (pose_from_xyz_rpy_deg in core/geometry.hpp, as --mount), or 16 numbers
/// (parse_rigid_matrix); numbers separated by spaces and/or commas. Throws InputError naming `what`.
Iso3 parse_load_transform(std::string_view spec, std::string_view what);

}  // namespace aimpath::io
