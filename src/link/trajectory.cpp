#include "aimpath/link/trajectory.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

#include "aimpath/arm/kinematics.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/link/document.hpp"
#include "json_scan.hpp"

namespace aimpath::link {
namespace {

using detail::JsonScanner;

// Unit vectors as the motion stage's parser accepts them (timed_io.cpp's kUnitTolerance).
constexpr double kUnitTolerance = 1e-6;
// Absolute floor of the speed checks (m/s): rounding of positions written to 17 digits.
constexpr double kSpeedFloor = 1e-9;
constexpr std::size_t kMaxJoints = 16;  // arm::kMaxDof

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string sample_path(std::size_t i) { return "samples[" + std::to_string(i) + "]"; }

// The top level: the value offset of each member (the last one of a repeated name, as a
// DOM parser keeps it), every value's syntax checked on the way.
// "samples" (the bulk of the text) is passed over by bracket matching only; the parse
// that reads it validates it and must end where the pass ended (samples_parsed), and any
// other "samples" value is validated before a verdict (validate_rest).
class TopLevel {
 public:
  explicit TopLevel(JsonScanner& scan) : scan_(scan) {
    if (scan.peek() != '{') scan.fail("", "expected a JSON object");
    scan.object([&](std::string_view key) {
      const std::size_t start = scan.offset();
      offsets_[std::string(key)] = start;
      if (key == "samples" && (scan.peek() == '[' || scan.peek() == '{')) {
        scan.fast_skip();
        unchecked_.push_back({start, scan.offset()});
      } else {
        scan.skip(1);
      }
    });
    scan.end();
  }
  /// The samples value starting at start was parsed up to end.
  void samples_parsed(std::size_t start, std::size_t end) {
    for (auto it = unchecked_.begin(); it != unchecked_.end(); ++it) {
      if (it->first != start) continue;
      if (it->second != end) {
        scan_.seek(end);
        scan_.fail_at("unexpected text in samples");
      }
      unchecked_.erase(it);
      return;
    }
  }
  /// Validates every value passed over and not parsed (a repeated "samples").
  void validate_rest() {
    for (const auto& [start, end] : unchecked_) {
      scan_.seek(start);
      scan_.skip(1);
      if (scan_.offset() != end) scan_.fail_at("unexpected text");
    }
    unchecked_.clear();
  }
  std::size_t offset_of(const std::string& key) const { return offsets_.at(key); }
  bool has(const std::string& key) const { return offsets_.count(key) != 0; }
  /// Positions the scanner at key's value; fails "<key>: missing".
  void at(const std::string& key) {
    const auto it = offsets_.find(key);
    if (it == offsets_.end()) scan_.fail(key, "missing");
    scan_.seek(it->second);
  }
  std::string string(const std::string& key) {
    at(key);
    if (scan_.peek() != '"') scan_.fail(key, "expected a string");
    return std::string(scan_.string());
  }
  double number(const std::string& key) {
    at(key);
    return scan_.number(key);
  }

