// The console's live mode (`aimpath console --sim [SCENARIO]`): the simulator of a scenario
// (rehearsal::run_rehearsal in its live mode) on a thread of its own, paced to the wall
// clock, its controller on a loopback UDP port that the console talks to exactly as to a
// vehicle's. What the console takes from it directly is what a vehicle's sensors would
// give it: the sonar's scan (meshed as the rehearsal's operation meshes it) and the pan/tilt
// camera's picture (the site ray cast with the project's BVH from the camera at the
// vehicle's pose now). The arm's joints come over the link (STATUS), not from here.
// Built with AIMPATH_BUILD_SIM only.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include "aimpath/core/types.hpp"
#include "aimpath/gui/camera_view.hpp"
#include "aimpath/operation/operation.hpp"
#include "aimpath/rehearsal/rehearsal.hpp"

namespace aimpath::gui {

class LiveSim {
 public:
  /// Loads the scenario (a built-in name or a file, as `aimpath sim --scenario`; throws
  /// its InputError or IoError) and starts the simulator: hover and sonar sweep as fast as
  /// they run, then real time for at most linger_s seconds. progress gets its lines.
  explicit LiveSim(const std::string& scenario, std::function<void(const std::string&)> progress = {},
                   double linger_s = 24 * 3600.0);
  /// Stops the simulator and joins its thread.
  ~LiveSim();
  LiveSim(const LiveSim&) = delete;
  LiveSim& operator=(const LiveSim&) = delete;

  const rehearsal::Scenario& scenario() const { return scenario_; }
  /// The controller's UDP port on 127.0.0.1; 0 until the simulator has bound it.
  std::uint16_t port() const;
  /// The sonar mosaic as a mesh in V_ref (the vehicle frame when it was scanned; organized
  /// meshing from the sonar's origin, as the rehearsal's operation meshes it), once, as
  /// soon as the sweep is done; nullopt before and after it was taken. Throws what the
  /// mesher throws for a mosaic it cannot mesh.
  std::optional<operation::Scan> take_scan();
  /// The simulator's world now (the last 100 Hz report).
  rehearsal::LiveState state() const;
  /// The picture of the camera at the scenario's camera position on the vehicle where it
  /// is now, aimed at pan/tilt (degrees, vehicle frame), and the pose it shows in V_ref
  /// (what the overlay projects the path with). Safe to call from any thread.
  std::pair<CameraImage, CameraPose> render(double pan_deg, double tilt_deg, const CameraIntrinsics& intrinsics) const;
  /// False once the simulator's run has ended (it failed, or linger_s passed); then why.
  bool running() const { return !ended_; }
  std::string failure() const;

 private:
  rehearsal::Scenario scenario_;
  TriangleMesh site_mesh_;
  std::unique_ptr<raycast::Bvh> site_bvh_;
  mutable std::mutex mutex_;
  rehearsal::LiveState state_;
  std::optional<rehearsal::LiveScan> scan_;
  bool scan_taken_ = false;
  std::string failure_;
  std::atomic<bool> quit_{false}, ended_{false};
  std::thread thread_;  // last: started after everything it reads
};

}  // namespace aimpath::gui
