// Doppler velocity log (DVL) range measurements: the few bottom points from which the
// paper (§3) takes the seabed plane, Eq. (1). The plane itself is surface::dvl_plane.
#pragma once

#include <filesystem>
#include <string_view>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath::cloud {

/// One DVL beam in the vehicle frame: it leaves the transducer at origin_V along
/// direction_V (any length but zero) and meets the bottom after range metres.
struct DvlBeam {
  Vec3 origin_V = Vec3::Zero();
  Vec3 direction_V = -Vec3::UnitZ();
  double range = 0.0;
};

/// The bottom point origin_V + range · unit(direction_V); no checks (see dvl_plane).
Vec3 bottom_point(const DvlBeam& beam);

/// Parses {"beams":[{"origin":[x,y,z],"direction":[dx,dy,dz],"range":r}, …]} (metres,
/// vehicle frame). source names the text in messages. Throws InputError with one line
/// naming source and the field ("dvl.json: beams[2].range: missing") on bad syntax, a
/// missing or mistyped field, a non-finite number, a range <= 0 or a zero direction.
std::vector<DvlBeam> parse_dvl_json(std::string_view text, std::string_view source = "dvl.json");

/// Reads and parses the file at path (named by path in messages). Throws IoError when it
/// cannot be read, InputError as parse_dvl_json.
std::vector<DvlBeam> read_dvl_json(const std::filesystem::path& path);

}  // namespace aimpath::cloud
