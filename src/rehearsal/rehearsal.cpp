// The rehearsal's run (rehearsal.hpp): the world, its sensors, the operation and the link,
// one physics step at a time.
#include "aimpath/rehearsal/rehearsal.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <span>
#include <thread>

#include "aimpath/arm/ik.hpp"
#include "aimpath/arm/kinematics.hpp"
#include "aimpath/collision/transit.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/link/controller.hpp"
#include "aimpath/link/sender.hpp"
#include "aimpath/link/udp_socket.hpp"
#include "aimpath/link/wire.hpp"
#include "aimpath/link_checks/trajectory.hpp"
#include "aimpath/operation/operation.hpp"
#include "aimpath/path/targets.hpp"
#include "aimpath/path/template_curve.hpp"
#include "aimpath/rehearsal/sensors.hpp"
#include "aimpath/sim/closed_loop.hpp"
#include "aimpath/surface/dvl_plane.hpp"

namespace aimpath::rehearsal {
namespace {

using link::Clock;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kLogDecimation = 5;       // 500 Hz physics, 100 Hz log and control
constexpr double kHeartbeatPeriod = 0.01;  // s, the scripted operator's (ExecuteOptions' default)
constexpr double kNavJumpLimit = 0.05;  // m in one 2 ms step (25 m/s): the navigation jumped
constexpr double kSettleAfterRun = 1.0;  // s simulated after DONE or HOLD
constexpr double kCompensationFade = 0.5;  // s: the compensation fades in after a transit, out before one
constexpr double kJointArmature = 0.01;  // kg·m²: a 1e-6 kg·m² rotor behind a 100:1 gear
constexpr auto kLiveSlip = std::chrono::milliseconds(10);  // live: behind the wall clock by more, slip

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// The default arm pose while hovering: the tests' work pose of the paper's arm (waist
// ahead, upper arm down and forward, forearm folded back), clear of limits.
Eigen::VectorXd default_arm_pose(std::size_t dof) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof));
  if (dof == 5) q << 0.0, -0.9, 1.5, 0.0, 0.9;
  return q;
}

// The setpoint at time tau (from the trajectory's start): linear between samples.
struct Interpolated {
  Vec3 p = Vec3::Zero(), a = -Vec3::UnitZ();
};
Interpolated setpoint_at(const std::vector<link::Setpoint>& sp, double tau) {
  Interpolated out;
  if (sp.empty()) return out;
  const double t0 = sp.front().t;
  auto it = std::lower_bound(sp.begin(), sp.end(), t0 + tau, [](const link::Setpoint& s, double t) { return s.t < t; });
  const auto vec = [](const std::array<double, 3>& v) { return Vec3(v[0], v[1], v[2]); };
  if (it == sp.begin()) return {vec(sp.front().p_VT), vec(sp.front().a_V)};
  if (it == sp.end()) return {vec(sp.back().p_VT), vec(sp.back().a_V)};
  const link::Setpoint& b = *it;
  const link::Setpoint& a = *(it - 1);
  const double w = (t0 + tau - a.t) / (b.t - a.t);
  out.p = vec(a.p_VT) * (1 - w) + vec(b.p_VT) * w;
  out.a = (vec(a.a_V) * (1 - w) + vec(b.a_V) * w).normalized();
  return out;
}

Eigen::VectorXd setpoint_q(const link::Setpoint& s, std::size_t dof) {
  Eigen::VectorXd q(static_cast<Eigen::Index>(dof));
  for (std::size_t i = 0; i < dof; ++i) q[static_cast<Eigen::Index>(i)] = s.q[i];
  return q;
}

// The setpoints' joints at time tau (from the trajectory's start): linear between samples.
Eigen::VectorXd setpoint_q_at(const std::vector<link::Setpoint>& sp, double tau, std::size_t dof) {
  const double t0 = sp.front().t;
  auto it = std::lower_bound(sp.begin(), sp.end(), t0 + tau, [](const link::Setpoint& s, double t) { return s.t < t; });
  if (it == sp.begin()) return setpoint_q(sp.front(), dof);
  if (it == sp.end()) return setpoint_q(sp.back(), dof);
  const double w = (t0 + tau - (it - 1)->t) / (it->t - (it - 1)->t);
  return setpoint_q(*(it - 1), dof) * (1 - w) + setpoint_q(*it, dof) * w;
}

// The run's phase of a sample of the planned motion: a transit after the path is the
// transit back.
RunPhase run_phase(motion::Phase phase, bool after_path) {
  switch (phase) {
    case motion::Phase::kTransit: return after_path ? RunPhase::kTransitBack : RunPhase::kTransit;
    case motion::Phase::kApproach: return RunPhase::kApproach;
    case motion::Phase::kPath: return RunPhase::kPath;
    case motion::Phase::kRetreat: return RunPhase::kRetreat;
  }
  return RunPhase::kExecute;
}

class Run {
 public:
  explicit Run(const RehearsalOptions& options);
  RehearsalResult finish();
  void execute_scenario();

