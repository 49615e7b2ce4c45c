#include "aimpath/link/document.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <stdexcept>

#include "aimpath/core/error.hpp"
#include "common/json_rules.hpp"
#include "json_scan.hpp"

namespace aimpath::link {
namespace {

using detail::JsonScanner;

// Absolute floor of the speed checks (m/s): rounding of positions written to 17 digits.
constexpr double kSpeedFloor = 1e-9;
// The shortest valid sample: {"t":0,"q":[0],"qd":[0],"qdd":[0]} and a comma.
constexpr std::size_t kMinSampleBytes = 35;

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string sample_path(std::size_t i) { return jsonio::element_path("samples", i); }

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
        const std::size_t elements = scan.fast_skip();
        unchecked_.push_back({start, scan.offset()});
        samples_hint_ = std::min({elements, (scan.offset() - start) / kMinSampleBytes, kDefaultMaxSamples});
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
  /// How many samples to reserve room for: the last "samples" array's element count,
  /// bounded by what its bytes can hold and by kDefaultMaxSamples (at most ~23 MB before a
  /// sample is validated: "[{},{},…]" costs no more than that; longer documents grow).
  std::size_t samples_hint() const { return samples_hint_; }
  std::size_t offset_of(const std::string& key) const { return offsets_.at(key); }
  bool has(const std::string& key) const { return offsets_.count(key) != 0; }
  /// Positions the scanner at key's value; fails `missing "<key>"`.
  void at(const std::string& key) {
    const auto it = offsets_.find(key);
    if (it == offsets_.end()) scan_.fail("", jsonio::missing(key));
    scan_.seek(it->second);
  }
  std::string string(const std::string& key) {
    at(key);
    if (scan_.peek() != '"') scan_.fail_expected(key, "a string");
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
  std::size_t samples_hint_ = 0;
};

// An array of exactly `expected` numbers (at most N) into out; messages as the DOM
// reader's ("expected 3 numbers, found an array of 2").
template <std::size_t N>
void numbers(JsonScanner& scan, std::array<double, N>& out, std::size_t expected, const std::string_view key,
             std::size_t sample) {
  // Messages are built only on failure: this runs for every vector of every sample.
  auto where = [&] { return jsonio::member_path(sample_path(sample), key); };
  auto not_finite = [&] { return "expected " + std::to_string(expected) + " finite numbers"; };
  const std::size_t start = scan.offset();
  auto wrong = [&] {
    scan.seek(start);
    scan.fail_expected(where(), jsonio::numbers_text(expected));
  };
  if (scan.peek() != '[') wrong();
  std::size_t n = 0;
  scan.array([&](std::size_t i) {
    if (i >= N || i >= expected) wrong();
    if (!scan.is_number_next()) {
      // As the DOM reader: the array's size first, then the element.
      const std::size_t element = scan.offset();
      scan.seek(start);
      if (scan.kind() != jsonio::array_of(expected)) wrong();
      scan.seek(element);
      scan.fail_expected(jsonio::element_path(where(), i), "a number");
    }
    out[i] = scan.number_at(where, not_finite);
    n = i + 1;
  });
  if (n != expected) wrong();
}

double norm3(const std::array<double, 3>& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

void read_timed(JsonScanner& scan, TopLevel& top, ReceivedDocument& out) {
  const std::string frame = top.string("frame");
  if (frame != "vehicle") scan.fail("frame", "expected \"vehicle\", found \"" + frame + "\"");
  // The motion stage's reader's rules (motion/timed_io.cpp): the two judge alike.
  out.speed_mps = top.number("speed");
  if (!(out.speed_mps > 0.0)) scan.fail("speed", "expected > 0, found " + jsonio::shown_number(out.speed_mps));
  const double accel = top.number("accel");
  if (!(accel > 0.0)) scan.fail("accel", "expected > 0, found " + jsonio::shown_number(accel));
  const double rate = top.number("rate_hz");
  if (!(rate > 0.0 && rate <= jsonio::kMaxRateHz))
    scan.fail("rate_hz", "expected a rate > 0 and at most 10000 Hz, found " + jsonio::shown_number(rate));
  for (const char* optional : {"tolerance_m", "length_m", "max_deviation_m", "max_approach_deviation_deg"})
    if (top.has(optional)) top.number(optional);
  top.at("samples");
  if (scan.peek() != '[') scan.fail("samples", "expected an array");
  out.setpoints.reserve(top.samples_hint());
  out.sample_speeds.reserve(top.samples_hint());

  scan.array([&](std::size_t i) {
    if (scan.peek() != '{') scan.fail_expected(sample_path(i), "an object");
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
      else if (key == "phase") {
        if (scan.peek() != '"') scan.fail_expected(sample_path(i) + ".phase", "a string");
        const std::string_view phase = scan.string();
        if (!jsonio::is_phase_name(phase)) scan.fail(sample_path(i) + ".phase", jsonio::not_a_phase(phase));
      }
      else scan.skip(2);
    });
    auto w = [&] { return sample_path(i); };  // built only on failure
    if (!has_t) scan.fail(w(), jsonio::missing("t"));
    if (!has_p) scan.fail(w(), jsonio::missing("p"));
    for (int k = 0; k < 3; ++k)
      if (!(std::abs(p[static_cast<std::size_t>(k)]) <= jsonio::kMaxPositionM))
        scan.fail(w() + ".p", std::string(1, "xyz"[k]) + " = " + jsonio::shown_number(p[static_cast<std::size_t>(k)]) +
                                  " m is farther than 100000 m from the vehicle");
    if (!has_a) scan.fail(w(), jsonio::missing("a"));
    if (!has_n) scan.fail(w(), jsonio::missing("n"));
    if (!out.setpoints.empty() && !(t > out.setpoints.back().t))
      scan.fail(w() + ".t", std::string(jsonio::kNotIncreasing));
    Setpoint s;
    s.index = static_cast<std::uint32_t>(i);
    s.t = t;
    s.p_VT = p;
    s.a_V = a;
    s.n_V = n;
    out.setpoints.push_back(s);
    out.sample_speeds.push_back(has_speed ? speed : (has_v ? norm3(v) : 0.0));
  });
}

// A member's array of exactly 3 finite numbers ("mount.xyz").
std::array<double, 3> three_numbers(JsonScanner& scan, const std::string& where) {
  std::array<double, 3> v{};
  const std::size_t start = scan.offset();
  auto wrong = [&] {
    scan.seek(start);
    scan.fail_expected(where, jsonio::numbers_text(3));
  };
  if (scan.peek() != '[') wrong();
  std::size_t n = 0;
  scan.array([&](std::size_t i) {
    if (i >= 3 || !scan.is_number_next()) wrong();
    v[i] = scan.number_at([&] { return jsonio::element_path(where, i); });
    n = i + 1;
  });
  if (n != 3) wrong();
  return v;
}

void read_planned_for(JsonScanner& scan, TopLevel& top, PlannedFor& out) {
  if (top.has("arm")) {
    out.arm = top.string("arm");
    out.has_arm = true;
  }
  if (top.has("task")) out.task = top.string("task");
  if (!top.has("mount")) return;
  top.at("mount");
  if (scan.peek() != '{') scan.fail_expected("mount", "an object");
  bool has_xyz = false, has_rpy = false;
  scan.object([&](std::string_view key) {
    if (key == "xyz") {
      out.mount_xyz = three_numbers(scan, "mount.xyz");
      has_xyz = true;
    } else if (key == "rpy_deg") {
      out.mount_rpy_deg = three_numbers(scan, "mount.rpy_deg");
      has_rpy = true;
    } else {
      scan.skip(2);
    }
  });
  if (!has_xyz) scan.fail("mount", jsonio::missing("xyz"));
  if (!has_rpy) scan.fail("mount", jsonio::missing("rpy_deg"));
  out.has_mount = true;
}

void read_joints(JsonScanner& scan, TopLevel& top, ReceivedDocument& out) {
  read_planned_for(scan, top, out.planned_for);
  top.at("joints");
  if (scan.peek() != '[') scan.fail_expected("joints", "an array");
  scan.array([&](std::size_t j) {
    const std::string where = jsonio::element_path("joints", j);
    if (scan.peek() != '{') scan.fail_expected(where, "an object");
    std::optional<std::string> name;
    scan.object([&](std::string_view key) {
      if (key == "name") {
        if (scan.peek() != '"') scan.fail_expected(where + ".name", "a string");
        name = std::string(scan.string());
      } else {
        scan.skip(2);
      }
    });
    if (!name) scan.fail(where, jsonio::missing("name"));
    out.joint_names.push_back(*name);
  });
  const std::size_t dof = out.joint_names.size();
  if (dof == 0) scan.fail("joints", "no joints");
  if (dof > kMaxSetpointJoints)
    scan.fail("joints", std::to_string(dof) + " joints: the setpoint stream carries at most " +
                            std::to_string(kMaxSetpointJoints));

  top.at("samples");
  if (scan.peek() != '[') scan.fail("samples", "expected an array");
  out.setpoints.reserve(top.samples_hint());
  out.joints.reserve(top.samples_hint());
  scan.array([&](std::size_t i) {
    if (scan.peek() != '{') scan.fail_expected(sample_path(i), "an object");
    Setpoint sp;
    JointsSample js;
    bool has_t = false, has_q = false, has_qd = false, has_qdd = false;
    scan.object_view([&](std::string_view key) {
      if (key == "t") { sp.t = scan.number_at([&] { return sample_path(i) + ".t"; }); has_t = true; }
      else if (key == "q") { numbers(scan, sp.q, dof, "q", i); has_q = true; }
      else if (key == "qd") { numbers(scan, js.qd, dof, "qd", i); has_qd = true; }
      else if (key == "qdd") { numbers(scan, js.qdd, dof, "qdd", i); has_qdd = true; }
      else if (key == "position_error_m") js.position_error_m = scan.number_at([&] { return sample_path(i) + ".position_error_m"; });
      else if (key == "approach_error_deg") js.approach_error_deg = scan.number_at([&] { return sample_path(i) + ".approach_error_deg"; });
      else if (key == "roll_residual_deg") js.roll_residual_deg = scan.number_at([&] { return sample_path(i) + ".roll_residual_deg"; });
      else if (key == "p") { numbers(scan, js.p_VT, 3, "p", i); js.has_p = true; }
      else if (key == "a") { numbers(scan, js.a_V, 3, "a", i); js.has_a = true; }
      else if (key == "n") { numbers(scan, js.n_V, 3, "n", i); js.has_n = true; }
      else scan.skip(2);
    });
    auto w = [&] { return sample_path(i); };  // built only on failure
    if (!has_t) scan.fail(w(), jsonio::missing("t"));
    if (!has_q) scan.fail(w(), jsonio::missing("q"));
    if (!has_qd) scan.fail(w(), jsonio::missing("qd"));
    if (!has_qdd) scan.fail(w(), jsonio::missing("qdd"));
    if (!out.setpoints.empty() && !(sp.t > out.setpoints.back().t))
      scan.fail(w() + ".t", std::string(jsonio::kNotIncreasing));
    sp.index = static_cast<std::uint32_t>(i);
    sp.joint_count = static_cast<std::uint16_t>(dof);
    out.setpoints.push_back(sp);
    out.joints.push_back(js);
  });
}

}  // namespace

