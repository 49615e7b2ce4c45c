#include "aimpath/path/trajectory.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::path {
namespace {

// A unit a may carry rounding from normalisation and rotations; anything further off is
// a caller's bug (a zero or unnormalised normal) that would skew the whole tool frame.
constexpr double kUnitTolerance = 1e-6;

// Steps shorter than this (metres, after removing the component along a) carry no travel
// direction: repeated points or a step straight along the approach axis.
constexpr double kMinStep = 1e-12;

// Any unit vector orthogonal to unit a, for a trajectory with no travel direction at all.
Vec3 any_orthogonal(const Vec3& a) {
  const Vec3 helper = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return (helper - helper.dot(a) * a).normalized();
}

}  // namespace

void check_point_count(double points, std::string_view what, std::string_view advice) {
  if (points <= static_cast<double>(kMaxTrajectoryPoints)) return;
  char count[32];
  std::snprintf(count, sizeof count, "%.3g", points);
  throw InputError(std::string(what) + " gives " + count + " points, more than the " +
                   std::to_string(kMaxTrajectoryPoints) + " a trajectory may hold (" + std::string(advice) + ")");
}

std::string to_string(Mode mode) {
  switch (mode) {
    case Mode::kFlat: return "flat";
    case Mode::kTransect: return "transect";
    case Mode::kTemplate: return "template";
  }
  return "unknown";
}

std::optional<Mode> mode_from_string(std::string_view text) {
  if (text == "flat") return Mode::kFlat;
  if (text == "transect") return Mode::kTransect;
  if (text == "template") return Mode::kTemplate;
  return std::nullopt;
}

void complete_frames(Trajectory& trajectory, std::size_t first, std::size_t last) {
  auto& pts = trajectory.points;
  if (last > pts.size() || first > last) {
    throw InputError("complete_frames: range [" + std::to_string(first) + ", " +
                     std::to_string(last) + ") outside " + std::to_string(pts.size()) +
                     " points");
  }
  if (first == last) return;
  for (std::size_t i = first; i < last; ++i) {
    const double norm = pts[i].a.norm();
    if (!std::isfinite(norm) || std::abs(norm - 1.0) > kUnitTolerance) {
      throw ProcessingError("trajectory point " + std::to_string(i + 1) +
                            ": approach vector a is not unit (|a| = " + std::to_string(norm) +
                            ")");
    }
  }

  // n from the step to the next point; the last point of the range looks at the point
  // after the range if there is one, so a segment completed alone joins its successor.
  std::size_t first_valid = last;
  for (std::size_t i = first; i < last; ++i) {
    TrajectoryPoint& pt = pts[i];
    bool valid = false;
    if (i + 1 < pts.size()) {
      const Vec3 step = pts[i + 1].p - pt.p;
      const Vec3 tangential = step - step.dot(pt.a) * pt.a;
      const double length = tangential.norm();
      if (length > kMinStep) {
        pt.n = tangential / length;
        valid = true;
      }
    }
    if (valid) {
      if (first_valid == last) first_valid = i;
    } else if (first_valid != last) {
      // keep the previous direction, re-orthogonalised against this point's a
      const Vec3 prev = pts[i - 1].n;
      const Vec3 tangential = prev - prev.dot(pt.a) * pt.a;
      pt.n = tangential.norm() > kMinStep ? Vec3(tangential.normalized()) : any_orthogonal(pt.a);
    }
  }
  if (first_valid == last) {
    if (pts.size() > 1 && first == 0 && last == pts.size()) {
      throw ProcessingError("trajectory: all " + std::to_string(pts.size()) +
                            " points coincide: no direction of travel");
    }
    // a range with no travel of its own: inherit from the point before it, if any
    for (std::size_t i = first; i < last; ++i) {
      const Vec3 prev = i > 0 ? pts[i - 1].n : Vec3::Zero();
      const Vec3 tangential = prev - prev.dot(pts[i].a) * pts[i].a;
      pts[i].n = tangential.norm() > kMinStep ? Vec3(tangential.normalized())
                                              : any_orthogonal(pts[i].a);
    }
  } else {
    for (std::size_t i = first; i < first_valid; ++i) {
      const Vec3 next = pts[first_valid].n;
      const Vec3 tangential = next - next.dot(pts[i].a) * pts[i].a;
      pts[i].n = tangential.norm() > kMinStep ? Vec3(tangential.normalized())
                                              : any_orthogonal(pts[i].a);
    }
  }

  double s = first > 0 ? pts[first - 1].s + (pts[first].p - pts[first - 1].p).norm() : 0.0;
  for (std::size_t i = first; i < last; ++i) {
    if (i > first) s += (pts[i].p - pts[i - 1].p).norm();
    pts[i].s = s;
    pts[i].o = pts[i].a.cross(pts[i].n);
  }
}

void complete_frames(Trajectory& trajectory) {
  complete_frames(trajectory, 0, trajectory.points.size());
}

void apply_standoff(Trajectory& trajectory, double standoff) {
  if (!std::isfinite(standoff)) {
    throw InputError("standoff: expected a finite distance in metres, found " +
                     std::to_string(standoff));
  }
  auto& pts = trajectory.points;
  for (auto& pt : pts) pt.p -= standoff * pt.a;
  double s = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i > 0) s += (pts[i].p - pts[i - 1].p).norm();
    pts[i].s = s;
  }
}

}  // namespace aimpath::path
