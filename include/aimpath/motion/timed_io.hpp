// TIMED.json ("aimpath.timed/1"): the timed tool trajectory, input of `aimpath ik`; and a
// CSV of the samples for MATLAB/Simulink. Layout in docs/formats.md:
//   {"format": "aimpath.timed/1", "frame": "vehicle",
//    "speed": V, "accel": A, "rate_hz": R, "tolerance_m": T, "duration_s": D,
//    "length_m": L, "max_deviation_m": e, "max_approach_deviation_deg": g,
//    "samples": [{"t", "s", "p": [3], "v": [3], "a": [3], "n": [3], "o": [3], "speed"}, …]}
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "aimpath/motion/timing.hpp"

namespace aimpath::motion {

/// TIMED.json text. Throws ProcessingError naming the sample if a value is not finite.
std::string timed_to_json(const TimedTrajectory& timed);

/// Parses TIMED.json; name stands for the file in messages. Throws InputError naming the
/// file and the JSON path ("timed.json: samples[3].t: expected a number"), also for a
/// wrong format tag or frame, no samples, a non-unit a, or t not strictly increasing.
TimedTrajectory parse_timed_json(std::string_view text, std::string_view name);

/// Reads TIMED.json. Throws IoError if it cannot be read, else as parse_timed_json.
TimedTrajectory read_timed_json(const std::filesystem::path& path);

/// CSV: header t,s,px,py,pz,vx,vy,vz,ax,ay,az,nx,ny,nz,ox,oy,oz,speed then one row per
/// sample. Throws ProcessingError as timed_to_json.
std::string timed_to_csv(const TimedTrajectory& timed);

}  // namespace aimpath::motion