ReceivedDocument read_document(std::span<const std::uint8_t> document, std::string_view name) {
  const std::string_view text(reinterpret_cast<const char*>(document.data()), document.size());
  JsonScanner scan(text, name);
  TopLevel top(scan);
  if (!top.has("format"))
    scan.fail("", jsonio::missing("format") + ": expected \"" + std::string(kTimedFormat) + "\" or \"" +
                      std::string(kJointsFormat) + "\"");
  ReceivedDocument out;
  out.format = top.string("format");
  if (out.format == kTimedFormat) {
    read_timed(scan, top, out);
  } else if (out.format == kJointsFormat) {
    read_joints(scan, top, out);
  } else {
    scan.fail("format", "expected \"" + std::string(kTimedFormat) + "\" or \"" + std::string(kJointsFormat) +
                            "\", found \"" + out.format + "\"");
  }
  top.samples_parsed(top.offset_of("samples"), scan.offset());
  if (out.setpoints.empty()) scan.fail("samples", std::string(jsonio::kNoSamples));
  if (out.setpoints.size() > 0xFFFFFFFFu) scan.fail("samples", "more than 2^32 samples");
  top.validate_rest();
  out.duration_s = out.setpoints.back().t;
  return out;
}

void check_tool_motion(const ReceivedDocument& doc, std::string_view name) {
  if (doc.format != kTimedFormat) return;
  const std::vector<Setpoint>& samples = doc.setpoints;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!jsonio::is_unit_length(norm3(samples[i].a_V)))
      jsonio::fail(name, sample_path(i) + ".a", std::string(jsonio::kNotUnit));
    if (!jsonio::is_unit_length(norm3(samples[i].n_V)))
      jsonio::fail(name, sample_path(i) + ".n", std::string(jsonio::kNotUnit));
  }
  // The speeds: a controller's own check that the tool never runs faster than planned.
  const double cruise = doc.speed_mps;
  const double limit = cruise * (1.0 + kSpeedMargin) + kSpeedFloor;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (doc.sample_speeds[i] > limit)
      jsonio::fail(name, sample_path(i) + ".speed",
                   fmt(doc.sample_speeds[i]) + " m/s exceeds the trajectory's speed " + fmt(cruise) + " m/s");
    if (i == 0) continue;
    const Setpoint& a = samples[i - 1];
    const Setpoint& b = samples[i];
    const std::array<double, 3> d = {b.p_VT[0] - a.p_VT[0], b.p_VT[1] - a.p_VT[1], b.p_VT[2] - a.p_VT[2]};
    const double chord_speed = norm3(d) / (b.t - a.t);
    if (chord_speed > limit)
      jsonio::fail(name, sample_path(i) + ".p",
                   "the tool moves at " + fmt(chord_speed) + " m/s from sample " + std::to_string(i - 1) +
                       ", faster than the trajectory's speed " + fmt(cruise) + " m/s");
  }
}

