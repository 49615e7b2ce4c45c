// What a rehearsal writes (rehearsal.hpp): metrics.json, the 100 Hz log, plots, pictures.
#include <Eigen/Geometry>

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <system_error>

#include "aimpath/core/atomic_file.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/raycast/bvh.hpp"
#include "aimpath/rehearsal/rehearsal.hpp"
#include "aimpath/rehearsal/render.hpp"

namespace aimpath::rehearsal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Roll, pitch, yaw (z-y-x) of R, radians.
Vec3 rpy(const Mat3& R) {
  return {std::atan2(R(2, 1), R(2, 2)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)), std::atan2(R(1, 0), R(0, 0))};
}

// Finite or null (JSON has no NaN).
json finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string fixed(double v, int digits) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};

// The shade of a phase on the plots: the transits orange, the approach and the retreat
// blue, the path green, the rest grey.
const char* phase_colour(RunPhase phase) {
  switch (phase) {
    case RunPhase::kTransit:
    case RunPhase::kTransitBack: return "#fde3c4";
    case RunPhase::kApproach:
    case RunPhase::kRetreat: return "#d6e6f5";
    case RunPhase::kPath: return "#d9f0d3";
    default: return "#f2f2f2";
  }
}

// The planned transits on the pictures.
constexpr std::array<std::uint8_t, 3> kTransitColour = {255, 170, 0};

}  // namespace

std::string metrics_json(const RehearsalResult& r) {
  const Metrics& m = r.metrics;
  const Scenario& s = r.scenario;
  json faults = json::array();
  for (const Fault& f : r.faults) faults.push_back(to_string(f));
  json events = json::array();
  for (const Event& e : r.events) events.push_back({{"t", e.t}, {"what", e.what}});
  json joints = json::array();
  for (std::size_t i = 0; i < m.peak_torque.size(); ++i)
    joints.push_back({{"name", i < m.joint_names.size() ? m.joint_names[i] : std::to_string(i)},
                      {"peak_torque", m.peak_torque[i]},
                      {"limit", m.torque_limit[i]},
                      {"fraction", m.torque_limit[i] > 0 ? m.peak_torque[i] / m.torque_limit[i] : 0.0}});
  json phases = json::array();
  for (const PhaseSpan& p : m.phases)
    phases.push_back({{"phase", to_string(p.phase)}, {"start", p.start}, {"end", p.end}, {"duration", p.duration()}});
  json checks = json::array();
  for (const Check& c : m.checks) checks.push_back({{"name", c.name}, {"value", c.value}, {"limit", c.limit}, {"pass", c.pass}});
  const json doc = {
      {"format", "aimpath.sim_metrics/1"},
      {"frame", "world"},
      {"scenario", s.name},
      {"source", s.source},
      {"seed", s.seed},
      {"compensation", r.compensation},
      {"current", {{"speed", s.current.speed}, {"direction_deg", s.current.direction_deg}, {"gust_rms", s.current.gust_rms}}},
      {"faults", faults},
      {"outcome", m.outcome},
      {"message", m.message},
      {"pass", m.pass},
      {"checks", checks},
      {"events", events},
      {"phases", phases},
      {"plan", {{"mode", m.mode}, {"points", m.plan_points}, {"length", m.path_length},
                {"joint_samples", m.joint_samples}, {"duration", m.path_duration}}},
      {"tool", {{"position_rms", m.tool_rms}, {"position_max", m.tool_max},
                {"approach_rms_deg", m.approach_rms_deg}, {"approach_max_deg", m.approach_max_deg},
                {"surface_distance_rms", m.surface_rms}, {"surface_distance_max", m.surface_max},
                {"samples", m.samples},
                {"phase", "path"},
                {"uncompensated", {{"position_rms", m.tool_rms_plain}, {"position_max", m.tool_max_plain},
                                   {"what", "the setpoints' joints exactly, on the vehicle's true pose"}}}}},
      {"motion", {{"tool_position_max", m.motion_tool_max},
                  {"transit_joint_rms", m.transit_joint_rms}, {"transit_joint_max", m.transit_joint_max},
                  {"transit_samples", m.transit_samples},
                  {"what", "the whole motion (transits, approach, path, retreat): the tool against the planned "
                           "motion in W; in the transits each joint against the planned joints, rad"}}},
      {"vehicle", {{"drift_rms", m.drift_rms}, {"drift_max", m.drift_max}, {"drift_max_run", m.drift_max_run},
                   {"attitude_max_deg", m.attitude_max_deg}}},
      {"thrusters", {{"mean_total", m.thrust_mean}, {"impulse", m.thrust_impulse},
                     {"peak_fraction", m.thrust_peak_fraction}, {"saturated_fraction", m.saturated_fraction}}},
      {"joints", joints},
      {"peak_torque_fraction", m.peak_torque_fraction},
      {"arm_speed_end", m.arm_speed_end},
      {"execute", {{"start", finite(m.execute_start)}, {"end", finite(m.execute_end)},
                   {"hold_at", m.hold_at ? json(*m.hold_at) : json(nullptr)}}},
      {"sonar", {{"pings", m.sonar_pings}, {"beams", m.sonar_beams}, {"returns", m.sonar_returns},
                 {"range_noise", s.sonar.range_noise}, {"error_rms", m.sonar_range_error_rms},
                 {"within_3_sigma", m.sonar_within_3sigma}}},
      {"timing", {{"simulated", m.simulated_s}, {"wall", m.wall_s}, {"physics_wall", m.physics_wall_s},
                  {"real_time_factor", m.real_time_factor}, {"physics_real_time_factor", m.physics_real_time_factor},
                  {"physics_steps", m.physics_steps}}},
      {"thresholds", {{"tool_rms_mm", s.thresholds.tool_rms_mm}, {"tool_max_mm", s.thresholds.tool_max_mm},
                      {"approach_max_deg", s.thresholds.approach_max_deg},
                      {"surface_max_mm", s.thresholds.surface_max_mm}, {"drift_max_mm", s.thresholds.drift_max_mm},
                      {"torque_fraction_max", s.thresholds.torque_fraction_max}}},
      {"units", "metres, seconds, newtons; angles in degrees where the name says _deg"}};
  return doc.dump(2) + "\n";
}

