#include "aimpath/rehearsal/scenario.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <initializer_list>
#include <set>

#include "aimpath/core/error.hpp"
#include "common/json_reader.hpp"
#include "scenario_builtin.hpp"

namespace aimpath::rehearsal {
namespace {

using nlohmann::json;
constexpr double kDeg = std::numbers::pi / 180.0;

// An object and the members it may have: any other member is refused when it is opened,
// so that a misspelt field is an error, not a silent default.
class Object {
 public:
  Object(const jsonio::JsonReader& reader, const json& j, std::string where, std::initializer_list<const char*> keys)
      : r_(reader), j_(j), where_(std::move(where)) {
    r_.expect_object(j_, where_);
    const std::set<std::string> allowed(keys.begin(), keys.end());
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!allowed.count(it.key())) {
        std::string list;
        for (const char* k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
        r_.fail(jsonio::JsonReader::path(where_, it.key().c_str()), "unknown field (expected one of: " + list + ")");
      }
  }
  Object(const Object&) = delete;
  Object& operator=(const Object&) = delete;

  const json* find(const char* key) const {
    const auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  const json& need(const char* key) const { return r_.member(j_, key, where_); }
  std::string at(const char* key) const { return jsonio::JsonReader::path(where_, key); }

  // A number within [lo, hi] (either open when flagged); fallback when absent.
  double number(const char* key, double fallback, double lo = -1e9, double hi = 1e9, bool lo_open = false) {
    const json* v = find(key);
    if (!v) return fallback;
    const double x = r_.number(*v, at(key));
    if (x < lo || x > hi || (lo_open && x == lo)) {
      std::string range = lo_open ? "> " + fmt(lo) : ">= " + fmt(lo);
      if (hi < 1e9) range += " and <= " + fmt(hi);
      r_.fail(at(key), "expected a number " + range + ", found " + fmt(x));
    }
    return x;
  }
  std::size_t count(const char* key, std::size_t fallback, std::size_t lo, std::size_t hi) {
    const json* v = find(key);
    if (!v) return fallback;
    const auto n = r_.index<std::size_t>(*v, at(key));
    if (n < lo || n > hi)
      r_.fail(at(key), "expected an integer from " + std::to_string(lo) + " to " + std::to_string(hi) + ", found " +
                           std::to_string(n));
    return n;
  }
  std::string string(const char* key, const std::string& fallback) {
    const json* v = find(key);
    return v ? r_.string(*v, at(key)) : fallback;
  }
  bool boolean(const char* key, bool fallback) {
    const json* v = find(key);
    return v ? r_.boolean(*v, at(key)) : fallback;
  }
  Eigen::Vector2d xy(const char* key, const Eigen::Vector2d& fallback) {
    const json* v = find(key);
    if (!v) return fallback;
    const auto a = r_.numbers<2>(*v, at(key));
    return {a[0], a[1]};
  }
  Vec3 xyz(const char* key, const Vec3& fallback) {
    const json* v = find(key);
    return v ? r_.vec3(*v, at(key)) : fallback;
  }
  const jsonio::JsonReader& reader() const { return r_; }

  static std::string fmt(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", x);
    return buf;
  }

 private:
  const jsonio::JsonReader& r_;
  const json& j_;
  std::string where_;
};

std::vector<scene::Wave> read_waves(Object& parent, const char* key) {
  std::vector<scene::Wave> waves;
  const json* list = parent.find(key);
  if (!list) return waves;
  parent.reader().expect_array(*list, parent.at(key));
  for (std::size_t i = 0; i < list->size(); ++i) {
    Object w(parent.reader(), (*list)[i], jsonio::element_path(parent.at(key), i),
             {"amplitude", "wavelength", "heading_deg", "phase_deg"});
    const double amplitude = w.number("amplitude", 0.0, 0.0, 1.0);
    const double wavelength = w.number("wavelength", 1.0, 0.0, 1e6, true);
    const double heading = w.number("heading_deg", 0.0) * kDeg;
    const double phase = w.number("phase_deg", 0.0) * kDeg;
    waves.push_back({amplitude, (2 * std::numbers::pi / wavelength) * Eigen::Vector2d(std::cos(heading), std::sin(heading)),
                     phase});
  }
  return waves;
}

void read_site(Object& doc, Scenario& s) {
  Object site(doc.reader(), doc.need("site"), "site", {"bottom", "pipe", "rocks", "sampling_area"});
  scene::Scene& g = s.site.ground;
  g = scene::Scene{};
  if (const json* b = site.find("bottom")) {
    Object bottom(doc.reader(), *b, site.at("bottom"), {"depth", "slope", "waves", "rough"});
    g.z0 = -bottom.number("depth", 1.5, 0.0, 100.0, true);
    g.slope = bottom.xy("slope", Eigen::Vector2d::Zero());
    if (g.slope.norm() > 1.0) bottom.reader().fail(bottom.at("slope"), "expected a slope below 1 (45 deg)");
    g.waves = read_waves(bottom, "waves");
    if (const json* r = bottom.find("rough")) {
      Object rough(doc.reader(), *r, bottom.at("rough"), {"centre", "radius", "waves"});
      scene::RoughPatch patch;
      patch.centre = rough.xy("centre", Eigen::Vector2d::Zero());
      patch.radius = rough.number("radius", 0.5, 0.0, 1e3, true);
      patch.waves = read_waves(rough, "waves");
      g.rough = patch;
    }
  }
  if (const json* p = site.find("pipe")) {
    Object pipe(doc.reader(), *p, site.at("pipe"), {"at", "heading_deg", "radius", "embedment", "fouling"});
    scene::Pipe tube;
    const Eigen::Vector2d at = pipe.xy("at", Eigen::Vector2d(1.0, 0.0));
    tube.heading = pipe.number("heading_deg", 90.0) * kDeg;
    tube.radius = pipe.number("radius", 0.15, 0.0, 5.0, true);
    const double embedment = pipe.number("embedment", 0.02, 0.0, 2 * tube.radius);
    tube.p_V_axis = Vec3(at.x(), at.y(), scene::bottom_height(g, at.x(), at.y()) + tube.radius - embedment);
    g.pipe = tube;
    if (const json* f = pipe.find("fouling")) {
      pipe.reader().expect_array(*f, pipe.at("fouling"));
      for (std::size_t i = 0; i < f->size(); ++i) {
        Object patch(doc.reader(), (*f)[i], jsonio::element_path(pipe.at("fouling"), i), {"from", "to"});
        FoulingPatch fp;
        fp.from = patch.number("from", 0.0);
        fp.to = patch.number("to", 0.0);
        if (!(fp.to > fp.from)) patch.reader().fail(patch.at("to"), "expected to > from");
        s.site.fouling.push_back(fp);
      }
    }
  }
  if (const json* list = site.find("rocks")) {
    site.reader().expect_array(*list, site.at("rocks"));
    for (std::size_t i = 0; i < list->size(); ++i) {
      Object rock(doc.reader(), (*list)[i], jsonio::element_path(site.at("rocks"), i), {"at", "radius", "embedment"});
      const Eigen::Vector2d at = rock.xy("at", Eigen::Vector2d::Zero());
      Rock r;
      r.radius = rock.number("radius", 0.1, 0.0, 5.0, true);
      const double embedment = rock.number("embedment", r.radius / 2, 0.0, 2 * r.radius);
      r.centre_W = Vec3(at.x(), at.y(), scene::surface_height(g, at.x(), at.y()) + r.radius - embedment);
      s.site.rocks.push_back(r);
    }
  }
  if (const json* a = site.find("sampling_area")) {
    Object area(doc.reader(), *a, site.at("sampling_area"), {"centre", "size"});
    SamplingArea sa;
    sa.centre = area.xy("centre", Eigen::Vector2d::Zero());
    sa.size = area.xy("size", Eigen::Vector2d(0.5, 0.5));
    if (!(sa.size.x() > 0.0 && sa.size.y() > 0.0)) area.reader().fail(area.at("size"), "expected two sizes > 0");
    s.site.sampling = sa;
  }
}

void read_sensors(Object& doc, Scenario& s) {
  const jsonio::JsonReader& r = doc.reader();
  if (const json* j = doc.find("sonar")) {
    Object o(r, *j, "sonar",
             {"position", "beams", "pings", "fan_deg", "tilt_deg", "max_range", "range_noise", "dropout",
              "ping_rate_hz", "sweeps"});
    SonarSettings& so = s.sonar;
    so.X_VS = Iso3(Eigen::Translation3d(o.xyz("position", so.X_VS.translation())));
    so.beams = o.count("beams", so.beams, 2, 1024);
    so.pings = o.count("pings", so.pings, 2, 1024);
    so.fan_deg = o.number("fan_deg", so.fan_deg, 0.0, 170.0, true);
    const Eigen::Vector2d tilt = o.xy("tilt_deg", Eigen::Vector2d(so.tilt_min_deg, so.tilt_max_deg));
    if (!(tilt.y() > tilt.x()) || tilt.x() < -85.0 || tilt.y() > 85.0)
      r.fail(o.at("tilt_deg"), "expected [min, max] with -85 <= min < max <= 85");
    so.tilt_min_deg = tilt.x();
    so.tilt_max_deg = tilt.y();
    so.max_range = o.number("max_range", so.max_range, 0.0, 200.0, true);
    so.range_noise = o.number("range_noise", so.range_noise, 0.0, 1.0);
    so.dropout = o.number("dropout", so.dropout, 0.0, 1.0);
    so.ping_rate_hz = o.number("ping_rate_hz", so.ping_rate_hz, 0.0, 1000.0, true);
    so.sweeps = o.count("sweeps", so.sweeps, 1, 20);
  }
  if (const json* j = doc.find("dvl")) {
    Object o(r, *j, "dvl", {"position", "beam_angle_deg", "range_noise"});
    s.dvl.p_V = o.xyz("position", s.dvl.p_V);
    s.dvl.beam_angle_deg = o.number("beam_angle_deg", s.dvl.beam_angle_deg, 0.0, 60.0, true);
    s.dvl.range_noise = o.number("range_noise", s.dvl.range_noise, 0.0, 1.0);
  }
  if (const json* j = doc.find("navigation")) {
    Object o(r, *j, "navigation", {"position_noise", "attitude_noise_deg", "drift"});
    s.navigation.position_noise = o.number("position_noise", 0.0, 0.0, 10.0);
    s.navigation.attitude_noise_deg = o.number("attitude_noise_deg", 0.0, 0.0, 45.0);
    s.navigation.drift_W = o.xyz("drift", Vec3::Zero());
  }
  if (const json* j = doc.find("camera")) {
    Object o(r, *j, "camera", {"position", "width", "height", "hfov_deg"});
    s.camera.p_V = o.xyz("position", s.camera.p_V);
    s.camera.width = static_cast<int>(o.count("width", 320, 16, 4096));
    s.camera.height = static_cast<int>(o.count("height", 240, 16, 4096));
    s.camera.hfov_deg = o.number("hfov_deg", 60.0, 1.0, 170.0);
  }
}

void read_operator(Object& doc, Scenario& s) {
  const jsonio::JsonReader& r = doc.reader();
  Object o(r, doc.need("operator"), "operator",
           {"surface", "mode", "targets", "template", "step", "bridge_gaps", "speed"});
  OperatorScript& op = s.operator_script;
  const std::string surface = o.string("surface", "sonar");
  if (surface == "sonar")
    op.surface = OperatorScript::Surface::kSonar;
  else if (surface == "dvl")
    op.surface = OperatorScript::Surface::kDvl;
  else
    r.fail(o.at("surface"), "expected \"sonar\" or \"dvl\", found \"" + surface + "\"");
  const std::string mode = o.string("mode", "auto");
  const auto m = path::plan_mode_from_string(mode);
  if (!m) r.fail(o.at("mode"), "expected flat, transect, template or auto, found \"" + mode + "\"");
  op.mode = *m;
  if (op.surface == OperatorScript::Surface::kDvl && op.mode != path::PlanMode::kFlat)
    r.fail(o.at("mode"), "the DVL gives a plane: expected \"flat\" with \"surface\": \"dvl\"");
  const json& targets = o.need("targets");
  r.expect_array(targets, o.at("targets"));
  if (targets.empty()) r.fail(o.at("targets"), "expected at least one target");
  for (std::size_t i = 0; i < targets.size(); ++i) {
    Object t(r, targets[i], jsonio::element_path(o.at("targets"), i), {"pan_deg", "tilt_deg"});
    OperatorAim aim;
    aim.pan_deg = t.number("pan_deg", 0.0, -360.0, 360.0);
    aim.tilt_deg = t.number("tilt_deg", 60.0, -90.0, 90.0);
    op.targets.push_back(aim);
  }
  op.template_expression = o.string("template", "");
  if (op.mode == path::PlanMode::kTemplate && op.template_expression.empty())
    r.fail(o.at("template"), "template mode needs the curve y = f(x)");
  op.step = o.number("step", 0.0, 0.0, 10.0);
  op.bridge_gaps = o.boolean("bridge_gaps", false);
  op.speed = o.number("speed", 0.05, 0.0, 1.0, true);
}

void read_thresholds(Object& doc, Scenario& s) {
  const json* j = doc.find("thresholds");
  if (!j) return;
  Object o(doc.reader(), *j, "thresholds",
           {"tool_rms_mm", "tool_max_mm", "approach_max_deg", "surface_max_mm", "drift_max_mm", "torque_fraction_max"});
  Thresholds& t = s.thresholds;
  t.tool_rms_mm = o.number("tool_rms_mm", t.tool_rms_mm, 0.0, 1e6, true);
  t.tool_max_mm = o.number("tool_max_mm", t.tool_max_mm, 0.0, 1e6, true);
  t.approach_max_deg = o.number("approach_max_deg", t.approach_max_deg, 0.0, 180.0, true);
  t.surface_max_mm = o.number("surface_max_mm", t.surface_max_mm, 0.0, 1e6, true);
  t.drift_max_mm = o.number("drift_max_mm", t.drift_max_mm, 0.0, 1e6, true);
  t.torque_fraction_max = o.number("torque_fraction_max", t.torque_fraction_max, 0.0, 1.0, true);
}

}  // namespace

std::vector<std::string> builtin_scenarios() {
  std::vector<std::string> names;
  for (const auto& b : kBuiltinScenarios) names.emplace_back(b.name);
  return names;
}

std::string_view builtin_scenario_text(std::string_view name) {
  for (const auto& b : kBuiltinScenarios)
    if (b.name == name) return b.text;
  return {};
}

Scenario parse_scenario(std::string_view text, const std::string& name) {
  const jsonio::JsonReader reader(name);
  const json doc_json = reader.parse(text);
  Scenario s;
  s.source = name;
  {
    Object doc(reader, doc_json, "",
               {"format", "frame", "name", "description", "seed", "site", "vehicle", "current", "sonar", "dvl",
                "navigation", "camera", "hover_s", "operator", "thresholds"});
    const json& format = doc.need("format");
    if (!format.is_string() || format.get<std::string>() != kScenarioFormat)
      reader.fail("format", std::string("expected \"") + kScenarioFormat + "\", found " +
                                (format.is_string() ? "\"" + format.get<std::string>() + "\"" : jsonio::kind_of(format)));
    const std::string frame = doc.string("frame", "world");
    if (frame != "world") reader.fail("frame", "expected \"world\", found \"" + frame + "\"");
    s.name = doc.string("name", std::filesystem::path(name).stem().string());
    s.description = doc.string("description", "");
    if (const json* seed = doc.find("seed")) s.seed = reader.index<std::uint64_t>(*seed, "seed");
    read_site(doc, s);
    if (const json* v = doc.find("vehicle")) {
      Object vehicle(reader, *v, "vehicle", {"position", "yaw_deg", "arm_pose"});
      const Vec3 p = vehicle.xyz("position", Vec3::Zero());
      const double yaw = vehicle.number("yaw_deg", 0.0, -360.0, 360.0) * kDeg;
      s.X_WV_start = Iso3::Identity();
      s.X_WV_start.translation() = p;
      s.X_WV_start.linear() = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
      if (const json* q = vehicle.find("arm_pose")) {
        reader.expect_array(*q, vehicle.at("arm_pose"));
        s.q_start.resize(static_cast<Eigen::Index>(q->size()));
        for (std::size_t i = 0; i < q->size(); ++i)
          s.q_start[static_cast<Eigen::Index>(i)] = reader.number((*q)[i], jsonio::element_path(vehicle.at("arm_pose"), i));
      }
    }
    if (const json* c = doc.find("current")) {
      Object current(reader, *c, "current", {"speed", "direction_deg", "gust_rms"});
      s.current.speed = current.number("speed", 0.0, 0.0, 5.0);
      s.current.direction_deg = current.number("direction_deg", 0.0, -360.0, 360.0);
      s.current.gust_rms = current.number("gust_rms", 0.0, 0.0, 1.0);
    }
    read_sensors(doc, s);
    s.hover_s = doc.number("hover_s", s.hover_s, 0.0, 600.0);
    read_operator(doc, s);
    read_thresholds(doc, s);
  }
  s.current.seed = s.seed;
  return s;
}

Scenario load_scenario(const std::string& name_or_file) {
  const std::string_view text = builtin_scenario_text(name_or_file);
  if (!text.empty()) {
    Scenario s = parse_scenario(text, name_or_file);
    s.source = name_or_file;
    return s;
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(name_or_file, ec)) {
    std::string names;
    for (const std::string& n : builtin_scenarios()) names += (names.empty() ? "" : ", ") + n;
    throw IoError(name_or_file + ": no such scenario file (built in: " + names + ")");
  }
  return parse_scenario(jsonio::read_text_file(name_or_file), name_or_file);
}

}  // namespace aimpath::rehearsal
