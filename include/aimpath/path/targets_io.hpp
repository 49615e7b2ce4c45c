// TARGETS.json: the operator's indications as a file (camera rays in the vehicle frame).
//   {"rays": [{"origin": [x, y, z], "direction": [dx, dy, dz]}, …]}
//   {"camera": {"position": [x, y, z], "pan_tilt_deg": [[pan, tilt], …]}}
// Optional "format": "aimpath.targets/1" and "frame": "vehicle" (any other frame is refused).
#pragma once

#include <filesystem>
#include <string_view>
#include <vector>

#include "aimpath/path/targets.hpp"

namespace aimpath::path {

/// Reads the indications from a TARGETS.json file. Throws IoError when it cannot be read,
/// InputError naming the file and the JSON path ("targets.json: rays[1].direction: expected
/// 3 numbers") on malformed content, a zero direction or no indication at all.
std::vector<Indication> read_targets_json(const std::filesystem::path& path);

/// As read_targets_json on text already in memory; name stands for the file in messages.
std::vector<Indication> parse_targets_json(std::string_view text, std::string_view name);

}  // namespace aimpath::path