 private:
  // ---- the physics and everything that happens every step ----
  void step();
  void advance(double seconds);
  link::Clock::time_point now() const {
    return epoch_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(loop_->world().time()));
  }
  void service_controller(std::chrono::microseconds wait_first = std::chrono::microseconds(0));
  void send_from(link::UdpSocket& socket, std::uint32_t session, std::uint32_t& sequence, link::MessageType type,
                 std::span<const std::uint8_t> payload);
  void servo_reference();
  void apply_faults();
  void monitor();
  void log_row();
  void event(const std::string& what);
  void say(const std::string& line) const {
    if (options_.progress) options_.progress(line);
  }
  void stop_operation(const std::string& why);
  void set_phase(RunPhase phase);

  // ---- the phases ----
  void hover();
  bool sweep();
  bool plan();
  bool upload();
  void execute();
  void linger();
  void live();
  void serve(double seconds);
  bool step_ok(const operation::Result& r, const std::string& step);

  const RehearsalOptions& options_;
  const Scenario& sc_;
  RehearsalResult result_;
  std::unique_ptr<sim::ClosedLoop> loop_;
  const arm::ArmModel* arm_ = nullptr;
  Iso3 X_VB_ = arm::default_mount();
  std::size_t dof_ = 0;
  Navigation nav_;
  Noise sonar_noise_, dvl_noise_;
  Iso3 X_WV_nav_ = Iso3::Identity(), X_WV_nav_prev_ = Iso3::Identity();

  // The link: the controller on the vehicle's side, the operator's and the monitor's
  // sockets on the surface's.
  std::unique_ptr<link::UdpSocket> controller_socket_, operator_socket_, monitor_socket_;
  std::unique_ptr<link::Controller> controller_;
  link_checks::TrajectoryChecks checks_;
  Clock::time_point epoch_;
  Clock::time_point pace_epoch_;  // the wall clock's instant of simulated time 0, for pacing
  bool paced_ = false;
  bool link_cut_ = false;
  std::uint32_t monitor_sequence_ = 0, operator_sequence_ = 0;
  static constexpr std::uint32_t kOperatorSession = 0x5137A001, kMonitorSession = 0x5137A002;
  std::vector<std::uint8_t> rx_;

  operation::Operation op_;
  RunPhase phase_ = RunPhase::kStart;
  bool in_execute_ = false;  // the execute stage: the phase follows the setpoint played
  Iso3 X_WV_ref_ = Iso3::Identity();  // the navigation's pose when the scan was taken

  // The servo.
  Eigen::VectorXd hold_q_;       // the reference when nothing is executing
  Eigen::VectorXd q_cmd_;        // the reference of the last step
  Eigen::VectorXd delta_q_;      // the compensation's correction of the nominal joints
  double compensation_weight_ = 1.0;  // of delta_q_ in the reference: 0 in the transits
  // The approach's first and the retreat's last sample, s into the run (no transit: unbounded).
  std::array<double, 2> tool_window_{-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Eigen::VectorXd q_nominal_;    // the setpoints' joints now (without the correction)
  bool executing_ = false;       // EXECUTE accepted, until DONE or HOLD
  bool lingering_ = false;       // after the scripted run (realtime): not in the metrics
  double t_execute_ = -1.0;      // when the controller started the run
  double t_path_ = -1.0;         // when it started the path phase
  std::vector<RunPhase> sample_phase_;  // the planned motion's phase of each sample
  std::size_t exec_samples_ = 0;  // log rows while executing
  link::ControllerState last_state_ = link::ControllerState::kIdle;
  std::optional<double> t_link_loss_;

  // Accumulators.
  std::size_t steps_ = 0;
  double physics_wall_ = 0.0;
  double sq_tool_plain_ = 0.0;
  double sq_tool_ = 0.0, sq_app_ = 0.0, sq_surf_ = 0.0, sq_drift_ = 0.0, sq_transit_q_ = 0.0;
  double thrust_sum_ = 0.0;
  std::size_t saturated_steps_ = 0;
  std::vector<SonarPing> pings_;
  bool sonar_dropout_ = false;
};

Run::Run(const RehearsalOptions& options)
    : options_(options),
      sc_(options.scenario),
      nav_(options.scenario.navigation, options.scenario.seed * 4 + 3),
      sonar_noise_(options.scenario.seed * 4 + 1),
      dvl_noise_(options.scenario.seed * 4 + 2),
      rx_(link::kMaxDatagram + 1) {
  result_.scenario = sc_;
  result_.compensation = options.compensation;
  result_.faults = options.faults;
  for (const Fault& f : options.faults) sonar_dropout_ = sonar_dropout_ || f.kind == Fault::Kind::kSonarDropout;

  sim::ClosedLoopOptions lo;
  lo.world.X_WV = sc_.X_WV_start;
  lo.world.current = sc_.current;
  const arm::ArmModel paper = arm::parse_urdf(lo.world.arm_urdf, "paper arm");
  Eigen::VectorXd q0 = sc_.q_start.size() ? sc_.q_start : default_arm_pose(paper.dof());
  if (static_cast<std::size_t>(q0.size()) != paper.dof())
    throw InputError(sc_.source + ": vehicle.arm_pose: expected " + std::to_string(paper.dof()) +
                     " numbers for the arm '" + paper.name + "', found " + std::to_string(q0.size()));
  for (std::size_t i = 0; i < paper.dof(); ++i) {
    const arm::ArmJoint& j = paper.joints[i];
    const double q = q0[static_cast<Eigen::Index>(i)];
    if (q < j.lower || q > j.upper)
      throw InputError(sc_.source + ": vehicle.arm_pose[" + std::to_string(i) + "]: joint '" + j.name + "' at " +
                       fmt("%g", q) + " is outside its limits [" + fmt("%g", j.lower) + ", " + fmt("%g", j.upper) + "]");
  }
  lo.world.q_trim = q0;
  // The joint drives' reflected rotor inertia, which the URDF does not carry: without it the
  // massless wrist link's computed-torque gains (ω² M) are too small to hold it against the
  // current's drag on the tool.
  lo.world.joint_armature = kJointArmature;
  // The site as MuJoCo geoms over the sonar's reach around the vehicle.
  const Vec3 c = sc_.X_WV_start.translation();
  lo.world.scenery = site_geoms(sc_.site, c.x() - 1.0, c.x() + 3.0, c.y() - 2.0, c.y() + 2.0);
  loop_ = std::make_unique<sim::ClosedLoop>(lo);
  arm_ = &loop_->world().arm_model();
  X_VB_ = loop_->world().options().X_VB;
  dof_ = arm_->dof();
  result_.joint_names = arm_->joint_names();
  hold_q_ = q0;
  q_cmd_ = q0;
  delta_q_ = Eigen::VectorXd::Zero(q0.size());
  X_WV_nav_ = X_WV_nav_prev_ = nav_.measure(loop_->world().X_WV(), 0.0);

  // The controller: the same checks as `aimpath listen` against the simulated arm, and the
  // first sample at the arm's joints as its encoders read them when the upload completes.
  checks_.arm = arm_;
  checks_.X_VB = X_VB_;
  link::ControllerOptions co;
  if (options.watchdog) co.watchdog = *options.watchdog;
  co.max_document_bytes = link::max_document_bytes(std::min(dof_, link::kMaxSetpointJoints), link::kDefaultMaxSamples);
  co.validate = [this](std::span<const std::uint8_t> document) {
    link_checks::TrajectoryChecks checks = checks_;
    checks.validation.q_current = read_encoders(loop_->world().q());
    if (!lingering_) result_.q_encoders_at_upload = *checks.validation.q_current;
    link_checks::ReceivedTrajectory received = link_checks::check_trajectory(document, "received document", checks);
    return link::DocumentInfo{received.duration_s, std::move(received.setpoints)};
  };
  controller_ = std::make_unique<link::Controller>(co);
  controller_socket_ = std::make_unique<link::UdpSocket>(options.port, "127.0.0.1");
  operator_socket_ = std::make_unique<link::UdpSocket>(0, "127.0.0.1");
  monitor_socket_ = std::make_unique<link::UdpSocket>(0, "127.0.0.1");
  result_.port = controller_socket_->local_port();
  epoch_ = pace_epoch_ = Clock::now();
  paced_ = options.realtime && !options.live;
  // The stow pose the arm model declares: the paper's arm's (collision::paper_arm_stow); an
  // arm from elsewhere declares none.
  if (arm_->name == arm::paper_arm().name && dof_ == arm::paper_arm().dof()) result_.q_stow = collision::paper_arm_stow();
  result_.metrics.phases.push_back({RunPhase::kStart, 0.0, 0.0});
}