std::string log_csv(const RehearsalResult& r) {
  std::ostringstream o;
  o.precision(9);
  const std::size_t n = r.joint_names.size();
  o << "t,phase,x,y,z,roll,pitch,yaw";
  for (std::size_t i = 0; i < n; ++i) o << ",q_" << r.joint_names[i];
  for (std::size_t i = 0; i < n; ++i) o << ",q_cmd_" << r.joint_names[i];
  o << ",tool_x,tool_y,tool_z,tool_ax,tool_ay,tool_az,tool_error,thrust_total";
  for (std::size_t i = 0; i < n; ++i) o << ",tau_" << r.joint_names[i];
  o << "\n";
  for (const LogRow& row : r.log) {
    const Vec3 p = row.X_WV.translation(), e = rpy(row.X_WV.linear());
    o << row.t << "," << to_string(row.phase) << "," << p.x() << "," << p.y() << "," << p.z() << "," << e.x() << "," << e.y()
      << "," << e.z();
    for (Eigen::Index i = 0; i < row.q.size(); ++i) o << "," << row.q[i];
    for (Eigen::Index i = 0; i < row.q_cmd.size(); ++i) o << "," << row.q_cmd[i];
    o << "," << row.p_WT.x() << "," << row.p_WT.y() << "," << row.p_WT.z() << "," << row.a_WT.x() << ","
      << row.a_WT.y() << "," << row.a_WT.z() << ",";
    if (std::isfinite(row.tool_error)) o << row.tool_error;
    o << "," << row.thrust_total;
    for (Eigen::Index i = 0; i < row.tau.size(); ++i) o << "," << row.tau[i];
    o << "\n";
  }
  return o.str();
}

