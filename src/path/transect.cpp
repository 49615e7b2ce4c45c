// Transects (paper §4) by walking mesh adjacency along the vertical cutting plane.
//
// Signs: p(V) = r·(V − A_i) with r = A_iA_{i+1} × z left unnormalised (only signs and ratios
// are used), so a vertex on the plane gives exactly p = 0. Such a vertex is its own case:
// the crossing on an edge from it is the vertex itself, bit for bit (paper: T = V_kh).
// For adjacency it is counted on one chosen side (simulation of simplicity), so every
// triangle has 0 or 2 crossing edges and the walk through a vertex's fan emits the vertex
// once (consecutive equal points are merged).
#include "aimpath/path/transect.hpp"

#include <array>
#include <cmath>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "aimpath/core/error.hpp"
#include "aimpath/core/geometry.hpp"

namespace aimpath::path {
namespace {

// Faces whose outward normal has |z| below this are walls seen edge-on from above; the
// vertical visibility test cannot judge points on them (the probe ray grazes the wall).
constexpr double kWallNormalZ = 1e-3;

std::string format(const Vec3& v) {
  std::ostringstream out;
  out.precision(6);
  out << std::fixed << '(' << v.x() << ", " << v.y() << ", " << v.z() << ')';
  return out.str();
}

std::string format_length(double metres) {
  std::ostringstream out;
  out.precision(4);
  out << std::fixed << metres;
  return out.str();
}

// The cutting plane of one segment and the horizontal coordinate along its chord.
struct Section {
  Vec3 A, B;
  double cx = 0.0, cy = 0.0;  // horizontal chord A→B
  Vec3 u = Vec3::Zero();      // unit horizontal direction A→B
  double length = 0.0;        // horizontal |A B|

  // r·(V − A) with r = (cy, −cx, 0) = (B − A) × z, unnormalised.
  double p(const Vec3& v) const { return cy * (v.x() - A.x()) - cx * (v.y() - A.y()); }
  double lambda(const Vec3& v) const {
    return u.x() * (v.x() - A.x()) + u.y() * (v.y() - A.y());
  }
};

struct Crossing {
  int edge = -1;  // local edge of the face: vertex edge -> vertex (edge + 1) % 3
  Vec3 point = Vec3::Zero();
};

enum class GapKind { kBorder, kFold, kHidden };

struct Gap {
  GapKind kind;
  Vec3 point;  // last point on the surface before the interruption
};

class SegmentWalker {
 public:
  SegmentWalker(const MeshSurface& surface, const Section& section, int segment,
                const TransectOptions& options, double tolerance, double sample_step)
      : surface_(surface),
        section_(section),
        segment_(segment),
        options_(options),
        tol_(tolerance),
        sample_step_(sample_step) {}

  // Points from A (first) to B (last) of this segment.
  std::vector<TrajectoryPoint> run(const raycast::Hit& start, const raycast::Hit& end) {
    end_triangle_ = end.triangle;
    std::optional<Gap> gap = walk(section_.A, start.triangle, /*first=*/true);
    if (!gap && points_.empty()) {
      fail(section_.A, "no triangle at target " + std::to_string(segment_ + 1) +
                           " is crossed by the cutting plane towards target " +
                           std::to_string(segment_ + 2));
    }
    while (gap) {
      if (!options_.bridge_gaps) fail(gap->point, describe(gap->kind) + "; bridge_gaps joins it");
      gap = bridge_from(*gap, end);
    }
    return std::move(points_);
  }

 private:
  [[noreturn]] void fail(const Vec3& where, const std::string& what) const {
    throw ProcessingError("transect: segment " + std::to_string(segment_ + 1) +
                          ": surface interrupted at " + format(where) + ", " +
                          format_length(section_.lambda(where)) + " m from target " +
                          std::to_string(segment_ + 1) + " along the chord: " + what);
  }

  static std::string describe(GapKind kind) {
    switch (kind) {
      case GapKind::kBorder: return "the mesh ends (a hole or its border)";
      case GapKind::kFold: return "the upper surface folds under (a silhouette)";
      case GapKind::kHidden: return "the surface passes under another surface";
    }
    return "";
  }

  const Vec3& vertex(std::uint32_t f, int k) const {
    return surface_.mesh.vertices[surface_.mesh.faces[f][k]];
  }

  bool positive(double p, bool zero_positive) const {
    return zero_positive ? p >= 0.0 : p > 0.0;
  }

