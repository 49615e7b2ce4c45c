// Template trajectories (paper §5, Eq. 14–17): a curve designed in advance in the
// template plane (x from A_1 towards A_2, y to the left of travel), placed between two
// targets A_1, A_2 and projected along o = −z onto the surface.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "aimpath/core/types.hpp"
#include "aimpath/path/surface_model.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::path {

using Vec2 = Eigen::Vector2d;

/// A template curve: a muParser expression y = f(x) (x in metres from A_1), or a given
/// sequence of template points B_j (the paper's "sequence of points B_j"). Exactly one of
/// the two is set.
struct TemplateCurve {
  std::string expression;    // e.g. "0.05*sin(20*x)"; empty when points are given
  std::vector<Vec2> points;  // (x, y) in metres, used as given (step and length ignored)
  std::string source;        // where the points came from, for messages ("pattern.csv")

  static TemplateCurve from_expression(std::string expression) {
    TemplateCurve curve;
    curve.expression = std::move(expression);
    return curve;
  }
  static TemplateCurve from_points(std::vector<Vec2> points, std::string source = {}) {
    TemplateCurve curve;
    curve.points = std::move(points);
    curve.source = std::move(source);
    return curve;
  }
};

/// Checks that the expression parses and evaluates at x = 0. Throws InputError naming the
/// expression and the 0-based character position (its length for "ends too early"):
/// template expression "sin(x": position 5: Missing parenthesis.
void validate_template_expression(const std::string& expression);

/// Reads template points from a CSV file: one "x,y" row per point (metres; ',' ';' or
/// whitespace separated), an optional header row, '#' comments and blank lines skipped.
/// Throws IoError when the file cannot be read, InputError "file:line: ..." on a bad row
/// or when fewer than 2 points are given.
TemplateCurve read_template_points(const std::filesystem::path& path);

/// The template points B_j in the template plane (Eq. 14). Expression: x_1 = 0,
/// x_j = x_(j−1) + step, the last sample at exactly `length` (it replaces a regular one
/// less than half a step before it: consecutive x differ by 0.5–1.5 steps, or by
/// `length` when it is under half a step), y_j = f(x_j). Points: as
/// given. Throws InputError for step <= 0, length <= 0, a bad expression or f(x) not
/// finite (naming the sample and x).
std::vector<Vec2> sample_template(const TemplateCurve& curve, double length, double step);

/// The placement rotation R = Rz(α)·Ry(φ) of Eq. 16 with α the heading of A_1A_2 about +z
/// from +x and φ = asin(−Δz/|Δ|), the sign chosen so that R·x̂ = unit(A_2 − A_1) (the
/// paper's Ry(φ) turns +x towards −z for φ > 0). R·ŷ is horizontal, to the left of travel.
/// Throws ProcessingError when A_1 and A_2 coincide or lie on one vertical.
Mat3 template_rotation(const Vec3& a1_V, const Vec3& a2_V);

/// Default template length: the 3-D distance |A_1A_2|. With the rotation above, the
/// sample at x = |A_1A_2| lies exactly above (or below) A_2.
double default_template_length(const Vec3& a1_V, const Vec3& a2_V);

/// Eq. 15: B'_j = R·(x_j, y_j, 0) + (A_1x, A_1y, 0), R from template_rotation.
std::vector<Vec3> place_template(const std::vector<Vec2>& samples, const Vec3& a1_V,
                                 const Vec3& a2_V);

/// Projects placed points along −z onto the plane m·p = d (analytic Eq. 17): the point of
/// the plane with the same x, y. Throws ProcessingError when the plane is vertical
/// (|m_z| too small to project along z).
Vec3 project_onto_plane_along_z(const Plane& plane, const Vec3& p_V);

struct TemplateOptions {
  double step = 0.01;            // g (Eq. 14), metres along the template's x; expressions only
  std::optional<double> length;  // template length per segment; default |A_iA_(i+1)| (3-D)
  Orientation orientation = Orientation::kFace;  // on a mesh: a = −face or smooth normal
  // A sample whose vertical finds no surface: false = ProcessingError; true = left out and
  // listed in TemplatePlan::skipped.
  bool skip_off_surface = false;
};

/// A template sample that found no surface below (or above) it.
struct SkippedSample {
  int segment = 0;        // 0-based, between targets segment and segment + 1
  std::size_t index = 0;  // 0-based template sample index within the segment
  Vec2 b = Vec2::Zero();  // the template point (x, y)
};

struct TemplatePlan {
  Trajectory trajectory;               // mode kTemplate; targets as given
  std::vector<SkippedSample> skipped;  // empty unless skip_off_surface
};

/// Template trajectory on a mesh (Eq. 14–17): for every pair of neighbouring targets the
/// template is sampled, placed (Eq. 15–16) and each point projected along −z onto the
/// upper-most surface (ray cast down from above the bounding box, trying the previous
/// point's triangle first, §5). a = −outward normal (per orientation), n, o, s completed
/// by complete_frames; a point shared by two segments appears once, with the later one.
/// Throws InputError for fewer than 2 targets, non-finite targets or bad template input;
/// ProcessingError for vertically aligned targets and, unless skip_off_surface, for a
/// sample off the mesh ("segment 1: template point 12 (x = 0.12 m, y = 0.03 m): no surface
/// below it"), or when fewer than 2 points remain.
TemplatePlan plan_template(const MeshSurface& surface, std::span<const Vec3> targets_V,
                           const TemplateCurve& curve, const TemplateOptions& options = {});

/// As above on the plane m·p = d, projected analytically (a = m, no triangle). Throws as
/// above, and ProcessingError for a vertical plane.
TemplatePlan plan_template(const Plane& plane, std::span<const Vec3> targets_V,
                           const TemplateCurve& curve, const TemplateOptions& options = {});

}  // namespace aimpath::path
