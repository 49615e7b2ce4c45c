// The documents the link carries: TIMED.json ("aimpath.timed/1") and JOINTS.json
// ("aimpath.joints/1"), sent as their file bytes (layouts in docs/formats.md). Read here
// with what needs no arm model and no geometry, so that a controller links the protocol
// alone; the arm-aware checks of the receiving side are the link_checks stage's.
//
// read_document is the link's one reader of both formats: a validating scanner with exact
// std::from_chars numbers, about 5× faster than the DOM parse, so the receiving side's
// check fits in the upload's 50 ms budget (docs/protocol.md). It reads the layout: the
// format tag; for TIMED the frame "vehicle", speed/accel/rate_hz (rate_hz > 0), samples
// with t, p, a, n; for JOINTS the joint names and samples with t, q, qd, qdd of one value
// per joint, and the arm, mount and planned tool pose when present; every number finite
// and t strictly increasing. check_tool_motion adds the
// judgments of a TIMED document that a tool-space controller can make.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "aimpath/core/formats.hpp"
#include "aimpath/link/setpoint.hpp"

namespace aimpath::link {

using aimpath::kJointsFormat;
using aimpath::kTimedFormat;

/// Relative slack on the TIMED speed checks: a slowed-down trajectory is resampled by
/// cubic Hermite interpolation (motion::time_scale), whose chords may run a little off
/// the sampled speed profile.
inline constexpr double kSpeedMargin = 0.01;

/// A JOINTS.json sample beyond its setpoint's t and q: what the file states about itself.
/// A receiving side judges q, never these (link_checks recomputes the motion from q).
struct JointsSample {
  std::array<double, kMaxSetpointJoints> qd{}, qdd{};  // slots >= the joint count are 0
  double position_error_m = 0.0;                     // the planner's IK errors (0 if absent)
  double approach_error_deg = 0.0;
  double roll_residual_deg = 0.0;
  /// The planned tool pose this sample was solved for (vehicle frame), when the file
  /// states it: "p" (m), "a" and "n" (unit vectors are not required here).
  bool has_p = false, has_a = false, has_n = false;
  std::array<double, 3> p_VT{}, a_V{}, n_V{};
};

/// What a JOINTS.json says it was solved for: "arm" (the arm model's name) and "mount"
/// ({"xyz": [3] m, "rpy_deg": [3]}, the arm base X_VB in the vehicle frame).
struct PlannedFor {
  bool has_arm = false, has_mount = false;
  std::string arm;
  std::array<double, 3> mount_xyz{}, mount_rpy_deg{};
  std::string task;  // "task" ("position+approach" or "pose"; "" when absent)
};

/// A document as read_document reads it.
struct ReceivedDocument {
  std::string format;                    // kTimedFormat or kJointsFormat
  std::vector<std::string> joint_names;  // JOINTS only
  /// One setpoint per sample, index = sample index, with t; TIMED: p, a, n as written;
  /// JOINTS: joint_count and q (p, a, n are left 0: they are the arm's forward kinematics).
  std::vector<Setpoint> setpoints;
  /// JOINTS only: per sample, the rest of what it carries; and what it was solved for.
  std::vector<JointsSample> joints;
  PlannedFor planned_for;
  /// TIMED only: the cruise "speed", and each sample's "speed" (else |v|, else 0), m/s.
  double speed_mps = 0.0;
  std::vector<double> sample_speeds;
  double duration_s = 0.0;  // t of the last sample
};

/// Samples a controller takes by default (ControllerOptions::max_document_bytes from
/// max_document_bytes): ten minutes at the motion stage's 100 Hz.
inline constexpr std::size_t kDefaultMaxSamples = 60000;
/// The longest arm or joint name max_document_bytes allows for, bytes.
inline constexpr std::size_t kMaxDocumentNameBytes = 256;

/// The largest trajectory document the planner writes for an arm of joint_count joints
/// (<= kMaxSetpointJoints) with at most max_samples samples: a JOINTS.json of
/// arm::joints_json or a TIMED.json of motion::timed_json, whichever is larger, with every
/// number at its longest (24 characters), the arm's and joints' names at
/// kMaxDocumentNameBytes and every sample in a phase of its own. A controller's bound on
/// one upload's memory (ControllerOptions::max_document_bytes): what its arm can be sent
/// passes, anything declaring more is refused at BEGIN before a byte is held.
/// Throws std::invalid_argument for joint_count > kMaxSetpointJoints or max_samples 0.
std::size_t max_document_bytes(std::size_t joint_count, std::size_t max_samples);

/// Reads document (name stands for it in messages). Throws InputError naming name and the
/// JSON path ("received document: samples[3].t: time not strictly increasing") for text
/// that is not JSON, an unknown or missing "format", a malformed layout, and a JOINTS
/// document of more than kMaxSetpointJoints joints (the setpoint stream's slots).
ReceivedDocument read_document(std::span<const std::uint8_t> document, std::string_view name);

/// The judgments of a TIMED document read by read_document (nothing for JOINTS): a and n
/// unit vectors (as the motion stage's reader requires), and the speeds: every sample's
/// speed and the chord speed |p[k+1] − p[k]| / (t[k+1] − t[k]) at most the cruise speed
/// (+ kSpeedMargin). Throws InputError naming name and the sample ("doc: samples[20].speed:
/// 0.06 m/s exceeds the trajectory's speed 0.05 m/s").
void check_tool_motion(const ReceivedDocument& document, std::string_view name);

struct DocumentSummary {
  std::string format;        // kTimedFormat or kJointsFormat
  std::size_t samples = 0;
  std::size_t joints = 0;    // joints documents only
  double duration_s = 0.0;   // t of the last sample
};

/// What a sender needs to know before it uploads: read_document's summary (its layout
/// checks, and its exceptions); the values are the receiving side's to judge.
DocumentSummary inspect_document(std::span<const std::uint8_t> document, std::string_view name);

}  // namespace aimpath::link
