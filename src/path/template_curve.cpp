#include "aimpath/path/template_curve.hpp"

#include <muParser.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string_view>

#include "aimpath/core/error.hpp"
#include "aimpath/core/file_read.hpp"
#include "aimpath/core/quote.hpp"

namespace aimpath::path {
namespace {

// More samples than this is a typo in the step (1 µm over 10 m), not a plan.
constexpr double kMaxSamples = 1e7;

// A_1A_2 closer to vertical than this (horizontal run / length) cannot carry a template
// projected along z: every sample would land on the same spot.
constexpr double kMinHorizontalFraction = 1e-9;

// |m_z| below this: the plane is (nearly) vertical and a ray along z runs parallel to it.
constexpr double kMinPlaneNormalZ = 1e-9;


// Evaluates f at the given x values; rethrows muParser errors as InputError.
class ExpressionEvaluator {
 public:
  explicit ExpressionEvaluator(const std::string& expression) : expression_(expression) {
    try {
      parser_.DefineVar("x", &x_);
      parser_.SetExpr(expression);
    } catch (const mu::Parser::exception_type& e) {
      throw_input_error(e);
    }
  }

  double operator()(double x) {
    x_ = x;
    try {
      return parser_.Eval();
    } catch (const mu::Parser::exception_type& e) {
      throw_input_error(e);
    }
  }

 private:
  [[noreturn]] void throw_input_error(const mu::Parser::exception_type& e) const {
    std::ostringstream msg;
    msg << "template expression " << quote(expression_);
    // muParser reports the end of the expression as one or two past its last character.
    if (e.GetPos() >= 0) {
      msg << ": position "
          << std::min<std::size_t>(static_cast<std::size_t>(e.GetPos()), expression_.size());
    }
    msg << ": " << e.GetMsg();
    throw InputError(msg.str());
  }

  std::string expression_;
  double x_ = 0.0;
  mu::Parser parser_;
};

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && line[j] != ',' && line[j] != ';' && line[j] != ' ' &&
           line[j] != '\t')
      ++j;
    fields.push_back(line.substr(i, j - i));
    while (j < line.size() && (line[j] == ' ' || line[j] == '\t')) ++j;
    if (j < line.size() && (line[j] == ',' || line[j] == ';')) {
      ++j;
      // A separator at the end of the line leaves an empty last field.
      if (trim(line.substr(j)).empty()) fields.push_back({});
    }
    i = j;
  }
  return fields;
}

bool parse_double(std::string_view field, double& value) {
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  const auto* end = field.data() + field.size();
  const auto result = std::from_chars(field.data(), end, value);
  return result.ec == std::errc() && result.ptr == end && std::isfinite(value);
}

}  // namespace

void validate_template_expression(const std::string& expression) {
  ExpressionEvaluator f(expression);
  f(0.0);
}

TemplateCurve read_template_points(const std::filesystem::path& path) {
  std::istringstream in(read_file_bytes(path));
  TemplateCurve curve;
  curve.source = path.filename().string();
  const std::string name = shown_path(path);
  std::string line;
  std::size_t line_no = 0;
  bool seen_row = false;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view text = trim(line);
    if (text.empty() || text.front() == '#') continue;
    const auto fields = split_fields(text);
    double x = 0.0, y = 0.0;
    const bool x_ok = fields.size() >= 1 && parse_double(fields[0], x);
    const bool y_ok = fields.size() >= 2 && parse_double(fields[1], y);
    if (!seen_row) {
      seen_row = true;
      bool any_number = false;
      for (const auto f : fields) {
        double v;
        any_number = any_number || parse_double(f, v);
      }
      if (!any_number) continue;  // a header row such as "x,y"
    }
    if (fields.size() != 2) {
      throw InputError(name + ":" + std::to_string(line_no) +
                       ": expected 2 fields (x, y), found " + std::to_string(fields.size()));
    }
    if (!x_ok || !y_ok) {
      const std::string_view bad = x_ok ? fields[1] : fields[0];
      throw InputError(name + ":" + std::to_string(line_no) + ": " + (x_ok ? "y" : "x") +
                       ": expected a finite number, found " + quote(bad));
    }
    curve.points.emplace_back(x, y);
  }
  if (in.bad()) throw IoError(name + ": read error");
  if (curve.points.size() < 2) {
    throw InputError(name + ": expected at least 2 template points, found " +
                     std::to_string(curve.points.size()));
  }
  return curve;
}