DocumentSummary inspect_document(std::span<const std::uint8_t> document, std::string_view name) {
  const ReceivedDocument doc = read_document(document, name);
  DocumentSummary s;
  s.format = doc.format;
  s.samples = doc.setpoints.size();
  s.joints = doc.joint_names.size();
  s.duration_s = doc.duration_s;
  return s;
}

std::size_t max_document_bytes(std::size_t joint_count, std::size_t max_samples) {
  if (joint_count > kMaxSetpointJoints || max_samples == 0)
    throw std::invalid_argument("link::max_document_bytes: " + std::to_string(joint_count) + " joints, " +
                                std::to_string(max_samples) + " samples");
  // A number as nlohmann::json writes a double at its longest ("-2.2250738585072014e-308")
  // and its separator; an index (first_sample, last_sample) at its longest (2^64 − 1).
  constexpr std::size_t kNumber = 24 + 1, kIndex = 20 + 1;
  // One sample's line: JOINTS carries t, three errors, p, a, n and q, qd, qdd per joint;
  // TIMED t, s, speed and p, v, a, n, o. Their keys, brackets, the phase's name and the
  // line's indent fit in 256 bytes.
  const std::size_t numbers = std::max<std::size_t>(13 + 3 * joint_count, 17);
  constexpr std::size_t kSampleKeys = 256;
  // A JOINTS.json's "phases" entry (one per run of samples of a phase: at most one per
  // sample), written one key a line: phase, first_sample, last_sample, t_begin_s, t_end_s.
  constexpr std::size_t kPhaseEntry = 192 + 2 * kIndex + 2 * kNumber;
  // The head: format, frame, arm, mount, task and the figures; per joint its name, type and
  // five limits, one a line.
  const std::size_t head = 2048 + kMaxDocumentNameBytes + joint_count * (kMaxDocumentNameBytes + 128 + 5 * kNumber);
  return head + max_samples * (numbers * kNumber + kSampleKeys + kPhaseEntry);
}

}  // namespace aimpath::link