void Run::set_phase(RunPhase phase) {
  if (phase == phase_) return;
  const double t = loop_->world().time();
  std::vector<PhaseSpan>& spans = result_.metrics.phases;
  if (spans.back().phase == RunPhase::kStart) spans.pop_back();  // the run starts in its first phase
  if (!spans.empty()) spans.back().end = t;
  spans.push_back({phase, t, t});
  phase_ = phase;
  if (phase == RunPhase::kPath && in_execute_ && t_path_ < 0.0) t_path_ = t;
}

void Run::event(const std::string& what) {
  result_.events.push_back({loop_->world().time(), what});
  say("sim: t = " + fmt("%.2f", loop_->world().time()) + " s: " + what);
}

void Run::send_from(link::UdpSocket& socket, std::uint32_t session, std::uint32_t& sequence, link::MessageType type,
                    std::span<const std::uint8_t> payload) {
  socket.send_to(link::encode_datagram({type, session, ++sequence}, payload), link::loopback(result_.port));
  // Delivered at once (loopback), so that the controller sees it at this simulated instant.
  service_controller(std::chrono::milliseconds(200));
  // The replies are the operator's to read; the scripted operator reads only the state.
  for (int i = 0; i < 64; ++i)
    if (!socket.receive(rx_, std::chrono::microseconds(0))) break;
}

void Run::service_controller(std::chrono::microseconds wait_first) {
  std::vector<link::Outgoing> out;
  const link::Endpoint op_ep = link::loopback(operator_socket_->local_port());
  const link::Endpoint mon_ep = link::loopback(monitor_socket_->local_port());
  const auto is_surface = [&](const link::Endpoint& e) { return e == op_ep || e == mon_ep; };
  std::chrono::microseconds wait = wait_first;
  for (int i = 0; i < 512; ++i) {
    const auto got = controller_socket_->receive(rx_, wait);
    if (!got) break;
    wait = std::chrono::microseconds(0);
    if (link_cut_ && is_surface(got->from)) continue;  // the cable is cut
    controller_->handle(std::span<const std::uint8_t>(rx_.data(), got->size), got->from, now(), out);
  }
  controller_->flush(out);
  controller_->tick(now(), out);
  for (const link::Outgoing& o : out)
    if (!(link_cut_ && is_surface(o.to))) controller_socket_->send_to(o.bytes, o.to);
}

void Run::stop_operation(const std::string& why) {
  event(why + ": STOP");
  const std::vector<std::uint8_t> none;
  send_from(*monitor_socket_, kMonitorSession, monitor_sequence_, link::MessageType::kStop, none);
}

void Run::apply_faults() {
  // T is from the start of the path phase (the transit and the approach before it aside).
  if (t_path_ < 0.0 || lingering_) return;
  const double tau = loop_->world().time() - t_path_;
  const double dt = loop_->world().options().timestep;
  for (const Fault& f : options_.faults) {
    if (f.kind == Fault::Kind::kSonarDropout || !(tau >= f.t && tau < f.t + dt)) continue;
    switch (f.kind) {
      case Fault::Kind::kLinkLoss:
        link_cut_ = true;
        t_link_loss_ = loop_->world().time();
        event("fault: the link to the surface is lost");
        break;
      case Fault::Kind::kThrusterFail: {
        const auto& names = loop_->world().options().thrusters;
        const bool ok = loop_->world().fail_thruster(f.thruster);
        event("fault: thruster " + std::to_string(f.thruster) + " (" + names[f.thruster].name + ") fails; " +
              (ok ? "the allocation is redone over the other " + std::to_string(names.size() - 1)
                  : std::string("the others cannot hold every axis")));
        if (!ok) stop_operation("the vehicle cannot hold station");
        break;
      }
      case Fault::Kind::kNavJump:
        nav_.jump(Vec3(0.2, 0.0, 0.0));
        event("fault: the navigation's position jumps 0.2 m in x");
        break;
      case Fault::Kind::kSonarDropout: break;
    }
  }
}

void Run::monitor() {
  const double jump = (X_WV_nav_.translation() - X_WV_nav_prev_.translation()).norm();
  if (lingering_) return;
  if (executing_ && jump > kNavJumpLimit)
    stop_operation("the navigation jumped " + fmt("%.3f", jump) + " m in one step (faster than the vehicle moves)");
  if (executing_) {
    const double drift = (X_WV_nav_.translation() - loop_->vehicle_setpoint().translation()).norm();
    if (drift > 2e-3 * sc_.thresholds.drift_max_mm)
      stop_operation("the vehicle is " + fmt("%.0f", drift * 1e3) + " mm from its station (twice drift_max_mm)");
  }
}