std::vector<Vec2> sample_template(const TemplateCurve& curve, double length, double step) {
  if (!curve.expression.empty() && !curve.points.empty()) {
    throw InputError("template: give an expression or points, not both");
  }
  if (curve.expression.empty()) {
    const std::string where = curve.source.empty() ? "template points" : curve.source;
    if (curve.points.size() < 2) {
      throw InputError(where + ": expected at least 2 template points, found " +
                       std::to_string(curve.points.size()));
    }
    for (std::size_t j = 0; j < curve.points.size(); ++j) {
      if (!curve.points[j].allFinite()) {
        throw InputError(where + ": point " + std::to_string(j) + " is not finite");
      }
    }
    return curve.points;
  }
  if (!(step > 0.0) || !std::isfinite(step)) {
    throw InputError("template step: expected a positive length in metres, found " +
                     std::to_string(step));
  }
  if (!(length > 0.0) || !std::isfinite(length)) {
    throw InputError("template length: expected a positive length in metres, found " +
                     std::to_string(length));
  }
  if (length / step > kMaxSamples) {
    throw InputError("template step " + std::to_string(step) + " m over " +
                     std::to_string(length) + " m: too many samples");
  }
  ExpressionEvaluator f(curve.expression);
  // x_j = j·g rather than accumulating (Eq. 14 as a recurrence): same values, no drift.
  // A regular sample less than half a step before the end is replaced by the end, so
  // consecutive samples are between half a step and one and a half steps apart (a length
  // a hair over whole steps would otherwise leave a near-duplicate last point).
  std::vector<double> xs{0.0};
  for (std::size_t j = 1;; ++j) {
    const double x = static_cast<double>(j) * step;
    if (x > length - 0.5 * step) break;
    xs.push_back(x);
  }
  xs.push_back(length);
  std::vector<Vec2> samples;
  samples.reserve(xs.size());
  for (std::size_t j = 0; j < xs.size(); ++j) {
    const double y = f(xs[j]);
    if (!std::isfinite(y)) {
      std::ostringstream msg;
      msg.precision(17);
      msg << "template expression " << quote(curve.expression) << ": sample " << j
          << " (x = " << xs[j] << " m): f(x) is not finite";
      throw InputError(msg.str());
    }
    samples.emplace_back(xs[j], y);
  }
  return samples;
}

Mat3 template_rotation(const Vec3& a1_V, const Vec3& a2_V) {
  const Vec3 delta = a2_V - a1_V;
  const double length = delta.norm();
  const double horizontal = delta.head<2>().norm();
  if (!(length > 0.0) || !(horizontal > kMinHorizontalFraction * length)) {
    throw ProcessingError(
        "template: targets A_1 and A_2 coincide or lie on one vertical; a template "
        "projected along z needs a horizontal run between them");
  }
  const double alpha = std::atan2(delta.y(), delta.x());
  // atan2 rather than asin(−Δz/|Δ|): same angle, accurate near ±90°.
  const double phi = std::atan2(-delta.z(), horizontal);
  Mat3 rz, ry;
  rz << std::cos(alpha), -std::sin(alpha), 0.0,  //
      std::sin(alpha), std::cos(alpha), 0.0,     //
      0.0, 0.0, 1.0;
  ry << std::cos(phi), 0.0, std::sin(phi),  //
      0.0, 1.0, 0.0,                        //
      -std::sin(phi), 0.0, std::cos(phi);
  return rz * ry;
}

double default_template_length(const Vec3& a1_V, const Vec3& a2_V) {
  return (a2_V - a1_V).norm();
}

std::vector<Vec3> place_template(const std::vector<Vec2>& samples, const Vec3& a1_V,
                                 const Vec3& a2_V) {
  const Mat3 r = template_rotation(a1_V, a2_V);
  const Vec3 shift(a1_V.x(), a1_V.y(), 0.0);
  std::vector<Vec3> placed;
  placed.reserve(samples.size());
  for (const Vec2& b : samples) placed.push_back(r * Vec3(b.x(), b.y(), 0.0) + shift);
  return placed;
}

Vec3 project_onto_plane_along_z(const Plane& plane, const Vec3& p_V) {
  if (!(std::abs(plane.m.z()) > kMinPlaneNormalZ)) {
    throw ProcessingError("template: the plane is vertical; cannot project along z");
  }
  const double z = (plane.d - plane.m.x() * p_V.x() - plane.m.y() * p_V.y()) / plane.m.z();
  return {p_V.x(), p_V.y(), z};
}

