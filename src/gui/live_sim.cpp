#include "aimpath/gui/live_sim.hpp"

#include "aimpath/path/targets.hpp"
#include "aimpath/raycast/bvh.hpp"
#include "aimpath/rehearsal/render.hpp"
#include "aimpath/rehearsal/site.hpp"
#include "aimpath/surface/mesher.hpp"

namespace aimpath::gui {
namespace {

// The site's picture mesh around the vehicle (as the rehearsal's camera.png), 1 cm cells.
constexpr double kSiteCell = 0.01;
// The simulated controller's watchdog: the console's heartbeats come from a process that
// also draws (Mesa's software renderer) and ray casts the video on a machine of its own, so
// 20 heartbeat periods rather than the vehicle's 5.
constexpr auto kLiveWatchdog = std::chrono::milliseconds(200);

}  // namespace

LiveSim::LiveSim(const std::string& scenario, std::function<void(const std::string&)> progress, double linger_s)
    : scenario_(rehearsal::load_scenario(scenario)) {
  const Vec3 c = scenario_.X_WV_start.translation();
  site_mesh_ = rehearsal::site_mesh(scenario_.site, c.x() - 0.5, c.x() + 3.0, c.y() - 1.75, c.y() + 1.75, kSiteCell);
  site_bvh_ = std::make_unique<raycast::Bvh>(site_mesh_);
  state_.X_WV = scenario_.X_WV_start;
  thread_ = std::thread([this, progress = std::move(progress), linger_s] {
    rehearsal::RehearsalOptions o;
    o.scenario = scenario_;
    o.live = true;
    o.realtime = true;
    o.linger_s = linger_s;
    o.watchdog = kLiveWatchdog;
    o.progress = progress;
    o.stop = [this] { return quit_.load(); };
    o.on_scan = [this](const rehearsal::LiveScan& s) {
      std::lock_guard lock(mutex_);
      scan_ = s;
    };
    o.on_state = [this](const rehearsal::LiveState& s) {
      std::lock_guard lock(mutex_);
      state_ = s;
    };
    std::string why;
    try {
      const rehearsal::RehearsalResult r = rehearsal::run_rehearsal(o);
      if (r.metrics.outcome == "failed" && !r.metrics.message.empty()) why = r.metrics.message;
    } catch (const std::exception& e) {
      why = e.what();
    }
    {
      std::lock_guard lock(mutex_);
      failure_ = why.empty() ? "the simulator's run ended" : why;
    }
    ended_ = true;
  });
}

LiveSim::~LiveSim() {
  quit_ = true;
  thread_.join();
}

std::uint16_t LiveSim::port() const {
  std::lock_guard lock(mutex_);
  return state_.port;
}

rehearsal::LiveState LiveSim::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

std::string LiveSim::failure() const {
  std::lock_guard lock(mutex_);
  return ended_ ? failure_ : std::string();
}

std::optional<operation::Scan> LiveSim::take_scan() {
  std::optional<rehearsal::LiveScan> live;
  {
    std::lock_guard lock(mutex_);
    if (!scan_ || scan_taken_) return std::nullopt;
    scan_taken_ = true;
    live = std::move(scan_);
    scan_.reset();
  }
  surface::MeshOptions mesher;
  mesher.method = surface::MeshMethod::kOrganized;
  mesher.p_VS = live->p_VS;
  operation::Scan scan;
  scan.source = "the simulator's sonar (" + scenario_.name + ")";
  scan.mesh = surface::build_mesh(live->scan_V, mesher, scan.source).mesh;
  return scan;
}

std::pair<CameraImage, CameraPose> LiveSim::render(double pan_deg, double tilt_deg,
                                                   const CameraIntrinsics& intrinsics) const {
  const rehearsal::LiveState s = state();
  rehearsal::CameraView view;
  view.p_W = s.X_WV * scenario_.camera.p_V;
  view.forward_W = s.X_WV.linear() * path::pan_tilt_direction_deg(pan_deg, tilt_deg);
  view.hfov_deg = intrinsics.hfov_deg;
  view.width = intrinsics.width;
  view.height = intrinsics.height;
  const rehearsal::Image picture = rehearsal::render_camera(*site_bvh_, site_mesh_, scenario_.site, view);
  CameraImage image;
  image.width = picture.width;
  image.height = picture.height;
  image.rgb = picture.rgb;
  // The pose in the scan's frame: where the camera is now, seen from V_ref (the vehicle's
  // small turn since the scan is left out of the aim).
  CameraPose shown;
  shown.position_V = s.X_WV_ref.inverse() * view.p_W;
  shown.pan_deg = pan_deg;
  shown.tilt_deg = tilt_deg;
  return {std::move(image), shown};
}

}  // namespace aimpath::gui