void Run::servo_reference() {
  const link::ControllerState state = controller_->state();
  if (state != last_state_) {
    if (executing_ && state == link::ControllerState::kHold) {
      if (!lingering_) result_.metrics.hold_at = loop_->world().time();
      event("controller HOLD: " + controller_->last_error_message());
    }
    if (executing_ && state == link::ControllerState::kDone) event("controller DONE: the path ran to its end");
    if (state == link::ControllerState::kExecuting && !executing_) {
      executing_ = true;
      t_execute_ = loop_->world().time();
      delta_q_.setZero();  // a correction is for the vehicle's pose of its own run
      if (!lingering_) result_.metrics.execute_start = t_execute_;
      event("controller EXECUTING");
    }
    if (state != link::ControllerState::kExecuting && executing_) {
      executing_ = false;
      if (!lingering_) result_.metrics.execute_end = loop_->world().time();
    }
    last_state_ = state;
  }
  sim::ArmReference ref;
  ref.qdd = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof_));
  const auto& sp = controller_->trajectory();
  const std::size_t emitted = controller_->setpoints_emitted();
  if (executing_ && emitted > 0 && emitted <= sp.size()) {
    // The latest setpoint, carried forward at its rate until the next arrives (at most
    // 1.5 periods: a setpoint that does not come means the run is held).
    const std::size_t i = emitted - 1;
    if (in_execute_ && i < sample_phase_.size()) set_phase(sample_phase_[i]);
    const Eigen::VectorXd q_i = setpoint_q(sp[i], dof_);
    Eigen::VectorXd v = Eigen::VectorXd::Zero(q_i.size());
    double ahead = 0.0;
    if (i + 1 < sp.size()) {
      if (i > 0) v = (q_i - setpoint_q(sp[i - 1], dof_)) / (sp[i].t - sp[i - 1].t);
      const double tau = loop_->world().time() - t_execute_;
      ahead = std::clamp(tau - (sp[i].t - sp.front().t), 0.0, 1.5 * (sp[i + 1].t - sp[i].t));
    }
    const Eigen::VectorXd q_nom = q_i + v * ahead;
    q_nominal_ = q_nom;
    // World-fixed compensation where the tool works (the approach, the path, the retreat;
    // and whatever is executed after the scripted run, whose phases are not known here).
    // A transit is a joint-space motion checked as joints against the hull, which moves with
    // the vehicle: it is played as planned (an IK that re-solved its poses could take a
    // 5-DOF arm's roll anywhere near the stow pose's wrist singularity). The correction
    // fades in over the approach's first kCompensationFade and out over the retreat's last.
    const double tau_now = loop_->world().time() - t_execute_;
    compensation_weight_ =
        in_execute_ ? std::clamp(std::min(tau_now - tool_window_[0], tool_window_[1] - tau_now) / kCompensationFade, 0.0, 1.0)
                    : 1.0;
    if (options_.compensation && compensation_weight_ > 0.0 && steps_ % kLogDecimation == 0) {
      // The setpoint's tool pose fixed in the world, seen from where the navigation says
      // the vehicle is now.
      const Iso3 X_VT_nom = arm::forward_kinematics(*arm_, X_VB_, q_nom);
      const Iso3 X_VnowVref = X_WV_nav_.inverse() * X_WV_ref_;
      arm::IkTarget target;
      target.p_VT = X_VnowVref * X_VT_nom.translation();
      target.a = X_VnowVref.linear() * X_VT_nom.linear().col(2);
      target.n = X_VnowVref.linear() * X_VT_nom.linear().col(0);
      arm::IkOptions ik;
      ik.max_iterations = 20;
      const arm::IkSolution s = arm::solve_ik(*arm_, X_VB_, target, q_nom + delta_q_, ik);
      delta_q_ = s.q - q_nom;
    }
    ref.q = q_nom + (options_.compensation ? (compensation_weight_ * delta_q_).eval() : Eigen::VectorXd::Zero(q_nom.size()));
    ref.qd = v;
    hold_q_ = ref.q;
  } else {
    if (in_execute_) set_phase(RunPhase::kExecute);
    ref.q = hold_q_;
    ref.qd = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof_));
  }
  q_cmd_ = ref.q;
  loop_->set_arm_reference(ref);
}

void Run::log_row() {
  const sim::World& w = loop_->world();
  LogRow row;
  row.t = w.time();
  row.phase = phase_;
  row.X_WV = w.X_WV();
  row.q = w.q();
  row.q_cmd = q_cmd_;
  const Iso3 X_WT = row.X_WV * arm::forward_kinematics(*arm_, X_VB_, row.q);
  row.p_WT = X_WT.translation();
  row.a_WT = X_WT.linear().col(2);
  row.thrust_total = w.thrust().cwiseAbs().sum();
  row.tau = loop_->arm_output().tau;
  Metrics& m = result_.metrics;
  const double drift = (row.X_WV.translation() - loop_->vehicle_setpoint().translation()).norm();
  m.drift_max_run = std::max(m.drift_max_run, drift);
  if (executing_ && t_execute_ >= 0.0 && !lingering_) {
    const double tau = row.t - t_execute_;
    const Interpolated planned = setpoint_at(controller_->trajectory(), tau);
    const Vec3 p_W = X_WV_ref_ * planned.p;
    const Vec3 a_W = X_WV_ref_.linear() * planned.a;
    row.tool_error = (row.p_WT - p_W).norm();
    m.motion_tool_max = std::max(m.motion_tool_max, row.tool_error);
    m.drift_max = std::max(m.drift_max, drift);
    m.attitude_max_deg = std::max(
        m.attitude_max_deg,
        Eigen::AngleAxisd(row.X_WV.linear().transpose() * loop_->vehicle_setpoint().linear()).angle() / kDeg);
    sq_drift_ += drift * drift;
    ++exec_samples_;
    if (phase_ == RunPhase::kPath) {
      // The tool's figures on the path, where it works the surface.
      const double app = angle_between(row.a_WT, a_W) / kDeg;
      const double surf = distance_to_surface(sc_.site, row.p_WT);
      m.tool_max = std::max(m.tool_max, row.tool_error);
      m.approach_max_deg = std::max(m.approach_max_deg, app);
      m.surface_max = std::max(m.surface_max, surf);
      sq_tool_ += row.tool_error * row.tool_error;
      // The other mode, kinematically: the setpoints' joints exactly, on the true vehicle pose.
      if (q_nominal_.size() == static_cast<Eigen::Index>(dof_)) {
        const Iso3 X_WT_nominal = row.X_WV * arm::forward_kinematics(*arm_, X_VB_, q_nominal_);
        const double e = (X_WT_nominal.translation() - p_W).norm();
        sq_tool_plain_ += e * e;
        m.tool_max_plain = std::max(m.tool_max_plain, e);
      }
      sq_app_ += app * app;
      sq_surf_ += surf * surf;
      ++m.samples;
    } else if (phase_ == RunPhase::kTransit || phase_ == RunPhase::kTransitBack) {
      const double e = (row.q - setpoint_q_at(controller_->trajectory(), tau, dof_)).cwiseAbs().maxCoeff();
      m.transit_joint_max = std::max(m.transit_joint_max, e);
      sq_transit_q_ += e * e;
      ++m.transit_samples;
    }
    result_.executed_W.push_back(row.p_WT);
  }
  result_.log.push_back(std::move(row));
}

