#include "aimpath/motion/timed_io.hpp"

#include <cmath>
#include <sstream>

#include "aimpath/core/error.hpp"
#include "aimpath/core/formats.hpp"
#include "common/json_reader.hpp"

namespace aimpath::motion {
namespace {

void check_finite(const TimedTrajectory& timed) {
  for (std::size_t i = 0; i < timed.samples.size(); ++i) {
    const TimedSample& s = timed.samples[i];
    if (!std::isfinite(s.t) || !std::isfinite(s.s) || !std::isfinite(s.speed) || !s.p.allFinite() ||
        !s.v.allFinite() || !s.a.allFinite() || !s.n.allFinite() || !s.o.allFinite())
      throw ProcessingError("timed trajectory: sample " + std::to_string(i) + ": value not finite");
  }
}

}  // namespace

std::string timed_to_json(const TimedTrajectory& timed) {
  check_finite(timed);
  using jsonio::to_json;
  nlohmann::json samples = nlohmann::json::array();
  for (const TimedSample& s : timed.samples) {
    samples.push_back({{"t", s.t}, {"s", s.s}, {"p", to_json(s.p)}, {"v", to_json(s.v)},
                       {"a", to_json(s.a)}, {"n", to_json(s.n)}, {"o", to_json(s.o)},
                       {"speed", s.speed}, {"phase", to_string(s.phase)}});
  }
  // One sample per line: readable, and a file of 10⁵ samples stays a few MB.
  nlohmann::json doc = {{"format", std::string(kTimedFormat)},
                        {"frame", "vehicle"},
                        {"speed", timed.timing.speed},
                        {"accel", timed.timing.accel},
                        {"rate_hz", timed.timing.rate},
                        {"jerk", timed.timing.jerk},
                        {"tolerance_m", timed.tolerance},
                        {"duration_s", timed.duration()},
                        {"length_m", timed.length},
                        {"max_deviation_m", timed.max_deviation},
                        {"max_approach_deviation_deg", timed.max_approach_deviation * 180.0 / M_PI},
                        {"samples", nlohmann::json::array()}};
  std::string text = doc.dump(1);
  const std::string empty = "\"samples\": []";
  const auto at = text.find(empty);
  std::string lines = "\"samples\": [\n";
  for (std::size_t i = 0; i < samples.size(); ++i) {
    lines += "  " + samples[i].dump();
    lines += i + 1 < samples.size() ? ",\n" : "\n";
  }
  lines += " ]";
  text.replace(at, empty.size(), lines);
  return text + "\n";
}

static_assert(kMaxRate == jsonio::kMaxRateHz, "the link's reader and this one judge rate_hz alike");

TimedTrajectory parse_timed_json(std::string_view text, std::string_view name) {
  const jsonio::JsonReader r(name);
  const nlohmann::json doc = r.parse(text);
  if (!doc.is_object()) r.fail("", "expected a JSON object");
  const std::string format = r.string(r.member(doc, "format", ""), "format");
  if (format != kTimedFormat)
    r.fail("format", "expected \"" + std::string(kTimedFormat) + "\", found " + quote(format));
  const std::string frame = r.string(r.member(doc, "frame", ""), "frame");
  if (frame != "vehicle") r.fail("frame", "expected \"vehicle\", found " + quote(frame));
  TimedTrajectory out;
  out.timing.speed = r.number(r.member(doc, "speed", ""), "speed");
  out.timing.accel = r.number(r.member(doc, "accel", ""), "accel");
  out.timing.rate = r.number(r.member(doc, "rate_hz", ""), "rate_hz");
  if (!(out.timing.rate > 0.0 && out.timing.rate <= kMaxRate))
    r.fail("rate_hz", "expected a rate > 0 and at most " + std::to_string(static_cast<int>(kMaxRate)) +
                          " Hz, found " + jsonio::shown_number(out.timing.rate));
  if (!(out.timing.speed > 0.0)) r.fail("speed", "expected > 0, found " + jsonio::shown_number(out.timing.speed));
  if (!(out.timing.accel > 0.0)) r.fail("accel", "expected > 0, found " + jsonio::shown_number(out.timing.accel));
  if (doc.contains("jerk")) out.timing.jerk = r.number(doc["jerk"], "jerk");
  if (out.timing.jerk < 0.0) r.fail("jerk", "expected >= 0");
  if (doc.contains("tolerance_m")) out.tolerance = r.number(doc["tolerance_m"], "tolerance_m");
  if (doc.contains("length_m")) out.length = r.number(doc["length_m"], "length_m");
  if (doc.contains("max_deviation_m")) out.max_deviation = r.number(doc["max_deviation_m"], "max_deviation_m");
  if (doc.contains("max_approach_deviation_deg"))
    out.max_approach_deviation =
        r.number(doc["max_approach_deviation_deg"], "max_approach_deviation_deg") * M_PI / 180.0;
  const nlohmann::json& samples = r.member(doc, "samples", "");
  if (!samples.is_array()) r.fail("samples", "expected an array");
  if (samples.empty()) r.fail("samples", std::string(jsonio::kNoSamples));
  out.samples.reserve(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const std::string w = "samples[" + std::to_string(i) + "]";
    const nlohmann::json& j = samples[i];
    TimedSample s;
    s.t = r.number(r.member(j, "t", w), w + ".t");
    s.s = j.contains("s") ? r.number(j["s"], w + ".s") : 0.0;
    s.p = r.position(r.member(j, "p", w), w + ".p");
    s.v = j.contains("v") ? r.vec3(j["v"], w + ".v") : Vec3::Zero();
    s.a = r.vec3(r.member(j, "a", w), w + ".a");
    s.n = r.vec3(r.member(j, "n", w), w + ".n");
    s.o = j.contains("o") ? r.vec3(j["o"], w + ".o") : Vec3(s.a.cross(s.n));
    s.speed = j.contains("speed") ? r.number(j["speed"], w + ".speed") : s.v.norm();
    if (j.contains("phase")) {
      const std::string name = r.string(j["phase"], w + ".phase");
      const std::optional<Phase> phase = parse_phase(name);
      if (!phase || !jsonio::is_phase_name(name)) r.fail(w + ".phase", jsonio::not_a_phase(name));
      s.phase = *phase;
    }
    if (!jsonio::is_unit_length(s.a.norm())) r.fail(w + ".a", std::string(jsonio::kNotUnit));
    if (!jsonio::is_unit_length(s.n.norm())) r.fail(w + ".n", std::string(jsonio::kNotUnit));
    if (!out.samples.empty() && !(s.t > out.samples.back().t))
      r.fail(w + ".t", std::string(jsonio::kNotIncreasing));
    out.samples.push_back(s);
  }
  return out;
}

TimedTrajectory read_timed_json(const std::filesystem::path& path) {
  return parse_timed_json(jsonio::read_text_file(path), shown_path(path));
}

std::string timed_to_csv(const TimedTrajectory& timed) {
  check_finite(timed);
  std::ostringstream out;
  out.precision(17);
  out << "t,s,px,py,pz,vx,vy,vz,ax,ay,az,nx,ny,nz,ox,oy,oz,speed,phase\n";
  for (const TimedSample& s : timed.samples) {
    out << s.t << ',' << s.s;
    for (const Vec3* v : {&s.p, &s.v, &s.a, &s.n, &s.o})
      out << ',' << v->x() << ',' << v->y() << ',' << v->z();
    out << ',' << s.speed << ',' << to_string(s.phase) << '\n';
  }
  return out.str();
}

}  // namespace aimpath::motion
