#include "aimpath/path/trajectory_io.hpp"

#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "aimpath/core/atomic_file.hpp"
#include "aimpath/core/error.hpp"
#include "common/json_reader.hpp"

namespace aimpath::path {
namespace {

using OrderedJson = nlohmann::ordered_json;

constexpr const char* kFormat = "aimpath.trajectory/1";

// A stored a may carry rounding of a normalisation in another program; anything further
// off is not an approach direction.
constexpr double kUnitTolerance = 1e-6;

void require_finite(const Vec3& v, const char* what, std::size_t index) {
  if (!v.allFinite()) {
    throw ProcessingError("trajectory point " + std::to_string(index + 1) + ": " + what +
                          " is not finite");
  }
}

void check_writable(const Trajectory& trajectory) {
  for (std::size_t i = 0; i < trajectory.targets.size(); ++i) {
    if (!trajectory.targets[i].allFinite()) {
      throw ProcessingError("trajectory target " + std::to_string(i + 1) + " is not finite");
    }
  }
  for (std::size_t i = 0; i < trajectory.points.size(); ++i) {
    const TrajectoryPoint& pt = trajectory.points[i];
    require_finite(pt.p, "p", i);
    require_finite(pt.a, "a", i);
    require_finite(pt.n, "n", i);
    require_finite(pt.o, "o", i);
    if (!std::isfinite(pt.s)) require_finite(Vec3::Constant(pt.s), "s", i);
  }
}

OrderedJson vec_json(const Vec3& v) { return OrderedJson::array({v.x(), v.y(), v.z()}); }

// Shortest decimal that reads back to the same double.
void append_number(std::string& out, double v) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  out.append(buffer, result.ptr);
}

}  // namespace

std::string to_string(Orientation orientation) {
  switch (orientation) {
    case Orientation::kFace: return "face";
    case Orientation::kSmooth: return "smooth";
    case Orientation::kSurface: return "surface";
  }
  return "face";
}

std::optional<Orientation> orientation_from_string(std::string_view text) {
  if (text == "face") return Orientation::kFace;
  if (text == "smooth") return Orientation::kSmooth;
  if (text == "surface") return Orientation::kSurface;
  return std::nullopt;
}

std::string trajectory_to_json(const TrajectoryDocument& document) {
  const Trajectory& trajectory = document.trajectory;
  check_writable(trajectory);
  OrderedJson doc;
  doc["format"] = kFormat;
  doc["frame"] = "vehicle";
  doc["mode"] = to_string(trajectory.mode);
  OrderedJson surface;
  if (document.surface.kind == SurfaceRecord::Kind::kPlane) {
    surface["kind"] = "plane";
    surface["normal"] = vec_json(document.surface.plane.m);
    surface["d"] = document.surface.plane.d;
  } else {
    surface["kind"] = "mesh";
    surface["file"] = document.surface.file;
    surface["vertices"] = document.surface.vertices;
    surface["faces"] = document.surface.faces;
  }
  doc["surface"] = surface;
  doc["standoff"] = document.standoff;
  doc["orientation"] = to_string(document.orientation);
  OrderedJson targets = OrderedJson::array();
  for (const Vec3& t : trajectory.targets) targets.push_back(vec_json(t));
  doc["targets"] = targets;
  OrderedJson points = OrderedJson::array();
  for (const TrajectoryPoint& pt : trajectory.points) {
    OrderedJson j;
    j["p"] = vec_json(pt.p);
    j["a"] = vec_json(pt.a);
    j["n"] = vec_json(pt.n);
    j["o"] = vec_json(pt.o);
    j["s"] = pt.s;
    j["segment"] = pt.segment;
    j["triangle"] = pt.triangle ? OrderedJson(*pt.triangle) : OrderedJson(nullptr);
    j["bridge"] = pt.bridge;
    points.push_back(std::move(j));
  }
  doc["points"] = points;
  if (document.quality) {
    const QualityReport& q = *document.quality;
    OrderedJson quality;
    quality["max_distance_m"] = q.max_distance;
    quality["mean_distance_m"] = q.mean_distance;
    quality["max_angle_deg"] = q.max_angle_deg;
    quality["mean_angle_deg"] = q.mean_angle_deg;
    quality["distance_m"] = q.distance;
    quality["angle_rad"] = q.angle_rad;
    doc["quality"] = quality;
  }
  doc["warnings"] = document.warnings;
  // nlohmann writes doubles in the shortest form that round-trips; NaN would become null.
  return doc.dump(1) + "\n";
}

