// The format tags of the documents more than one stage reads or writes (docs/formats.md):
// the motion stage writes TIMED.json and the arm stage JOINTS.json, which the link carries
// and its receiving side reads again.
#pragma once

#include <string_view>

namespace aimpath {

inline constexpr std::string_view kTimedFormat = "aimpath.timed/1";
inline constexpr std::string_view kJointsFormat = "aimpath.joints/1";

}  // namespace aimpath