std::vector<std::pair<std::string, std::string>> rehearsal_files(const RehearsalResult& r) {
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back("metrics.json", metrics_json(r));
  files.emplace_back("log.csv", log_csv(r));

  // Plots over time.
  std::vector<double> t, tool, dx, dy, dz, thrust;
  std::vector<std::vector<double>> torque(r.joint_names.size());
  const Vec3 station = r.scenario.X_WV_start.translation();
  for (const LogRow& row : r.log) {
    t.push_back(row.t);
    tool.push_back(row.tool_error * 1e3);
    const Vec3 d = (row.X_WV.translation() - station) * 1e3;
    dx.push_back(d.x());
    dy.push_back(d.y());
    dz.push_back(d.z());
    thrust.push_back(row.thrust_total);
    for (std::size_t i = 0; i < torque.size() && static_cast<Eigen::Index>(i) < row.tau.size(); ++i) {
      const double limit = r.metrics.torque_limit.size() > i ? r.metrics.torque_limit[i] : 0.0;
      torque[i].push_back(limit > 0 ? std::abs(row.tau[static_cast<Eigen::Index>(i)]) / limit : 0.0);
    }
  }
  const std::string title = "aimpath sim " + r.scenario.name + (r.compensation ? "" : " (no compensation)");
  std::vector<PlotBand> bands;
  for (const PhaseSpan& p : r.metrics.phases)
    if (p.duration() > 0.0) bands.push_back({to_string(p.phase), p.start, p.end, phase_colour(p.phase)});
  files.emplace_back("plot_tool_error.svg",
                     svg_plot(title + ": tool position error against the planned motion (world frame)", "mm", t,
                              {{"tool error", tool, kColours[1]}}, bands));
  files.emplace_back("plot_vehicle.svg", svg_plot(title + ": vehicle position from its station", "mm", t,
                                                  {{"x", dx, kColours[0]}, {"y", dy, kColours[2]}, {"z", dz, kColours[3]}},
                                                  bands));
  files.emplace_back("plot_thrust.svg",
                     svg_plot(title + ": total thrust |f|", "N", t, {{"sum |f_i|", thrust, kColours[4]}}, bands));
  std::vector<PlotSeries> tau_series;
  for (std::size_t i = 0; i < torque.size(); ++i)
    tau_series.push_back({r.joint_names[i], torque[i], kColours[i % 8]});
  files.emplace_back("plot_torque.svg",
                     svg_plot(title + ": joint torque over its limit", "|tau| / effort", t, tau_series, bands));

  // Pictures: the camera's view with the planned path, top and side views with both paths.
  const Iso3& X = r.X_WV_scan;
  const Vec3 c = X.translation();
  const TriangleMesh mesh = site_mesh(r.scenario.site, c.x() - 0.5, c.x() + 3.0, c.y() - 1.75, c.y() + 1.75, 0.01);
  const raycast::Bvh bvh(mesh);
  CameraView camera;
  camera.p_W = X * r.scenario.camera.p_V;
  camera.width = r.scenario.camera.width;
  camera.height = r.scenario.camera.height;
  camera.hfov_deg = r.scenario.camera.hfov_deg;
  Vec3 centre = Vec3::Zero();
  for (const Vec3& p : r.planned_W) centre += p;
  if (!r.planned_W.empty()) {
    centre /= static_cast<double>(r.planned_W.size());
  } else {
    const OperatorAim aim = r.aims.empty() ? OperatorAim{} : r.aims.front();
    const double pan = aim.pan_deg * M_PI / 180, tilt = aim.tilt_deg * M_PI / 180;
    centre = camera.p_W + X.linear() * Vec3(std::cos(tilt) * std::cos(pan), std::cos(tilt) * std::sin(pan), -std::sin(tilt));
  }
  camera.forward_W = (centre - camera.p_W).normalized();
  Image view = render_camera(bvh, mesh, r.scenario.site, camera);
  const auto projected = [&](const std::vector<Vec3>& path) {
    std::vector<Eigen::Vector2d> px;
    for (const Vec3& p : path) {
      const auto q = project(camera, p);
      px.push_back(q ? *q : Eigen::Vector2d::Constant(std::nan("")));
    }
    return px;
  };
  draw_polyline(view, projected(r.planned_transit_W), kTransitColour, 2);
  draw_polyline(view, projected(r.planned_transit_back_W), kTransitColour, 2);
  draw_polyline(view, projected(r.planned_W), {0, 220, 255}, 2);
  draw_polyline(view, projected(r.executed_W), {240, 60, 40}, 1);

  ViewRegion region;
  region.x_min = c.x() - 0.8;
  region.x_max = c.x() + 2.6;
  region.y_min = c.y() - 1.4;
  region.y_max = c.y() + 1.4;
  region.z_max = c.z() + 1.0;
  region.z_min = scene::bottom_height(r.scenario.site.ground, c.x() + 1.0, c.y()) - 0.4;
  constexpr double kScale = 200.0;  // pixels per metre
  Image top = render_top(r.scenario.site, region, kScale);
  double section_y = c.y();
  if (!r.planned_W.empty()) section_y = centre.y();
  Image side = render_side(r.scenario.site, region, section_y, kScale);
  // The vehicle's outline at the scan pose (Table 1's box, L × W × H = 1.2 × 0.9 × 1.5 m).
  std::vector<Vec3> hull_top, hull_side;
  for (const Eigen::Vector2d& k : {Eigen::Vector2d(1, 1), Eigen::Vector2d(1, -1), Eigen::Vector2d(-1, -1),
                                   Eigen::Vector2d(-1, 1), Eigen::Vector2d(1, 1)}) {
    hull_top.push_back(X * Vec3(0.6 * k.x(), 0.45 * k.y(), 0.0));
    hull_side.push_back(X * Vec3(0.6 * k.x(), 0.0, 0.75 * k.y()));
  }
  const auto pixels = [&](const std::vector<Vec3>& path, bool is_top) {
    std::vector<Eigen::Vector2d> px;
    for (const Vec3& p : path) px.push_back(is_top ? top_pixel(region, kScale, p) : side_pixel(region, kScale, p));
    return px;
  };
  for (bool is_top : {true, false}) {
    Image& image = is_top ? top : side;
    draw_polyline(image, pixels(is_top ? hull_top : hull_side, is_top), {230, 230, 230}, 1);
    draw_polyline(image, pixels(r.planned_transit_W, is_top), kTransitColour, 2);
    draw_polyline(image, pixels(r.planned_transit_back_W, is_top), kTransitColour, 2);
    draw_polyline(image, pixels(r.planned_W, is_top), {0, 220, 255}, 3);
    draw_polyline(image, pixels(r.executed_W, is_top), {240, 60, 40}, 1);
  }
  const auto png = [](const Image& image) {
    const std::vector<std::uint8_t> bytes = encode_png(image);
    return std::string(bytes.begin(), bytes.end());
  };
  if (!r.joints_json.empty()) files.emplace_back("joints.json", r.joints_json);
  files.emplace_back("camera.png", png(view));
  files.emplace_back("top.png", png(top));
  files.emplace_back("side.png", png(side));
  return files;
}