 private:
  JsonScanner& scan_;
  std::map<std::string, std::size_t> offsets_;
  std::vector<std::pair<std::size_t, std::size_t>> unchecked_;  // [start, end) passed over
};

// An array of numbers into out (at most out.size()); returns the count. Messages as the
// motion parser's ("expected 3 numbers").
template <std::size_t N>
std::size_t numbers(JsonScanner& scan, std::array<double, N>& out, std::size_t expected, const std::string_view key,
                    std::size_t sample) {
  // Messages are built only on failure: this runs for every vector of every sample.
  auto where = [&] { return sample_path(sample) + "." + std::string(key); };
  auto expect_text = [&] { return "expected " + std::to_string(expected) + " numbers"; };
  if (scan.peek() != '[') scan.fail(where(), expect_text());
  std::size_t n = 0;
  scan.array([&](std::size_t i) {
    if (i >= N || !scan.is_number_next()) scan.fail(where(), expect_text());
    out[i] = scan.number_at(where);
    n = i + 1;
  });
  if (n != expected) scan.fail(where(), expect_text());
  return n;
}

double norm3(const std::array<double, 3>& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

ReceivedTrajectory check_timed(JsonScanner& scan, TopLevel& top) {
  const std::string frame = top.string("frame");
  if (frame != "vehicle") scan.fail("frame", "expected \"vehicle\", found \"" + frame + "\"");
  const double cruise = top.number("speed");
  top.number("accel");
  if (!(top.number("rate_hz") > 0.0)) scan.fail("rate_hz", "expected > 0");
  for (const char* optional : {"tolerance_m", "length_m", "max_deviation_m", "max_approach_deviation_deg"})
    if (top.has(optional)) top.number(optional);
  top.at("samples");
  if (scan.peek() != '[') scan.fail("samples", "expected an array");

  ReceivedTrajectory out;
  out.format = std::string(kTimedFormat);
  std::vector<double> speeds;
  scan.array([&](std::size_t i) {
    if (scan.peek() != '{') scan.fail(sample_path(i), "expected an object");
    std::array<double, 3> p{}, v{}, a{}, n{}, o{};
    double t = 0.0, speed = 0.0;
    bool has_t = false, has_p = false, has_v = false, has_a = false, has_n = false, has_speed = false;
    scan.object_view([&](std::string_view key) {
      if (key == "t") { t = scan.number_at([&] { return sample_path(i) + ".t"; }); has_t = true; }
      else if (key == "p") { numbers(scan, p, 3, "p", i); has_p = true; }
      else if (key == "a") { numbers(scan, a, 3, "a", i); has_a = true; }
      else if (key == "n") { numbers(scan, n, 3, "n", i); has_n = true; }
      else if (key == "v") { numbers(scan, v, 3, "v", i); has_v = true; }
      else if (key == "o") numbers(scan, o, 3, "o", i);
      else if (key == "s") scan.number_at([&] { return sample_path(i) + ".s"; });
      else if (key == "speed") { speed = scan.number_at([&] { return sample_path(i) + ".speed"; }); has_speed = true; }
      else scan.skip(2);
    });
    auto w = [&] { return sample_path(i); };  // built only on failure
    if (!has_t) scan.fail(w() + ".t", "missing");
    if (!has_p) scan.fail(w() + ".p", "missing");
    if (!has_a) scan.fail(w() + ".a", "missing");
    if (!has_n) scan.fail(w() + ".n", "missing");
    if (std::abs(norm3(a) - 1.0) > kUnitTolerance) scan.fail(w() + ".a", "expected a unit vector");
    if (std::abs(norm3(n) - 1.0) > kUnitTolerance) scan.fail(w() + ".n", "expected a unit vector");
    if (!out.setpoints.empty() && !(t > out.setpoints.back().t)) scan.fail(w() + ".t", "time not strictly increasing");
    Setpoint s;
    s.index = static_cast<std::uint32_t>(i);
    s.t = t;
    s.p_VT = p;
    s.a_V = a;
    s.n_V = n;
    out.setpoints.push_back(s);
    speeds.push_back(has_speed ? speed : (has_v ? norm3(v) : 0.0));
  });
  top.samples_parsed(top.offset_of("samples"), scan.offset());
  if (out.setpoints.empty()) scan.fail("samples", "no samples");
  if (out.setpoints.size() > 0xFFFFFFFFu) scan.fail("samples", "more than 2^32 samples");

  // The speeds: a controller's own check that the tool never runs faster than planned.
  const double limit = cruise * (1.0 + kSpeedMargin) + kSpeedFloor;
  for (std::size_t i = 0; i < out.setpoints.size(); ++i) {
    if (speeds[i] > limit)
      scan.fail(sample_path(i) + ".speed",
                fmt(speeds[i]) + " m/s exceeds the trajectory's speed " + fmt(cruise) + " m/s");
    if (i == 0) continue;
    const Setpoint& a = out.setpoints[i - 1];
    const Setpoint& b = out.setpoints[i];
    const std::array<double, 3> d = {b.p_VT[0] - a.p_VT[0], b.p_VT[1] - a.p_VT[1], b.p_VT[2] - a.p_VT[2]};
    const double chord_speed = norm3(d) / (b.t - a.t);
    if (chord_speed > limit)
      scan.fail(sample_path(i) + ".p", "the tool moves at " + fmt(chord_speed) + " m/s from sample " +
                                           std::to_string(i - 1) + ", faster than the trajectory's speed " +
                                           fmt(cruise) + " m/s");
  }
  out.duration_s = out.setpoints.back().t;
  return out;
}

ReceivedTrajectory check_joints(JsonScanner& scan, TopLevel& top, const TrajectoryChecks& checks) {
  const arm::ArmModel& model = checks.arm != nullptr ? *checks.arm : arm::paper_arm();
  ReceivedTrajectory out;
  out.format = std::string(kJointsFormat);
  top.at("joints");
  if (scan.peek() != '[') scan.fail("joints", "expected an array");
  scan.array([&](std::size_t j) {
    const std::string where = "joints[" + std::to_string(j) + "]";
    if (scan.peek() != '{') scan.fail(where, "expected an object");
    std::optional<std::string> name;
    scan.object([&](std::string_view key) {
      if (key == "name") {
        if (scan.peek() != '"') scan.fail(where + ".name", "expected a string");
        name = std::string(scan.string());
      } else {
        scan.skip(2);
      }
    });
    if (!name) scan.fail(where + ".name", "missing");
    out.joint_names.push_back(*name);
  });
  const std::vector<std::string> expected = model.joint_names();
  if (out.joint_names != expected) {
    auto list = [](const std::vector<std::string>& v) {
      std::string s;
      for (const auto& n : v) s += (s.empty() ? "" : ", ") + n;
      return "[" + s + "]";
    };
    scan.fail("joints", "the document's joints " + list(out.joint_names) + " are not the controller's arm " +
                            (model.name.empty() ? "" : "'" + model.name + "' ") + list(expected));
  }
  const std::size_t dof = expected.size();
  if (dof > kMaxSetpointJoints)
    scan.fail("joints", std::to_string(dof) + " joints: the setpoint stream carries at most " +
                            std::to_string(kMaxSetpointJoints));

  arm::JointTrajectory jt;
  jt.joint_names = expected;
  top.at("samples");
  if (scan.peek() != '[') scan.fail("samples", "expected an array");
  scan.array([&](std::size_t i) {
    if (scan.peek() != '{') scan.fail(sample_path(i), "expected an object");
    std::array<double, kMaxJoints> q{}, qd{}, qdd{};
    bool has_t = false, has_q = false, has_qd = false, has_qdd = false;
    arm::JointSample s;
    double approach_deg = 0.0, roll_deg = 0.0;
    scan.object_view([&](std::string_view key) {
      if (key == "t") { s.t = scan.number_at([&] { return sample_path(i) + ".t"; }); has_t = true; }
      else if (key == "q") { numbers(scan, q, dof, "q", i); has_q = true; }
      else if (key == "qd") { numbers(scan, qd, dof, "qd", i); has_qd = true; }
      else if (key == "qdd") { numbers(scan, qdd, dof, "qdd", i); has_qdd = true; }
      else if (key == "position_error_m") s.position_error = scan.number_at([&] { return sample_path(i) + ".position_error_m"; });
      else if (key == "approach_error_deg") approach_deg = scan.number_at([&] { return sample_path(i) + ".approach_error_deg"; });
      else if (key == "roll_residual_deg") roll_deg = scan.number_at([&] { return sample_path(i) + ".roll_residual_deg"; });
      else scan.skip(2);
    });
    auto w = [&] { return sample_path(i); };  // built only on failure
    if (!has_t) scan.fail(w() + ".t", "missing");
    if (!has_q) scan.fail(w() + ".q", "missing");
    if (!has_qd) scan.fail(w() + ".qd", "missing");
    if (!has_qdd) scan.fail(w() + ".qdd", "missing");
    const auto n = static_cast<Eigen::Index>(dof);
    s.q = Eigen::Map<const Eigen::VectorXd>(q.data(), n);
    s.qd = Eigen::Map<const Eigen::VectorXd>(qd.data(), n);
    s.qdd = Eigen::Map<const Eigen::VectorXd>(qdd.data(), n);
    s.approach_error = approach_deg * M_PI / 180.0;
    s.roll_residual = roll_deg * M_PI / 180.0;
    const bool reached = std::abs(s.position_error) <= checks.position_tolerance &&
                         std::abs(s.approach_error) <= checks.angle_tolerance;
    s.status = reached ? arm::IkStatus::kSolved : arm::IkStatus::kUnreachable;
    jt.samples.push_back(std::move(s));
  });
  top.samples_parsed(top.offset_of("samples"), scan.offset());
  if (jt.samples.empty()) scan.fail("samples", "no samples");
  if (jt.samples.size() > 0xFFFFFFFFu) scan.fail("samples", "more than 2^32 samples");
  // The arm stage's validation, against the controller's own model.
  if (const auto issue = arm::find_violation(model, jt, checks.validation)) scan.fail("", issue->message());

  out.setpoints.reserve(jt.samples.size());
  for (std::size_t i = 0; i < jt.samples.size(); ++i) {
    const arm::JointSample& js = jt.samples[i];
    const Iso3 X_VT = arm::forward_kinematics(model, checks.X_VB, js.q);
    Setpoint sp;
    sp.index = static_cast<std::uint32_t>(i);
    sp.joint_count = static_cast<std::uint16_t>(dof);
    sp.t = js.t;
    for (int k = 0; k < 3; ++k) {
      sp.p_VT[k] = X_VT.translation()[k];
      sp.n_V[k] = X_VT.linear()(k, 0);
      sp.a_V[k] = X_VT.linear()(k, 2);
    }
    for (std::size_t j = 0; j < dof; ++j) sp.q[j] = js.q[static_cast<Eigen::Index>(j)];
    out.setpoints.push_back(sp);
  }
  out.duration_s = out.setpoints.back().t;
  return out;
}

}  // namespace

ReceivedTrajectory check_trajectory(std::span<const std::uint8_t> document, std::string_view name,
                                    const TrajectoryChecks& checks) {
  const std::string_view text(reinterpret_cast<const char*>(document.data()), document.size());
  JsonScanner scan(text, name);
  TopLevel top(scan);
  const std::string format = top.string("format");
  if (format == kTimedFormat || format == kJointsFormat) {
    ReceivedTrajectory out = format == kTimedFormat ? check_timed(scan, top) : check_joints(scan, top, checks);
    top.validate_rest();
    return out;
  }
  scan.fail("format", "expected \"" + std::string(kTimedFormat) + "\" or \"" + std::string(kJointsFormat) +
                          "\", found \"" + format + "\"");
}

}  // namespace aimpath::link
