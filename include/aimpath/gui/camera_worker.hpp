// The offline camera's picture made off the drawing thread: render_camera (a BVH ray cast
// per pixel) runs on a thread of its own, the window shows the last finished picture, and
// requests made while one renders are coalesced into the newest, so the window never waits
// for a picture and never falls behind the operator's pan and tilt.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "aimpath/gui/camera_view.hpp"
#include "aimpath/gui/console_model.hpp"

namespace aimpath::gui {

/// A picture made elsewhere than from the scene (the simulator's camera): the picture for
/// a pose, and the pose it shows (the vehicle carrying the camera moves).
using CameraSource = std::function<std::pair<CameraImage, CameraPose>(const CameraPose&, const CameraIntrinsics&)>;

/// What a picture shows: the scene (null: no mesh, all water) from a pose; or, when source
/// is set, what source makes for the pose.
struct CameraRequest {
  std::shared_ptr<const SceneMesh> scene;
  CameraPose pose;
  CameraIntrinsics intrinsics;
  CameraSource source;
};

/// A finished picture and the request it answers (its pose is what the window overlays
/// the path and targets with, so that they sit where the picture shows the surface).
struct CameraFrame {
  CameraImage image;
  CameraRequest request;
  std::uint64_t id = 0;  // the request's number (1, 2, ...), increasing
};

class CameraWorker {
 public:
  /// threads: render_camera's threads per picture (0 = all cores).
  explicit CameraWorker(int threads = 2);
  /// Abandons a request not yet started and joins the thread (after a picture being made).
  ~CameraWorker();
  CameraWorker(const CameraWorker&) = delete;
  CameraWorker& operator=(const CameraWorker&) = delete;

  /// Asks for a picture; never blocks on a render. A request not yet started is replaced
  /// (only the newest is made). Returns its id.
  std::uint64_t request(CameraRequest request);
  /// The newest finished picture when its id is greater than seen (seen is set to it);
  /// nullopt otherwise. Copies the picture.
  std::optional<CameraFrame> take_newer(std::uint64_t& seen) const;
  /// True when no request is waiting and none is being made.
  bool idle() const;
  /// Blocks until idle (scripts and tests).
  void wait_idle() const;
  /// Pictures made so far (requests coalesced away are never made).
  std::uint64_t renders() const;

 private:
  void loop();

  int threads_;
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::optional<CameraRequest> pending_;
  std::uint64_t next_id_ = 0, pending_id_ = 0;
  bool rendering_ = false;
  bool quit_ = false;
  std::uint64_t renders_ = 0;
  std::shared_ptr<const CameraFrame> latest_;
  std::thread thread_;  // last: started after everything it reads
};

/// The picture of request, made on the caller's thread (what the worker runs): the scene
/// through render_camera with its bounds' heights, or water without a scene. (A request
/// with a source is made by the source, in CameraWorker.)
CameraImage render_request(const CameraRequest& request, int threads);

}  // namespace aimpath::gui