void write_rehearsal(const RehearsalResult& r, const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw IoError(dir.string() + ": cannot create the output directory" + (ec ? ": " + ec.message() : std::string()));
  const auto files = rehearsal_files(r);
  if (!r.scan_V.empty()) io::write_ply(dir / "scan.ply", r.scan_V);
  std::vector<AtomicOutput> outputs;
  for (const auto& [name, text] : files)
    outputs.push_back({dir / name, [&text = text](std::ostream& out) { out << text; }});
  write_files_atomic(outputs);
}

std::string rehearsal_summary(const RehearsalResult& r, const fs::path& dir) {
  const Metrics& m = r.metrics;
  std::ostringstream o;
  o << "aimpath sim " << r.scenario.name << " (seed " << r.scenario.seed << ", compensation "
    << (r.compensation ? "on" : "off") << ", current " << fixed(r.scenario.current.speed, 2) << " m/s) -> "
    << dir.string() << "/\n";
  o << "outcome: " << m.outcome << (m.message.empty() ? "" : " (" + m.message + ")") << "; "
    << (m.pass ? "PASS" : "FAIL") << "\n";
  if (!m.mode.empty())
    o << "plan: " << m.mode << ", " << m.plan_points << " points, " << fixed(m.path_length, 3) << " m, "
      << m.joint_samples << " joint samples over " << fixed(m.path_duration, 2) << " s\n";
  o << "tool on the path: " << fixed(m.tool_rms * 1e3, 2) << " mm RMS, " << fixed(m.tool_max * 1e3, 2)
    << " mm max against the planned path (world); approach " << fixed(m.approach_max_deg, 2) << " deg max; "
    << fixed(m.surface_max * 1e3, 1) << " mm max from the true surface\n";
  if (m.transit_samples > 0)
    o << "transits: the joints " << fixed(m.transit_joint_max * 1e3, 2) << " mrad max from the planned ("
      << fixed(m.transit_joint_rms * 1e3, 2) << " mrad RMS); the tool " << fixed(m.motion_tool_max * 1e3, 2)
      << " mm max from the planned motion over the whole run\n";
  o << "without compensation (the setpoints' joints on the vehicle's true pose): " << fixed(m.tool_rms_plain * 1e3, 2)
    << " mm RMS, " << fixed(m.tool_max_plain * 1e3, 2) << " mm max\n";
  o << "vehicle: drift " << fixed(m.drift_max * 1e3, 1) << " mm max while working (" << fixed(m.drift_max_run * 1e3, 1)
    << " mm over the run), attitude " << fixed(m.attitude_max_deg, 2) << " deg; thrust " << fixed(m.thrust_mean, 1)
    << " N mean, peak " << fixed(100 * m.thrust_peak_fraction, 0) << " % of a thruster's limit\n";
  o << "arm: peak torque " << fixed(100 * m.peak_torque_fraction, 0) << " % of its limit; joint speed at the end "
    << fixed(m.arm_speed_end, 4) << " rad/s\n";
  o << "sonar: " << m.sonar_returns << " returns of " << m.sonar_beams << ", " << fixed(100 * m.sonar_within_3sigma, 1)
    << " % within 3 sigma of the true surface\n";
  o << "phases:";
  for (std::size_t i = 0; i < m.phases.size(); ++i)
    o << (i > 0 ? ", " : " ") << to_string(m.phases[i].phase) << " " << fixed(m.phases[i].duration(), 2) << " s";
  o << "\n";
  for (const Event& e : r.events) o << "event: t = " << fixed(e.t, 2) << " s: " << e.what << "\n";
  for (const Check& c : m.checks)
    o << "check: " << c.name << " " << fixed(c.value, 3) << " (limit " << fixed(c.limit, 3) << ") "
      << (c.pass ? "pass" : "FAIL") << "\n";
  o << "time: " << fixed(m.simulated_s, 1) << " s simulated in " << fixed(m.wall_s, 2) << " s ("
    << fixed(m.real_time_factor, 1) << "x real time; physics " << fixed(m.physics_real_time_factor, 0) << "x)\n";
  o << "files: metrics.json, log.csv, plot_*.svg, camera.png, top.png, side.png, scan.ply"
    << (r.joints_json.empty() ? "" : ", joints.json") << "\n";
  return o.str();
}

}  // namespace aimpath::rehearsal