void Run::step() {
  sim::World& w = loop_->world();
  apply_faults();
  X_WV_nav_prev_ = X_WV_nav_;
  X_WV_nav_ = nav_.measure(w.X_WV(), w.time());
  if (!nav_.ideal()) loop_->set_measured_pose(X_WV_nav_);
  {
    const Eigen::VectorXd q = read_encoders(w.q()), qd = w.qd();
    controller_->set_joint_state(std::span<const double>(q.data(), static_cast<std::size_t>(q.size())),
                                 std::span<const double>(qd.data(), static_cast<std::size_t>(qd.size())));
  }
  service_controller();
  servo_reference();
  monitor();
  if (steps_ % kLogDecimation == 0 && phase_ != RunPhase::kLive) log_row();
  if (options_.on_state && steps_ % kLogDecimation == 0)
    options_.on_state(LiveState{w.time(), w.X_WV(), X_WV_ref_, w.q(), w.qd(), result_.port});
  const auto t0 = std::chrono::steady_clock::now();
  loop_->step();
  physics_wall_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++steps_;
  // Over the run: thrusters and joint torques.
  Metrics& m = result_.metrics;
  const Eigen::VectorXd f = w.thrust();
  thrust_sum_ += f.cwiseAbs().sum();
  for (Eigen::Index i = 0; i < f.size(); ++i)
    m.thrust_peak_fraction =
        std::max(m.thrust_peak_fraction, std::abs(f[i]) / w.options().thrusters[static_cast<std::size_t>(i)].max_thrust);
  if (loop_->station_keeping_output().wrench_V.isApprox(loop_->station_keeping_output().achieved_V, 1e-6) == false)
    ++saturated_steps_;
  const Eigen::VectorXd& tau = loop_->arm_output().tau;
  if (m.peak_torque.empty()) {
    m.peak_torque.assign(dof_, 0.0);
    for (const auto& j : arm_->joints) m.torque_limit.push_back(j.effort);
  }
  for (std::size_t i = 0; i < dof_; ++i)
    m.peak_torque[i] = std::max(m.peak_torque[i], std::abs(tau[static_cast<Eigen::Index>(i)]));
  if (paced_) {
    // Paced: the simulated time never runs ahead of the wall clock. Live, a simulation
    // that fell behind (a loaded machine) slips instead of racing to catch up: a burst of
    // simulated time between two reads of the socket would look to the controller like
    // missing heartbeats.
    const Clock::time_point due =
        pace_epoch_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(w.time()));
    const Clock::time_point wall = Clock::now();
    if (options_.live && wall - due > kLiveSlip)
      pace_epoch_ += wall - due;
    else
      std::this_thread::sleep_until(due);
  }
}

void Run::advance(double seconds) {
  const auto n = static_cast<long>(std::llround(seconds / loop_->world().options().timestep));
  for (long i = 0; i < n; ++i) step();
}

bool Run::step_ok(const operation::Result& r, const std::string& name) {
  for (const std::string& d : r.details) say(name + ": " + d);
  for (const std::string& w : r.warnings) say(name + ": warning: " + w);
  if (r.ok()) return true;
  result_.metrics.outcome = "failed";
  result_.metrics.message = name + ": " + r.message;
  event(result_.metrics.message);
  return false;
}

void Run::hover() {
  set_phase(RunPhase::kHover);
  say("sim: " + sc_.name + ": hover " + fmt("%.1f", sc_.hover_s) + " s in a " + fmt("%.2f", sc_.current.speed) +
      " m/s current (" + fmt("%.0f", sc_.current.direction_deg) + " deg), station keeping on");
  advance(sc_.hover_s);
}

bool Run::sweep() {
  set_phase(RunPhase::kSweep);
  const SonarSettings& so = sc_.sonar;
  const double extra = sonar_dropout_ ? 0.5 : 0.0;
  if (sonar_dropout_) event("fault: the sonar loses half of its returns");
  const double period = 1.0 / so.ping_rate_hz;
  Metrics& m = result_.metrics;
  double sq_range = 0.0;
  std::size_t within = 0;
  for (std::size_t k = 0; k < so.sweeps; ++k) {
    for (std::size_t row = 0; row < so.pings; ++row) {
      advance(period);
      const Iso3 X_true = loop_->world().X_WV();
      SonarPing ping =
          ping_sonar(sc_.site, so, X_true, row, loop_->world().time(), X_WV_nav_, sonar_noise_, extra);
      // Against the truth: each return's distance to the site's surface.
      for (const Vec3& p : ping.p_V) {
        if (!p.allFinite()) continue;
        const double e = distance_to_surface(sc_.site, X_true * p);
        sq_range += e * e;
        within += e <= 3.0 * so.range_noise;
      }
      m.sonar_returns += ping.returns;
      ++m.sonar_pings;
      pings_.push_back(std::move(ping));
    }
    say("sim: sonar sweep " + std::to_string(k + 1) + "/" + std::to_string(so.sweeps) + ": " +
        std::to_string(so.pings) + " pings of " + std::to_string(so.beams) + " beams");
  }
  m.sonar_beams = so.beams * so.pings * so.sweeps;
  m.sonar_range_error_rms = m.sonar_returns ? std::sqrt(sq_range / static_cast<double>(m.sonar_returns)) : 0.0;
  m.sonar_within_3sigma = m.sonar_returns ? static_cast<double>(within) / static_cast<double>(m.sonar_returns) : 0.0;
  X_WV_ref_ = X_WV_nav_;
  result_.X_WV_ref = X_WV_ref_;
  result_.X_WV_scan = loop_->world().X_WV();
  std::vector<PointCloud> sweeps;
  for (std::size_t k = 0; k < so.sweeps; ++k)
    sweeps.push_back(assemble_sweep(std::span(pings_).subspan(k * so.pings, so.pings), so, X_WV_ref_));
  result_.scan_V = mosaic(sweeps);
  say("sim: scan: " + std::to_string(m.sonar_returns) + " returns of " + std::to_string(m.sonar_beams) +
      " beams, range error " + fmt("%.1f", m.sonar_range_error_rms * 1e3) + " mm RMS against the site");
  return true;
}