  // The crossing edges of face f: returns how many (0 or 2).
  int crossings(std::uint32_t f, bool zero_positive, std::array<Crossing, 2>& out) const {
    const Face& face = surface_.mesh.faces[f];
    std::array<double, 3> p;
    for (int k = 0; k < 3; ++k) p[k] = section_.p(surface_.mesh.vertices[face[k]]);
    int count = 0;
    for (int e = 0; e < 3; ++e) {
      const int k0 = e, k1 = (e + 1) % 3;
      if (positive(p[k0], zero_positive) == positive(p[k1], zero_positive)) continue;
      // Canonical order (lower vertex index first) so both faces sharing the edge would
      // compute the same point; a vertex on the plane is returned exactly.
      int a = k0, b = k1;
      if (face[b] < face[a]) std::swap(a, b);
      const Vec3& va = surface_.mesh.vertices[face[a]];
      const Vec3& vb = surface_.mesh.vertices[face[b]];
      Vec3 point;
      if (p[a] == 0.0) {
        point = va;
      } else if (p[b] == 0.0) {
        point = vb;
      } else {
        point = va + (p[a] / (p[a] - p[b])) * (vb - va);
      }
      if (count < 2) out[count] = {e, point};
      ++count;
    }
    return count == 2 ? 2 : 0;
  }

  double distance_to_face(const Vec3& q, std::uint32_t f) const {
    return (closest_point_on_triangle(q, vertex(f, 0), vertex(f, 1), vertex(f, 2)) - q)
        .norm();
  }

  bool wall(std::uint32_t f) const {
    return std::abs(surface_.face_normals[f].z()) < kWallNormalZ;
  }

  // Whether q (on face f) is hidden from above by another surface.
  bool hidden(const Vec3& q, std::uint32_t f) const {
    const std::optional<raycast::Hit> top = topmost_hit(surface_, q.x(), q.y());
    if (!top || top->triangle == f) return false;
    return top->point.z() > q.z() + tol_;
  }

  void emit(const Vec3& p, std::optional<std::uint32_t> triangle, bool bridge = false) {
    if (!points_.empty() && (points_.back().p - p).norm() <= tol_) {
      // the same place reached again (a vertex on the plane, a target on an edge): keep
      // one point, the later face (the one travelled next)
      if (triangle) points_.back().triangle = triangle;
      return;
    }
    TrajectoryPoint pt;
    pt.p = p;
    pt.segment = segment_;
    pt.triangle = triangle;
    pt.bridge = bridge;
    points_.push_back(pt);
  }

  void emit_end(std::uint32_t f) {
    if (points_.size() > 1 && (points_.back().p - section_.B).norm() <= tol_) points_.pop_back();
    TrajectoryPoint pt;
    pt.p = section_.B;
    pt.segment = segment_;
    pt.triangle = f;
    points_.push_back(pt);
  }

  bool contains_end(std::uint32_t f, double lambda_in, double lambda_out) const {
    if (f == end_triangle_) return true;
    const double lb = section_.lambda(section_.B);
    if (lb < std::min(lambda_in, lambda_out) - tol_ || lb > std::max(lambda_in, lambda_out) + tol_) {
      return false;
    }
    return distance_to_face(section_.B, f) <= tol_;
  }

  struct Start {
    std::uint32_t face = 0;
    bool zero_positive = true;
    Crossing exit;
    int entry_edge = -1;
  };

  // A face containing S whose section leaves S forwards (towards B); S's own triangle
  // first, then the faces around it that contain S too (S on an edge or a vertex).
  std::optional<Start> find_start(const Vec3& S, std::uint32_t triangle) const {
    std::vector<std::uint32_t> candidates{triangle};
    constexpr std::size_t kMaxFan = 64;
    for (std::size_t q = 0; q < candidates.size() && candidates.size() < kMaxFan; ++q) {
      for (int e = 0; e < 3; ++e) {
        const std::int32_t g = surface_.topology.neighbour[candidates[q]][e];
        if (g == surface::kNoFace) continue;
        const auto gf = static_cast<std::uint32_t>(g);
        bool seen = false;
        for (std::uint32_t c : candidates) seen = seen || c == gf;
        if (!seen && distance_to_face(S, gf) <= tol_) candidates.push_back(gf);
      }
    }
    const double ls = section_.lambda(S);
    std::optional<Start> best;
    double best_progress = tol_;
    for (bool zero_positive : {true, false}) {
      for (std::uint32_t f : candidates) {
        std::array<Crossing, 2> x;
        if (crossings(f, zero_positive, x) != 2) continue;
        const int fwd = section_.lambda(x[0].point) >= section_.lambda(x[1].point) ? 0 : 1;
        const double progress = section_.lambda(x[fwd].point) - ls;
        const bool ends_here = contains_end(f, ls, ls + progress);
        if (progress > best_progress || (ends_here && !best)) {
          best = Start{f, zero_positive, x[fwd], x[1 - fwd].edge};
          best_progress = std::max(progress, best_progress);
        }
      }
      if (best) return best;
    }
    return best;
  }