void write_trajectory_json(const std::filesystem::path& path,
                           const TrajectoryDocument& document) {
  const std::string text = trajectory_to_json(document);
  write_file_atomic(path, [&](std::ostream& out) { out << text; });
}

TrajectoryDocument parse_trajectory_json(std::string_view text, std::string_view name) {
  using jsonio::JsonReader;
  const JsonReader reader(name);
  const nlohmann::json doc = reader.parse(text);
  reader.expect_object(doc, "");
  reader.check_format(doc, kFormat, /*required=*/true);
  if (!doc.contains("frame")) reader.fail("", "missing \"frame\": expected \"vehicle\"");

  TrajectoryDocument out;
  Trajectory& trajectory = out.trajectory;
  const std::string mode = reader.string(reader.member(doc, "mode", ""), "mode");
  const auto parsed_mode = mode_from_string(mode);
  if (!parsed_mode) reader.fail("mode", "expected flat, transect or template, found \"" + mode + "\"");
  trajectory.mode = *parsed_mode;

  const auto& surface = reader.member(doc, "surface", "");
  reader.expect_object(surface, "surface");
  const std::string kind = reader.string(reader.member(surface, "kind", "surface"), "surface.kind");
  if (kind == "plane") {
    out.surface.kind = SurfaceRecord::Kind::kPlane;
    out.surface.plane.m = reader.vec3(reader.member(surface, "normal", "surface"), "surface.normal");
    out.surface.plane.d = reader.number(reader.member(surface, "d", "surface"), "surface.d");
  } else if (kind == "mesh") {
    out.surface.kind = SurfaceRecord::Kind::kMesh;
    out.surface.file = reader.string(reader.member(surface, "file", "surface"), "surface.file");
    out.surface.vertices = reader.index<std::size_t>(
        reader.member(surface, "vertices", "surface"), "surface.vertices");
    out.surface.faces =
        reader.index<std::size_t>(reader.member(surface, "faces", "surface"), "surface.faces");
  } else {
    reader.fail("surface.kind", "expected \"plane\" or \"mesh\", found \"" + kind + "\"");
  }

  if (doc.contains("standoff")) out.standoff = reader.number(doc["standoff"], "standoff");
  if (doc.contains("orientation")) {
    const std::string o = reader.string(doc["orientation"], "orientation");
    const auto parsed = orientation_from_string(o);
    if (!parsed) reader.fail("orientation", "expected \"face\", \"smooth\" or \"surface\", found \"" + o + "\"");
    out.orientation = *parsed;
  }

  const auto& targets = reader.member(doc, "targets", "");
  reader.expect_array(targets, "targets");
  for (std::size_t i = 0; i < targets.size(); ++i) {
    trajectory.targets.push_back(reader.position(targets[i], "targets[" + std::to_string(i) + "]"));
  }

  const auto& points = reader.member(doc, "points", "");
  reader.expect_array(points, "points");
  trajectory.points.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::string where = "points[" + std::to_string(i) + "]";
    const auto& j = points[i];
    reader.expect_object(j, where);
    TrajectoryPoint pt;
    pt.p = reader.position(reader.member(j, "p", where), where + ".p");
    pt.a = reader.vec3(reader.member(j, "a", where), where + ".a");
    pt.n = reader.vec3(reader.member(j, "n", where), where + ".n");
    pt.o = reader.vec3(reader.member(j, "o", where), where + ".o");
    if (std::abs(pt.a.norm() - 1.0) > kUnitTolerance) {
      reader.fail(where + ".a", "expected a unit vector, |a| = " + std::to_string(pt.a.norm()));
    }
    pt.s = reader.number(reader.member(j, "s", where), where + ".s");
    if (i > 0 && pt.s < trajectory.points.back().s) {
      reader.fail(where + ".s", "arc length decreases (" + std::to_string(pt.s) + " after " +
                                    std::to_string(trajectory.points.back().s) + ")");
    }
    pt.segment = reader.index<int>(reader.member(j, "segment", where), where + ".segment");
    const auto& triangle = reader.member(j, "triangle", where);
    if (!triangle.is_null()) pt.triangle = reader.index<std::uint32_t>(triangle, where + ".triangle");
    pt.bridge = reader.boolean(reader.member(j, "bridge", where), where + ".bridge");
    trajectory.points.push_back(pt);
  }

  if (doc.contains("quality") && !doc["quality"].is_null()) {
    const auto& q = doc["quality"];
    reader.expect_object(q, "quality");
    QualityReport report;
    report.max_distance = reader.number(reader.member(q, "max_distance_m", "quality"), "quality.max_distance_m");
    report.mean_distance = reader.number(reader.member(q, "mean_distance_m", "quality"), "quality.mean_distance_m");
    report.max_angle_deg = reader.number(reader.member(q, "max_angle_deg", "quality"), "quality.max_angle_deg");
    report.mean_angle_deg = reader.number(reader.member(q, "mean_angle_deg", "quality"), "quality.mean_angle_deg");
    for (const char* key : {"distance_m", "angle_rad"}) {
      const std::string where = std::string("quality.") + key;
      const auto& values = reader.member(q, key, "quality");
      reader.expect_array(values, where);
      auto& target = std::string_view(key) == "distance_m" ? report.distance : report.angle_rad;
      for (std::size_t i = 0; i < values.size(); ++i) {
        target.push_back(reader.number(values[i], where + "[" + std::to_string(i) + "]"));
      }
    }
    out.quality = std::move(report);
  }

  if (doc.contains("warnings")) {
    const auto& warnings = doc["warnings"];
    reader.expect_array(warnings, "warnings");
    for (std::size_t i = 0; i < warnings.size(); ++i) {
      out.warnings.push_back(reader.string(warnings[i], "warnings[" + std::to_string(i) + "]"));
    }
  }
  return out;
}