bool Run::plan() {
  set_phase(RunPhase::kPlan);
  const OperatorScript& os = sc_.operator_script;
  op_.set_progress_listener([this](const operation::Progress& p) {
    if (p.running && !p.phase.empty()) say(p.step + ": " + p.phase);
  });
  if (os.surface == OperatorScript::Surface::kDvl) {
    const std::vector<cloud::DvlBeam> beams = ping_dvl(sc_.site, sc_.dvl, loop_->world().X_WV(), dvl_noise_);
    for (const cloud::DvlBeam& b : beams)
      if (!std::isfinite(b.range)) {
        result_.metrics.message = "dvl: a beam finds no bottom within 50 m";
        event(result_.metrics.message);
        return false;
      }
    operation::SurfaceModel model;
    model.source = "dvl";
    try {
      model.plane_fit = surface::dvl_plane(beams);
    } catch (const Error& e) {
      result_.metrics.message = std::string("dvl: ") + e.what();
      event(result_.metrics.message);
      return false;
    }
    say("sim: DVL plane from 4 beams, rms " + fmt("%.1f", model.plane_fit->rms * 1e3) + " mm");
    op_.set_surface(std::move(model));
  } else {
    operation::Scan scan;
    scan.source = "sonar mosaic";
    scan.cloud = result_.scan_V;
    op_.set_scan(std::move(scan));
    operation::SurfaceOptions so;
    so.mesher.method = surface::MeshMethod::kOrganized;
    so.mesher.p_VS = sc_.sonar.X_VS.translation();
    op_.set_surface_options(so);
  }
  // The scripted operator: the camera's pan/tilt per target, pressed one by one.
  std::vector<path::Indication> indications;
  for (const OperatorAim& aim : os.targets) {
    indications.push_back(path::indication_from_pan_tilt_deg(sc_.camera.p_V, aim.pan_deg, aim.tilt_deg));
    result_.aims.push_back(aim);
  }
  op_.set_indications(indications);
  operation::PlanOptions po;
  po.mode = os.mode;
  po.step = os.step;
  po.bridge_gaps = os.bridge_gaps;
  if (!os.template_expression.empty()) {
    try {
      po.template_curve = path::TemplateCurve::from_expression(os.template_expression);
    } catch (const Error& e) {
      result_.metrics.message = std::string("operator.template: ") + e.what();
      event(result_.metrics.message);
      return false;
    }
  }
  op_.set_plan_options(po);
  if (!step_ok(op_.plan(), "plan")) return false;
  operation::MotionOptions mo;
  mo.timing.speed = os.speed;
  op_.set_motion_options(mo);
  operation::ArmSetup setup;
  setup.X_VB = X_VB_;
  setup.slow_down = true;
  // The whole operation as the vehicle will run it: from the arm's joints as the encoders
  // read them (the controller checks the first sample against them) through a transit to
  // the standoff, the approach, the path, the retreat, and a transit back to the stow pose
  // when the arm declares one; every sample checked against the hull and the scan.
  const Eigen::VectorXd q_now = read_encoders(loop_->world().q());
  setup.solve.q_current = q_now;
  setup.validation.q_current = q_now;
  setup.transit_from = q_now;
  if (result_.q_stow.size() > 0) setup.transit_back = result_.q_stow;
  op_.set_arm(setup);
  if (!step_ok(op_.smooth_and_solve(), "solve")) return false;
  const auto plan = op_.plan_result();
  const auto joints = op_.joints();
  Metrics& m = result_.metrics;
  m.mode = path::to_string(plan->result->mode);
  m.plan_points = plan->result->trajectory.points.size();
  m.path_length = plan->result->trajectory.points.empty() ? 0.0 : plan->result->trajectory.points.back().s;
  m.joint_samples = joints->joints.samples.size();
  m.path_duration = joints->joints.samples.empty() ? 0.0 : joints->joints.samples.back().t;
  bool after_path = false;
  const auto& samples = joints->joints.samples;
  if (joints->transit_in)
    for (const auto& s : samples)
      if (s.phase != arm::Phase::kTransit) {
        tool_window_[0] = s.t;
        break;
      }
  if (joints->transit_out)
    for (auto it = samples.rbegin(); it != samples.rend(); ++it)
      if (it->phase != arm::Phase::kTransit) {
        tool_window_[1] = it->t;
        break;
      }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    after_path = after_path || samples[i].phase == arm::Phase::kPath;
    sample_phase_.push_back(run_phase(samples[i].phase, after_path));
    // The transits' tool paths, each from and to the samples it joins.
    const bool in = sample_phase_.back() == RunPhase::kTransit || (i > 0 && sample_phase_[i - 1] == RunPhase::kTransit);
    const bool back = sample_phase_.back() == RunPhase::kTransitBack ||
                      (i + 1 < samples.size() && samples[i + 1].phase == arm::Phase::kTransit && after_path);
    if (!in && !back) continue;
    const Vec3 p_W = X_WV_ref_ * arm::forward_kinematics(*arm_, X_VB_, samples[i].q).translation();
    (in ? result_.planned_transit_W : result_.planned_transit_back_W).push_back(p_W);
  }
  for (const auto& s : joints->timed.samples) result_.planned_W.push_back(X_WV_ref_ * s.p);
  if (joints->transit_in)
    say("sim: transit: " + fmt("%.2f", joints->transit_in->duration) + " s from the arm's joints to the standoff" +
        (joints->transit_out ? ", " + fmt("%.2f", joints->transit_out->duration) + " s back to the stow pose" : std::string()));
  return true;
}