namespace {

// Two consecutive projected points closer than this are one point (a segment's end and
// the next segment's start when f(length) = f(0)).
constexpr double kSamePoint = 1e-12;

// Rays start this far above the mesh's bounding box: any positive value works; a small
// one keeps origin + t·direction exact to a few ulps of the scene size.
constexpr double kRayStartAbove = 1.0;

std::string format_sample(int segment, std::size_t index, const Vec2& b) {
  std::ostringstream msg;
  msg << "segment " << segment + 1 << ": template point " << index << " (x = " << b.x()
      << " m, y = " << b.y() << " m)";
  return msg.str();
}

void check_targets(std::span<const Vec3> targets_V) {
  if (targets_V.size() < 2) {
    throw InputError("template: needs at least 2 targets (start A_1 and end A_2), got " +
                     std::to_string(targets_V.size()));
  }
  for (std::size_t i = 0; i < targets_V.size(); ++i) {
    if (!targets_V[i].allFinite()) {
      throw InputError("template: target " + std::to_string(i + 1) + " is not finite");
    }
  }
}

// Shared driver: project(b_placed, segment, index, b) appends a point or returns false.
template <typename Project>
TemplatePlan plan_template_impl(std::span<const Vec3> targets_V, const TemplateCurve& curve,
                                const TemplateOptions& options, Project&& project) {
  check_targets(targets_V);
  if (options.length && !(*options.length > 0.0 && std::isfinite(*options.length))) {
    throw InputError("template length: expected a positive length in metres, found " +
                     std::to_string(*options.length));
  }
  if (!curve.expression.empty()) validate_template_expression(curve.expression);
  // The size of the result before any of it is made (many targets, or a tiny step).
  if ((options.step > 0.0 && std::isfinite(options.step)) || curve.expression.empty()) {
    double estimate = 0.0;
    for (std::size_t i = 0; i + 1 < targets_V.size(); ++i) {
      const double length = options.length.value_or(default_template_length(targets_V[i], targets_V[i + 1]));
      estimate += curve.expression.empty() ? static_cast<double>(curve.points.size())
                                           : std::floor(length / options.step) + 2.0;
    }
    char what[128];
    std::snprintf(what, sizeof what, "template: %zu targets (%zu segments) at a step of %.3g m", targets_V.size(),
                  targets_V.size() - 1, options.step);
    check_point_count(estimate, what, "give fewer targets or a larger step");
  }
  TemplatePlan plan;
  plan.trajectory.mode = Mode::kTemplate;
  plan.trajectory.targets.assign(targets_V.begin(), targets_V.end());
  auto& points = plan.trajectory.points;
  for (std::size_t i = 0; i + 1 < targets_V.size(); ++i) {
    const int segment = static_cast<int>(i);
    const Vec3& a1 = targets_V[i];
    const Vec3& a2 = targets_V[i + 1];
    const double length = options.length.value_or(default_template_length(a1, a2));
    std::vector<Vec2> samples;
    std::vector<Vec3> placed;
    try {
      samples = sample_template(curve, length, options.step);
      placed = place_template(samples, a1, a2);
    } catch (const ProcessingError& e) {
      throw ProcessingError("segment " + std::to_string(i + 1) + ": " + e.what());
    }
    bool first_of_segment = true;
    for (std::size_t j = 0; j < placed.size(); ++j) {
      TrajectoryPoint point;
      if (!project(placed[j], point)) {
        if (!options.skip_off_surface) {
          throw ProcessingError(format_sample(segment, j, samples[j]) +
                                ": no surface below it along -z");
        }
        plan.skipped.push_back({segment, j, samples[j]});
        continue;
      }
      point.segment = segment;
      if (first_of_segment && !points.empty() && (points.back().p - point.p).norm() <= kSamePoint) {
        points.pop_back();
      }
      first_of_segment = false;
      points.push_back(point);
    }
  }
  if (points.size() < 2) {
    throw ProcessingError("template: " + std::to_string(points.size()) +
                          " point(s) on the surface; " + std::to_string(plan.skipped.size()) +
                          " template points found no surface below them");
  }
  complete_frames(plan.trajectory);
  return plan;
}

}  // namespace

TemplatePlan plan_template(const MeshSurface& surface, std::span<const Vec3> targets_V,
                           const TemplateCurve& curve, const TemplateOptions& options) {
  const double z_start = surface.bounds.max().z() + kRayStartAbove;
  std::uint32_t hint = 0;
  return plan_template_impl(targets_V, curve, options, [&](const Vec3& b_V, TrajectoryPoint& point) {
    raycast::Ray ray;
    ray.origin = Vec3(b_V.x(), b_V.y(), z_start);
    ray.direction = -Vec3::UnitZ();  // o of §5
    const auto hit = surface.bvh.first_hit(ray, &hint);
    if (!hit) return false;
    point.p = hit->point;
    point.a = -outward_normal(surface, *hit, options.orientation);
    point.triangle = hit->triangle;
    return true;
  });
}

TemplatePlan plan_template(const Plane& plane, std::span<const Vec3> targets_V,
                           const TemplateCurve& curve, const TemplateOptions& options) {
  return plan_template_impl(targets_V, curve, options, [&](const Vec3& b_V, TrajectoryPoint& point) {
    point.p = project_onto_plane_along_z(plane, b_V);
    point.a = plane.m;
    return true;
  });
}

}  // namespace aimpath::path