TrajectoryDocument read_trajectory_json(const std::filesystem::path& path) {
  return parse_trajectory_json(jsonio::read_text_file(path), shown_path(path));
}

std::string_view trajectory_csv_header() {
  return "px,py,pz,ax,ay,az,nx,ny,nz,ox,oy,oz,s,segment,triangle,bridge";
}

std::string trajectory_to_csv(const Trajectory& trajectory) {
  check_writable(trajectory);
  std::string out(trajectory_csv_header());
  out += '\n';
  for (const TrajectoryPoint& pt : trajectory.points) {
    for (const Vec3* v : {&pt.p, &pt.a, &pt.n, &pt.o}) {
      for (int k = 0; k < 3; ++k) {
        append_number(out, (*v)[k]);
        out += ',';
      }
    }
    append_number(out, pt.s);
    out += ',' + std::to_string(pt.segment) + ',';
    out += pt.triangle ? std::to_string(*pt.triangle) : std::string("-1");
    out += pt.bridge ? ",1\n" : ",0\n";
  }
  return out;
}

void write_trajectory_csv(const std::filesystem::path& path, const Trajectory& trajectory) {
  const std::string text = trajectory_to_csv(trajectory);
  write_file_atomic(path, [&](std::ostream& out) { out << text; });
}

}  // namespace aimpath::path