bool Run::upload() {
  set_phase(RunPhase::kUpload);
  link::ControllerClient client(*operator_socket_, link::loopback(result_.port), kOperatorSession - 16);
  std::atomic<bool> done{false};
  operation::Result r;
  std::thread sender([&] {
    r = op_.upload(client);
    done = true;
  });
  // The vehicle's side answers while the upload runs; the simulated clock stands still
  // (in realtime it runs on).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!done && std::chrono::steady_clock::now() < deadline) {
    if (options_.realtime)
      step();
    else
      service_controller(std::chrono::milliseconds(1));
  }
  sender.join();
  if (const auto up = op_.upload_state(); up && r.ok()) result_.joints_json.assign(up->bytes.begin(), up->bytes.end());
  return step_ok(r, "upload");
}

void Run::execute() {
  set_phase(RunPhase::kExecute);
  in_execute_ = true;
  const auto up = op_.upload_state();
  const std::uint32_t crc = up ? up->report.document_crc : 0;
  const double duration = result_.metrics.path_duration;
  std::thread executor;
  std::atomic<bool> executor_done{false};
  operation::Result executor_result;
  link::ControllerClient client(*operator_socket_, link::loopback(result_.port), kOperatorSession - 15);
  if (options_.realtime) {
    executor = std::thread([&] {
      link::ExecuteOptions eo;
      eo.timeout = std::chrono::milliseconds(static_cast<long long>((duration + 30.0) * 1e3));
      executor_result = op_.execute(client, eo);
      executor_done = true;
    });
  } else {
    const auto payload = link::encode(link::ExecutePayload{crc, 1});
    send_from(*operator_socket_, kOperatorSession, operator_sequence_, link::MessageType::kExecute, payload);
  }
  const double t_start = loop_->world().time();
  const double limit = duration + 30.0;
  std::optional<double> ended;
  const std::vector<std::uint8_t> none;
  double next_heartbeat = t_start + kHeartbeatPeriod;
  while (loop_->world().time() - t_start < limit) {
    step();
    if (!options_.realtime && loop_->world().time() >= next_heartbeat - 1e-9) {
      next_heartbeat += kHeartbeatPeriod;
      if (!ended) send_from(*operator_socket_, kOperatorSession, operator_sequence_, link::MessageType::kHeartbeat, none);
    }
    if (!ended && t_execute_ >= 0.0 && !executing_) ended = loop_->world().time();
    if (!ended && t_execute_ < 0.0 && loop_->world().time() - t_start > 1.0) {
      result_.metrics.message = "execute: the controller did not start (" +
                                std::string(link::to_string(controller_->state())) + ")";
      event(result_.metrics.message);
      break;
    }
    if (ended && loop_->world().time() - *ended >= kSettleAfterRun) break;
  }
  if (executor.joinable()) executor.join();
  if (options_.realtime && !executor_result.ok()) say("execute: " + executor_result.message);
  Metrics& m = result_.metrics;
  const link::ControllerState state = controller_->state();
  if (state == link::ControllerState::kDone) {
    m.outcome = "done";
  } else if (state == link::ControllerState::kHold) {
    m.outcome = "hold";
    m.message = controller_->last_error_message();
  } else {
    m.outcome = "failed";
    if (m.message.empty()) m.message = std::string("controller ") + link::to_string(state) + " at the end of the run";
  }
  in_execute_ = false;
}

void Run::linger() {
  if (!options_.realtime || options_.linger_s <= 0.0) return;
  set_phase(RunPhase::kLinger);
  say("sim: the controller stays on 127.0.0.1:" + std::to_string(result_.port) + " for " +
      fmt("%.0f", options_.linger_s) + " s (aimpath send ... --to 127.0.0.1:" + std::to_string(result_.port) +
      "); Ctrl-C ends it");
  // Whatever `aimpath send` executes now drives the arm, as on the vehicle (its setpoints
  // are in the vehicle frame of the scan, like the scripted run's).
  serve(options_.linger_s);
}

void Run::serve(double seconds) {
  // After the scripted run or live: outside the metrics, until the time is up or stop().
  lingering_ = true;
  const double t_end = loop_->world().time() + seconds;
  while (loop_->world().time() < t_end && !(options_.stop && options_.stop())) step();
}

void Run::live() {
  set_phase(RunPhase::kLive);
  if (options_.on_scan) options_.on_scan(LiveScan{result_.scan_V, sc_.sonar.X_VS.translation(), X_WV_ref_});
  say("sim: live: the controller on 127.0.0.1:" + std::to_string(result_.port) + ", paced to the wall clock");
  // From now on the simulated time keeps pace with the wall clock (the controller's clock
  // stays the simulation's).
  pace_epoch_ = Clock::now() - std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(loop_->world().time()));
  paced_ = true;
  serve(options_.linger_s);
}

void Run::execute_scenario() {
  const auto wall0 = std::chrono::steady_clock::now();
  try {
    hover();
    if (options_.live) {
      if (sweep()) live();
    } else {
      if (sweep() && plan() && upload()) execute();
      linger();
    }
  } catch (const std::exception& e) {
    // The physics gone unstable, a socket error: the outcome, with the log kept.
    result_.metrics.outcome = "failed";
    result_.metrics.message = e.what();
    event(std::string("failed: ") + e.what());
  }
  Metrics& m = result_.metrics;
  m.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  m.physics_wall_s = physics_wall_;
}

