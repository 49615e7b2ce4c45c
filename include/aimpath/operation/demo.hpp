// The built-in scenario: an analytic seabed with a rough patch and a pipe, scanned by a
// multibeam sonar and by a dense mosaic; the bottom plane fitted and both scans meshed and
// compared with the exact scene; then the operator's three operations (a straight pass on
// the bottom, §3; a transect over the pipe, §4; a cleaning pattern along it, §5) aimed
// with the pan/tilt camera, planned, checked against the exact geometry and carried to the
// paper's arm (§6) through the Operation, as any front end would.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "aimpath/operation/operation.hpp"

namespace aimpath::operation {

struct DemoOptions {
  std::filesystem::path out_dir = "aimpath-demo";
  std::uint64_t seed = 1;  // the rough patch's and the scans' noise
  /// Where the scenario is (step "demo": its phase and the fraction done, running until
  /// the last call), called from the calling thread; empty: none. A front end shows it as
  /// it shows the Operation's progress.
  std::function<void(const Progress&)> progress;
};

/// Runs the scenario and writes its files into out_dir (created if missing): the scans,
/// meshes, targets, trajectories (JSON, CSV, SVG), timed paths, joint motions and
/// summary.json. Returns the report `aimpath demo` prints, one line per result.
/// Throws IoError when out_dir cannot be created or a file cannot be written, and as the
/// stages throw should the scenario itself fail.
std::string run_demo(const DemoOptions& options);

}  // namespace aimpath::operation