  // Walks from S on triangle `triangle` towards B. Returns the gap met, or nullopt when B
  // was reached. With first == true and no start face, emits nothing and returns nullopt.
  std::optional<Gap> walk(const Vec3& S, std::uint32_t triangle, bool first) {
    const std::optional<Start> start = find_start(S, triangle);
    if (!start) {
      if (first) return std::nullopt;
      return Gap{GapKind::kBorder, S};
    }
    std::uint32_t f = start->face;
    std::uint32_t previous = f;
    const bool zero_positive = start->zero_positive;
    emit(S, f);
    Vec3 entry = S;
    int entry_edge = start->entry_edge;
    const std::size_t max_steps = 2 * surface_.mesh.num_faces() + 8;
    for (std::size_t step = 0; step < max_steps; ++step) {
      std::array<Crossing, 2> x;
      Crossing exit;
      if (step == 0) {
        exit = start->exit;
      } else {
        if (crossings(f, zero_positive, x) != 2) return Gap{GapKind::kBorder, entry};
        exit = x[0].edge == entry_edge ? x[1] : x[0];
      }
      const double l_in = section_.lambda(entry);
      const double l_out = section_.lambda(exit.point);
      if (contains_end(f, l_in, l_out)) {
        emit_end(f);
        return std::nullopt;
      }
      if (l_out < l_in - tol_) {
        // f turns back under: the last point belongs to the face before it
        points_.back().triangle = previous;
        return Gap{GapKind::kFold, entry};
      }
      if (l_out > section_.length + tol_) {
        throw ProcessingError("transect: segment " + std::to_string(segment_ + 1) +
                              ": target " + std::to_string(segment_ + 2) +
                              " is not on the surface followed from target " +
                              std::to_string(segment_ + 1) + " (passed it at " +
                              format(exit.point) + ")");
      }
      const Vec3 mid = 0.5 * (entry + exit.point);
      if (!wall(f) && hidden(mid, f)) return hidden_gap(entry, mid, f);
      const std::int32_t g = surface_.topology.neighbour[f][exit.edge];
      if (g == surface::kNoFace) {
        if (!wall(f) && hidden(exit.point, f)) return hidden_gap(entry, exit.point, f);
        emit(exit.point, f);
        return Gap{GapKind::kBorder, exit.point};
      }
      const auto next = static_cast<std::uint32_t>(g);
      if (!wall(f) && !wall(next) && hidden(exit.point, next) && hidden(exit.point, f)) {
        return hidden_gap(entry, exit.point, f);
      }
      emit(exit.point, next);
      // the edge of `next` shared with f: same two vertices
      const Face& ff = surface_.mesh.faces[f];
      const std::uint32_t a = ff[exit.edge], b = ff[(exit.edge + 1) % 3];
      const Face& nf = surface_.mesh.faces[next];
      entry_edge = -1;
      for (int e = 0; e < 3; ++e) {
        const std::uint32_t c = nf[e], d = nf[(e + 1) % 3];
        if ((c == a && d == b) || (c == b && d == a)) entry_edge = e;
      }
      entry = exit.point;
      previous = f;
      f = next;
    }
    throw ProcessingError("transect: segment " + std::to_string(segment_ + 1) +
                          ": the walk along the section did not end (inconsistent mesh)");
  }

  void emit_bridge(const Vec3& from, const Vec3& to) {
    const double length = (to - from).norm();
    const int pieces = std::max(2, static_cast<int>(std::ceil(length / sample_step_)));
    for (int k = 1; k < pieces; ++k) {
      emit(from + (static_cast<double>(k) / pieces) * (to - from), std::nullopt, true);
    }
  }

