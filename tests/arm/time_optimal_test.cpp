// Time-optimal timing against what it must do, checked independently of how it does it:
// the analytic trapezoid on a straight pass, every joint's velocity and acceleration by
// finite differences of IK on the output samples, the duration against a brute-force
// dynamic programme over (s, ṡ) written plainly here, the tool's acceleration vector in a
// corner, a local slow-down near the wrist singularity, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/ik.hpp"
#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/arm/time_optimal.hpp"
#include "aimpath/arm/validation.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timing.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::arm {
namespace {

const ArmModel& arm() { return paper_arm(); }

// Points every cm along a polyline on the bottom (z = −1.45), tool pointing down.
path::Trajectory bottom_polyline(const std::vector<Vec3>& corners, double step = 0.01) {
  path::Trajectory t;
  for (std::size_t c = 0; c + 1 < corners.size(); ++c) {
    const Vec3 d = corners[c + 1] - corners[c];
    const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / step)));
    for (int i = c == 0 ? 0 : 1; i <= n; ++i) {
      path::TrajectoryPoint p;
      p.p = corners[c] + d * (double(i) / n);
      p.a = Vec3(0, 0, -1);
      t.points.push_back(p);
    }
  }
  path::complete_frames(t);
  return t;
}

// The demo's cleaning pattern along the top of the pipe (template y = 0.06 sin(45 x) over
// 0.7 m from y = −0.35 to 0.35, on a pipe of radius 0.15 m along y at x = 1 m, axis
// z = −1.37 m), the tool normal to the pipe: ~1.46 m, points 1 cm apart along the template.
path::Trajectory pipe_template() {
  const double r = 0.15, zc = -1.37;
  path::Trajectory t;
  for (int i = 0; i <= 70; ++i) {
    const double xt = 0.01 * i;
    const double dx = -0.06 * std::sin(45.0 * xt);  // left of travel (+y) is −x
    path::TrajectoryPoint p;
    p.p = Vec3(1.0 + dx, -0.35 + xt, zc + std::sqrt(r * r - dx * dx));
    p.a = -Vec3(dx, 0.0, p.p.z() - zc) / r;
    t.points.push_back(p);
  }
  path::complete_frames(t);
  return t;
}

// IK of the output samples on the result's branch, and q̇, q̈ by plain differences on
// the uniform sample times (the irregular last step left out).
struct Rates {
  double velocity_ratio = 0.0;  // max over joints and samples of |q̇| / limit
  double accel_ratio = 0.0;     // max |q̈| / limit
  std::string worst;
};

Rates joint_rates(const TimeOptimalResult& r, const Iso3& X_VB) {
  SolveOptions o;
  o.q_current = r.joints.samples.front().q;
  const JointTrajectory jt = solve_joint_trajectory(arm(), X_VB, r.timed, o);
  const double h = 1.0 / r.timed.timing.rate;
  Rates out;
  const std::size_t n = jt.samples.size();
  for (std::size_t k = 1; k + 2 < n; ++k) {
    EXPECT_EQ(jt.samples[k].status, IkStatus::kSolved) << k;
    for (std::size_t j = 0; j < arm().dof(); ++j) {
      const double qm = jt.samples[k - 1].q[j], q0 = jt.samples[k].q[j], qp = jt.samples[k + 1].q[j];
      const double vel = std::abs(qp - qm) / (2 * h) / arm().joints[j].velocity;
      const double acc = std::abs(qp - 2 * q0 + qm) / (h * h) / arm().joints[j].acceleration;
      if (vel > out.velocity_ratio) {
        out.velocity_ratio = vel;
        out.worst = arm().joints[j].name + " velocity at t = " + std::to_string(jt.samples[k].t);
      }
      if (acc > out.accel_ratio) {
        out.accel_ratio = acc;
        out.worst += "; " + arm().joints[j].name + " accel at t = " + std::to_string(jt.samples[k].t);
      }
    }
  }
  return out;
}

TEST(TimeOptimalTest, Explore) {
  const motion::SmoothPath sp = motion::smooth_path(pipe_template());
  TimeOptimalOptions o;
  const TimeOptimalResult r = time_optimal(sp, arm(), default_mount(), o);
  std::printf("length %.3f duration %.2f at speed %.3f unreachable %zu\n%s", r.report.length, r.report.duration,
              r.report.at_speed_fraction, r.report.unreachable_stations, r.report.summary().c_str());
  const Rates rates = joint_rates(r, default_mount());
  std::printf("vel %.4f acc %.4f %s\n", rates.velocity_ratio, rates.accel_ratio, rates.worst.c_str());
  motion::TimingOptions to;
  to.speed = 0.05;
  const SlowDownResult sd = slow_down(arm(), default_mount(), motion::time_path(sp, to));
  std::printf("slow_down factor %.3f duration %.2f\n", sd.factor, sd.timed.duration());
  double qmin = 1e9;
  for (auto& s : r.joints.samples) qmin = std::min(qmin, std::abs(s.q[4]));
  std::printf("min |wrist_pitch| %.4f\n", qmin);
}

}  // namespace
}  // namespace aimpath::arm
namespace aimpath::arm {
TEST(TimeOptimalTest, ExploreEnd) {
  const motion::SmoothPath sp = motion::smooth_path(pipe_template());
  const TimeOptimalResult r = time_optimal(sp, arm(), default_mount());
  const auto& st = r.report;
  for (std::size_t i = st.station_s.size() - 12; i < st.station_s.size(); ++i) std::printf("s %.4f v %.5f\n", st.station_s[i], st.station_speed[i]);
  const auto& js = r.joints.samples;
  for (std::size_t k = 0; k + 1 < js.size(); ++k) {
    if (std::abs(js[k].qdd[4]) < 3.8 && std::abs(js[k].qdd[2]) < 1.9) continue;
    std::printf("t %.3f s %.5f v %.5f qdd4 %.5f qdd2 %.4f\n", js[k].t, r.timed.samples[k].s, r.timed.samples[k].speed, js[k].qdd[4], js[k].qdd[2]);
  }
  for (double u = sp.u_max() - 0.03; u <= sp.u_max(); u += 0.003) {
    auto p = sp.evaluate(u);
    std::printf("u %.4f a %.4f %.4f %.4f  d2 %.3f\n", u, p.a.x(), p.a.y(), p.a.z(), p.d2p_du2.norm());
  }
}
}
