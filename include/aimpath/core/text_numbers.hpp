// Numbers a user types: a list such as "0.3 0 -0.8" or "0.3,0,-0.8", and a pose as
// "x y z roll pitch yaw" (the arm's --mount, a scan's --transform, the console's mount
// field). One reader, so that every front end accepts and refuses the same text in the
// same words.
#pragma once

#include <string_view>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath {

/// The numbers of text, separated by blanks, commas or semicolons; each a whole token read
/// by std::from_chars (locale-free, a leading '+' allowed). Empty text gives none.
/// Throws InputError "WHAT: 'word' is not a finite number" for a token that is not a
/// number, or is nan, inf or out of the double's range.
std::vector<double> parse_number_list(std::string_view text, std::string_view what);

/// X from "x y z roll pitch yaw": metres and degrees, R = Rz(yaw)·Ry(pitch)·Rx(roll) as URDF
/// (pose_from_xyz_rpy_deg in core/geometry.hpp), separated as parse_number_list.
/// Throws InputError "WHAT: roll: 'word' is not a finite number", or
/// "WHAT: expected \"x y z roll pitch yaw\" (6 numbers: m, deg), found N".
Iso3 parse_xyz_rpy_deg(std::string_view text, std::string_view what);

}  // namespace aimpath