  // The piece from `visible` to `covered` on face f goes under another surface: the last
  // visible point on it (bisection to the tolerance) ends the walk, emitted on f.
  Gap hidden_gap(const Vec3& visible, const Vec3& covered, std::uint32_t f) {
    Vec3 lo = visible, hi = covered;
    for (int k = 0; k < 64 && (hi - lo).norm() > tol_; ++k) {
      const Vec3 mid = 0.5 * (lo + hi);
      (hidden(mid, f) ? hi : lo) = mid;
    }
    emit(lo, f);
    return Gap{GapKind::kHidden, points_.back().p};
  }

  // Where the upper surface is at horizontal coordinate l and a walk can leave it
  // forwards: the start of the walk after a gap.
  std::optional<raycast::Hit> resume_at(double l) const {
    const Vec3 probe = section_.A + l * section_.u;
    std::optional<raycast::Hit> top = topmost_hit(surface_, probe.x(), probe.y());
    if (!top) return std::nullopt;
    // the probe is in the cutting plane by construction; keep its x, y exactly
    top->point = Vec3(probe.x(), probe.y(), top->point.z());
    if (!find_start(top->point, top->triangle)) return std::nullopt;
    return top;
  }

  // Finds where the upper surface resumes after gap: just beyond it (a fold or a surface
  // hiding the walked one ends exactly where the upper surface goes on), else at probes
  // every sample step along the chord, refined by bisection to the first one. Joins the
  // gap straight and walks on. Returns the next gap, or nullopt at B.
  std::optional<Gap> bridge_from(const Gap& gap, const raycast::Hit& end) {
    const double l_gap = section_.lambda(gap.point);
    // beyond the tolerance of every geometric test, well below any feature size
    const double just_beyond = 1e3 * tol_;
    double lo = l_gap;
    std::optional<raycast::Hit> found;
    double l = l_gap + just_beyond;
    for (int k = 0; l < section_.length - tol_; ++k) {
      if ((found = resume_at(l))) break;
      lo = l;
      l = l_gap + (k + 1) * sample_step_;
    }
    if (found) {
      double hi = l;
      for (int k = 0; k < 64 && hi - lo > tol_; ++k) {
        const double mid = 0.5 * (lo + hi);
        if (auto h = resume_at(mid)) {
          hi = mid;
          found = h;
        } else {
          lo = mid;
        }
      }
      emit_bridge(gap.point, found->point);
      // the resume point lies beyond the gap, so the next gap (if any) is further along
      return walk(found->point, found->triangle, false);
    }
    emit_bridge(gap.point, section_.B);
    emit_end(end.triangle);
    return std::nullopt;
  }

  const MeshSurface& surface_;
  const Section& section_;
  int segment_;
  const TransectOptions& options_;
  double tol_;
  double sample_step_;
  std::uint32_t end_triangle_ = 0;
  std::vector<TrajectoryPoint> points_;
};

// Of the mesh as measured: the same whatever part of it was smoothed (model_region).
double mean_edge_length(const MeshSurface& surface) {
  const std::vector<Vec3>& vertices =
      surface.measured_vertices.empty() ? surface.mesh.vertices : surface.measured_vertices;
  double sum = 0.0;
  for (const Face& f : surface.mesh.faces) {
    for (int e = 0; e < 3; ++e) {
      sum += (vertices[f[(e + 1) % 3]] - vertices[f[e]]).norm();
    }
  }
  return sum / (3.0 * static_cast<double>(surface.mesh.faces.size()));
}

// Approach from the face traversed after each point; bridges interpolate their ends.
void assign_approach(const MeshSurface& surface, Orientation orientation,
                     std::vector<TrajectoryPoint>& points) {
  for (auto& pt : points) {
    if (pt.triangle) pt.a = -outward_normal(surface, *pt.triangle, pt.p, orientation);
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i].triangle) continue;
    std::size_t lo = i, hi = i;
    while (lo > 0 && !points[lo].triangle) --lo;
    while (hi + 1 < points.size() && !points[hi].triangle) ++hi;
    const Vec3 a0 = points[lo].triangle ? points[lo].a : points[hi].a;
    const Vec3 a1 = points[hi].triangle ? points[hi].a : a0;
    const double span = (points[hi].p - points[lo].p).norm();
    const double w = span > 0.0 ? (points[i].p - points[lo].p).norm() / span : 0.5;
    const Vec3 blend = (1.0 - w) * a0 + w * a1;
    points[i].a = blend.norm() > 1e-6 ? Vec3(blend.normalized()) : a0;
  }
}

}  // namespace