RehearsalResult Run::finish() {
  Metrics& m = result_.metrics;
  const sim::World& w = loop_->world();
  m.simulated_s = w.time();
  m.physics_steps = steps_;
  m.real_time_factor = m.wall_s > 0.0 ? m.simulated_s / m.wall_s : 0.0;
  m.physics_real_time_factor = m.physics_wall_s > 0.0 ? m.simulated_s / m.physics_wall_s : 0.0;
  m.phases.back().end = w.time();
  if (m.samples > 0) {
    const double n = static_cast<double>(m.samples);
    m.tool_rms = std::sqrt(sq_tool_ / n);
    m.tool_rms_plain = std::sqrt(sq_tool_plain_ / n);
    m.approach_rms_deg = std::sqrt(sq_app_ / n);
    m.surface_rms = std::sqrt(sq_surf_ / n);
  }
  if (exec_samples_ > 0) m.drift_rms = std::sqrt(sq_drift_ / static_cast<double>(exec_samples_));
  if (m.transit_samples > 0) m.transit_joint_rms = std::sqrt(sq_transit_q_ / static_cast<double>(m.transit_samples));
  m.thrust_mean = steps_ ? thrust_sum_ / static_cast<double>(steps_) : 0.0;
  m.thrust_impulse = thrust_sum_ * w.options().timestep;
  m.saturated_fraction = steps_ ? static_cast<double>(saturated_steps_) / static_cast<double>(steps_) : 0.0;
  m.joint_names = result_.joint_names;
  for (std::size_t i = 0; i < m.peak_torque.size(); ++i)
    if (m.torque_limit[i] > 0.0) m.peak_torque_fraction = std::max(m.peak_torque_fraction, m.peak_torque[i] / m.torque_limit[i]);
  m.arm_speed_end = w.qd().cwiseAbs().maxCoeff();
  const Thresholds& t = sc_.thresholds;
  const bool ran = m.outcome == "done";
  m.checks = {
      {"completed", ran ? 1.0 : 0.0, 1.0, ran},
      {"tool_rms_mm", m.tool_rms * 1e3, t.tool_rms_mm, ran && m.tool_rms * 1e3 <= t.tool_rms_mm},
      {"tool_max_mm", m.tool_max * 1e3, t.tool_max_mm, ran && m.tool_max * 1e3 <= t.tool_max_mm},
      {"approach_max_deg", m.approach_max_deg, t.approach_max_deg, ran && m.approach_max_deg <= t.approach_max_deg},
      {"surface_max_mm", m.surface_max * 1e3, t.surface_max_mm, ran && m.surface_max * 1e3 <= t.surface_max_mm},
      {"drift_max_mm", m.drift_max * 1e3, t.drift_max_mm, m.drift_max * 1e3 <= t.drift_max_mm},
      {"torque_fraction_max", m.peak_torque_fraction, t.torque_fraction_max,
       m.peak_torque_fraction <= t.torque_fraction_max},
  };
  m.pass = std::all_of(m.checks.begin(), m.checks.end(), [](const Check& c) { return c.pass; });
  return std::move(result_);
}

}  // namespace

Fault parse_fault(std::string_view text) {
  const std::string s(text);
  auto bad = [&](const std::string& why) -> InputError {
    return InputError("--fault " + s + ": " + why +
                      " (expected link-loss@T, thruster-fail:K@T, sonar-dropout or nav-jump@T)");
  };
  auto time_of = [&](std::string_view rest) {
    const std::string r(rest);
    char* end = nullptr;
    const double t = std::strtod(r.c_str(), &end);
    if (r.empty() || end != r.c_str() + r.size() || !std::isfinite(t) || t < 0.0)
      throw bad("the time '" + r + "' is not a number of seconds >= 0");
    return t;
  };
  Fault f;
  if (s == "sonar-dropout") {
    f.kind = Fault::Kind::kSonarDropout;
    return f;
  }
  const auto at = s.find('@');
  if (at == std::string::npos) throw bad("no @T");
  const std::string head = s.substr(0, at);
  f.t = time_of(std::string_view(s).substr(at + 1));
  if (head == "link-loss") {
    f.kind = Fault::Kind::kLinkLoss;
  } else if (head == "nav-jump") {
    f.kind = Fault::Kind::kNavJump;
  } else if (head.rfind("thruster-fail:", 0) == 0) {
    f.kind = Fault::Kind::kThrusterFail;
    const std::string k = head.substr(14);
    if (k.empty() || k.size() > 2 || k.find_first_not_of("0123456789") != std::string::npos)
      throw bad("the thruster '" + k + "' is not a number");
    f.thruster = static_cast<std::size_t>(std::stoul(k));
    if (f.thruster >= sim::default_thrusters().size())
      throw bad("there are " + std::to_string(sim::default_thrusters().size()) + " thrusters, 0 to " +
                std::to_string(sim::default_thrusters().size() - 1));
  } else {
    throw bad("unknown fault '" + head + "'");
  }
  return f;
}

const char* to_string(RunPhase phase) {
  switch (phase) {
    case RunPhase::kStart: return "start";
    case RunPhase::kHover: return "hover";
    case RunPhase::kSweep: return "sweep";
    case RunPhase::kPlan: return "plan";
    case RunPhase::kUpload: return "upload";
    case RunPhase::kExecute: return "execute";
    case RunPhase::kTransit: return "transit";
    case RunPhase::kApproach: return "approach";
    case RunPhase::kPath: return "path";
    case RunPhase::kRetreat: return "retreat";
    case RunPhase::kTransitBack: return "transit-back";
    case RunPhase::kLinger: return "linger";
    case RunPhase::kLive: return "live";
  }
  return "?";
}

std::string to_string(const Fault& f) {
  switch (f.kind) {
    case Fault::Kind::kLinkLoss: return "link-loss@" + fmt("%g", f.t);
    case Fault::Kind::kThrusterFail: return "thruster-fail:" + std::to_string(f.thruster) + "@" + fmt("%g", f.t);
    case Fault::Kind::kSonarDropout: return "sonar-dropout";
    case Fault::Kind::kNavJump: return "nav-jump@" + fmt("%g", f.t);
  }
  return "?";
}

RehearsalResult run_rehearsal(const RehearsalOptions& options) {
  Run run(options);
  run.execute_scenario();
  return run.finish();
}

}  // namespace aimpath::rehearsal
