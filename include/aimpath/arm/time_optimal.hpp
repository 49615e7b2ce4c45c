// Time-optimal timing of the smoothed tool path under the arm's limits: the fastest motion
// along the path, from rest to rest, that keeps the tool at or below the requested speed,
// the magnitude of the tool's acceleration vector (tangential and centripetal together)
// within a bound, and every joint's velocity and acceleration within its limits, point by
// point. The tool runs at the requested speed wherever the arm allows and slows only where
// it must; the report says where, and which limit binds there.
//
// Method: TOPP-RA, H. Pham and Q.-C. Pham, "A New Approach to Time-Optimal Path
// Parameterization Based on Reachability Analysis", IEEE Trans. Robotics 34(3), 2018.
// On stations s_i along the path (arc length), with x = ṡ² and u = s̈ constant on each
// stage between two (x_{i+1} = x_i + 2 Δ_i u_i), every limit is linear in (u, x) at a
// station; a backward pass computes the controllable sets [0, x̄_i], a greedy forward pass
// takes the largest u that stays in them. Each step is a two-variable LP, solved exactly
// by enumerating the intersections of its constraint lines. No jerk limit: s̈ steps at
// the stations, so a jerk limit asked for (options.jerk > 0) is not met but checked: the
// samples' jerk |p⃛| (third differences at the rate) over it is refused, naming where.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timing.hpp"

namespace aimpath::arm {

struct TimeOptimalOptions {
  double speed = 0.05;  // m/s: the requested tool speed, an upper bound on ṡ
  double accel = 0.1;   // m/s²: bound on |p̈| = |p' s̈ + p'' ṡ²|, the tool's acceleration vector
  double rate = 100.0;  // Hz: the controller's sample rate
  double step = 0.01;   // m: spacing of the stations along the path (equal, at most this)
  double jerk = 0.0;    // m/s³: a bound on |p⃛| the output is checked against (0: none); not met by this method
  // The joints' velocity and acceleration limits are used at (1 − joint_margin) of their
  // value: between stations, and in the output's 100 Hz differences, they may be exceeded
  // by a few percent of what the stations hold (up to 1.7 % seen), and validate() checks
  // the full limits. In [0, 1).
  double joint_margin = 0.03;
  SolveOptions solve;   // IK along the path; q_current pins the branch (else as solve_joint_trajectory)
};

/// A limit of the timing: the requested tool speed, the tool's acceleration magnitude, or
/// one joint's velocity or acceleration limit.
struct TimingLimit {
  enum class Kind { kToolSpeed, kToolAccel, kJointVelocity, kJointAccel };
  Kind kind = Kind::kToolSpeed;
  int joint = -1;          // index into model.joints for the joint kinds, else -1
  std::string joint_name;  // "" for the tool kinds

  /// "tool speed", "tool acceleration", "joint 'elbow' velocity", "joint 'elbow' acceleration".
  std::string describe() const;
  bool operator==(const TimingLimit& other) const { return kind == other.kind && joint == other.joint; }
};

/// A stretch of the path where the tool runs below the requested speed, all of it under the
/// same binding limit (consecutive stretches differ in limit).
struct SlowStretch {
  double s_begin = 0.0, s_end = 0.0;  // m along the path (first and last station in it)
  double t_begin = 0.0, t_end = 0.0;  // s, the times the tool passes them
  double min_speed = 0.0;             // m/s, the lowest station speed in the stretch
  TimingLimit limit;                  // the limit closest to active at its stations
};

struct TimeOptimalReport {
  double duration = 0.0;         // s
  double length = 0.0;           // m, along the smoothed path
  double speed = 0.0;            // m/s, requested
  double at_speed_fraction = 0.0;  // of the length, stations within 0.1 % of the requested speed
  std::vector<SlowStretch> slow;   // in path order
  std::vector<double> station_s;      // m, the stations (step apart, more where split), 0 .. length
  std::vector<double> station_speed;  // m/s at each station
  std::size_t unreachable_stations = 0;  // stations IK could not solve: their joint limits are left out
  double first_unreachable_s = 0.0;      // m, when unreachable_stations > 0

  /// One line per slow stretch: "0.000-0.013 m (0.00-0.50 s): min 0.0 mm/s, tool acceleration".
  std::string summary() const;
};

struct TimeOptimalResult {
  motion::TimedTrajectory timed;  // at options.rate; timing.speed/accel = the requested ones
  JointTrajectory joints;         // IK of timed's samples on the stations' branch, q̇, q̈ by differences
  TimeOptimalReport report;
};

/// Times the smoothed path (the tool's position, approach and travel direction from
/// path.evaluate) for the arm at mount X_VB. Samples at t_k = k / rate plus the end time,
/// as motion::time_path does; speed 0 at both ends. The joint limits hold at the stations:
/// each stage bounds both of its stations (q' and q'' there by IK at s and s ± 1 mm,
/// seeded by the station's solution, central differences), and a stage is split in two
/// while one of three probes inside it exceeds a joint limit by more than 1 % (at most
/// 12 rounds, 8× the stations asked for). The tool's |p̈| holds all along: each stage
/// bounds it with its largest curvature, by a 12-sided polygon inscribed in the disk
/// (at most 0.9 % inside it). A station IK cannot solve keeps only the tool limits
/// (counted in the report; joints then carries the IK status, as validate() reports).
/// A single-point path gives one sample at rest.
/// Throws InputError naming the value if speed, accel, rate or step is not finite and
/// > 0, jerk not finite and >= 0, joint_margin not in [0, 1), or the path is empty (no position spline);
/// ProcessingError if the limits leave the tool no motion at some station, beyond 10⁷ samples or 10⁶
/// stations, or with jerk > 0 where the samples' third differences exceed it by more than 2 %
/// ("time-optimal timing: the tool's jerk is … m/s^3 at sample i (t = …, s = …), above the jerk limit …").
TimeOptimalResult time_optimal(const motion::SmoothPath& path, const ArmModel& model, const Iso3& X_VB,
                               const TimeOptimalOptions& options = {});

}  // namespace aimpath::arm