Trajectory plan_transect(const MeshSurface& surface, std::span<const raycast::Hit> targets,
                         const TransectOptions& options) {
  if (targets.size() < 2) {
    throw InputError("transect: expected at least 2 targets, found " +
                     std::to_string(targets.size()));
  }
  for (std::size_t i = 0; i < targets.size(); ++i) {
    if (targets[i].triangle >= surface.mesh.num_faces()) {
      throw InputError("transect: target " + std::to_string(i + 1) + ": triangle " +
                       std::to_string(targets[i].triangle) + " out of range (" +
                       std::to_string(surface.mesh.num_faces()) + " faces)");
    }
    if (!targets[i].point.allFinite()) {
      throw InputError("transect: target " + std::to_string(i + 1) + " is not finite");
    }
  }
  if (!std::isfinite(options.bridge_sample_step) || options.bridge_sample_step < 0.0) {
    throw InputError("transect: bridge_sample_step must be >= 0 and finite, found " +
                     std::to_string(options.bridge_sample_step));
  }
  const double scale = std::max(1.0, surface.bounds.diagonal().norm());
  // Coordinates carry ~1e-16 relative error; 1e-9 of the mesh size separates rounding
  // from geometry (a micrometre on a kilometre scan).
  const double tolerance = 1e-9 * scale;
  const double sample_step =
      options.bridge_sample_step > 0.0 ? options.bridge_sample_step : mean_edge_length(surface);

  Trajectory trajectory;
  trajectory.mode = Mode::kTransect;
  for (const auto& t : targets) trajectory.targets.push_back(t.point);

  for (std::size_t i = 0; i + 1 < targets.size(); ++i) {
    Section section;
    section.A = targets[i].point;
    section.B = targets[i + 1].point;
    section.cx = section.B.x() - section.A.x();
    section.cy = section.B.y() - section.A.y();
    section.length = std::hypot(section.cx, section.cy);
    if (!(section.length > tolerance)) {
      throw ProcessingError("transect: segment " + std::to_string(i + 1) + ": targets " +
                            std::to_string(i + 1) + " and " + std::to_string(i + 2) +
                            " are vertically aligned: no vertical cutting plane");
    }
    section.u = Vec3(section.cx / section.length, section.cy / section.length, 0.0);
    SegmentWalker walker(surface, section, static_cast<int>(i), options, tolerance, sample_step);
    std::vector<TrajectoryPoint> points = walker.run(targets[i], targets[i + 1]);
    if (i + 2 < targets.size()) points.pop_back();  // A_{i+1} starts the next segment
    trajectory.points.insert(trajectory.points.end(), points.begin(), points.end());
    check_point_count(static_cast<double>(trajectory.points.size()),
                      "transect: segments 1 to " + std::to_string(i + 1) + " of " + std::to_string(targets.size() - 1),
                      "give fewer targets");
  }
  assign_approach(surface, options.orientation, trajectory.points);
  complete_frames(trajectory);
  return trajectory;
}

Trajectory plan_transect(const MeshSurface& surface, std::span<const Vec3> targets_V,
                         const TransectOptions& options) {
  // A point given to a micrometre of the surface counts as on it.
  constexpr double kOnSurface = 1e-6;
  std::vector<raycast::Hit> hits;
  hits.reserve(targets_V.size());
  for (std::size_t i = 0; i < targets_V.size(); ++i) {
    const Vec3& p = targets_V[i];
    if (!p.allFinite()) {
      throw InputError("transect: target " + std::to_string(i + 1) + " is not finite");
    }
    std::optional<raycast::Hit> hit = topmost_hit(surface, p.x(), p.y());
    if (!hit) {
      throw ProcessingError("transect: target " + std::to_string(i + 1) + ": not on the mesh (no surface at x = " +
                            std::to_string(p.x()) + ", y = " + std::to_string(p.y()) + ")");
    }
    if (std::abs(hit->point.z() - p.z()) > kOnSurface) {
      throw ProcessingError("transect: target " + std::to_string(i + 1) + ": not on the mesh: " +
                            format(p) + " is " + format_length(std::abs(hit->point.z() - p.z())) +
                            " m from the upper surface (z = " + std::to_string(hit->point.z()) + ")");
    }
    hit->point = Vec3(p.x(), p.y(), hit->point.z());
    hits.push_back(*hit);
  }
  return plan_transect(surface, std::span<const raycast::Hit>(hits), options);
}

}  // namespace aimpath::path
