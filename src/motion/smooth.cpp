#include "aimpath/motion/smooth.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::motion {
namespace {

// Points closer than this are one point (duplicates, zero-length segments).
constexpr double kMergeDistance = kMinTolerance;

// The most knots and fitting data points the refinement may make before it gives up.
constexpr std::size_t kMaxKnots = 200'000;
constexpr std::size_t kMaxFitPoints = 4'000'000;
// |a| must be 1 within this (the planner writes unit vectors to the last bit).
constexpr double kUnitTolerance = 1e-6;

bool finite(const Vec3& v) { return v.allFinite(); }

Vec3 any_perpendicular(const Vec3& a) {
  const Vec3 helper = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return (helper - helper.dot(a) * a).normalized();
}

double distance_to_segment(const Vec3& x, const Vec3& p0, const Vec3& p1) {
  const Vec3 d = p1 - p0;
  const double len2 = d.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((x - p0).dot(d) / len2, 0.0, 1.0) : 0.0;
  return (x - (p0 + t * d)).norm();
}

Vec3 point_at(const BSpline& s, double u) {
  Vec3 p;
  s.evaluate_into(u, 0, p.data());
  return p;
}

Eigen::MatrixXd rows_of(const std::vector<Vec3>& points) {
  Eigen::MatrixXd m(points.size(), 3);
  for (std::size_t i = 0; i < points.size(); ++i) m.row(i) = points[i].transpose();
  return m;
}

}  // namespace

Eigen::Quaterniond frame_quaternion(const Vec3& n, const Vec3& o, const Vec3& a) {
  (void)o;
  const Vec3 az = a.normalized();
  Vec3 nx = n - n.dot(az) * az;
  nx = nx.norm() > 1e-9 ? nx.normalized() : any_perpendicular(az);
  Mat3 R;
  R.col(0) = nx;
  R.col(1) = az.cross(nx);
  R.col(2) = az;
  return Eigen::Quaterniond(R).normalized();
}

PathPose SmoothPath::evaluate(double u) const {
  PathPose pose;
  Eigen::Quaterniond q;
  if (single) {
    pose.p = single_p;
    q = single_q;
  } else {
    double c[9];
    position.evaluate_into(u, 2, c);
    pose.p = Vec3(c[0], c[1], c[2]);
    pose.dp_du = Vec3(c[3], c[4], c[5]);
    pose.d2p_du2 = Vec3(c[6], c[7], c[8]);
    double an[6];
    orientation.evaluate_into(u, 0, an);
    const Vec3 a(an[0], an[1], an[2]), n_fit(an[3], an[4], an[5]);
    pose.a = a.norm() > 1e-9 ? Vec3(a.normalized()) : Vec3(-Vec3::UnitZ());
    Vec3 n = pose.dp_du - pose.dp_du.dot(pose.a) * pose.a;
    if (n.norm() <= 1e-9 * std::max(1.0, pose.dp_du.norm()) || n.norm() < 1e-12)
      n = n_fit - n_fit.dot(pose.a) * pose.a;
    pose.n = n.norm() > 1e-12 ? Vec3(n.normalized()) : any_perpendicular(pose.a);
    pose.o = pose.a.cross(pose.n);
    return pose;
  }
  const Mat3 R = q.toRotationMatrix();
  pose.a = R.col(2);
  Vec3 n = R.col(0) - R.col(0).dot(pose.a) * pose.a;
  pose.n = n.norm() > 1e-12 ? n.normalized() : any_perpendicular(pose.a);
  pose.o = pose.a.cross(pose.n);
  return pose;
}

SmoothPath smooth_path(const path::Trajectory& trajectory, const SmoothOptions& options) {
  if (!std::isfinite(options.tolerance) || options.tolerance <= 0.0)
    throw InputError("smoothing tolerance must be finite and > 0");
  if (options.tolerance < kMinTolerance) {
    std::ostringstream msg;
    msg << "smoothing tolerance " << options.tolerance << " m: below " << kMinTolerance
        << " m, finer than the path's coordinates are known";
    throw InputError(msg.str());
  }
  const auto& pts = trajectory.points;
  if (pts.empty()) throw InputError("trajectory has no points");
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!finite(pts[i].p) || !finite(pts[i].a) || !finite(pts[i].n))
      throw InputError("point " + std::to_string(i) + ": not finite");
    if (std::abs(pts[i].a.norm() - 1.0) > kUnitTolerance)
      throw InputError("point " + std::to_string(i) + ": a is not a unit vector");
  }

  // Distinct points and their orientations.
  std::vector<Vec3> P;
  std::vector<Eigen::Quaterniond> Q;
  for (const auto& pt : pts) {
    if (!P.empty() && (pt.p - P.back()).norm() < kMergeDistance) continue;
    P.push_back(pt.p);
    Eigen::Quaterniond q = frame_quaternion(pt.n, pt.o, pt.a);
    if (!Q.empty() && q.coeffs().dot(Q.back().coeffs()) < 0.0) q.coeffs() *= -1.0;
    Q.push_back(q);
  }
  SmoothPath out;
  out.tolerance = options.tolerance;
  out.points_used = P.size();
  out.duplicates_removed = pts.size() - P.size();
  if (P.size() == 1) {
    out.single = true;
    out.single_p = P[0];
    out.single_q = Q[0];
    return out;
  }

  const std::size_t N0 = P.size();
  std::vector<double> u0(N0, 0.0);
  for (std::size_t i = 1; i < N0; ++i) u0[i] = u0[i - 1] + (P[i] - P[i - 1]).norm();
  const double L = u0.back();

  // Initial knots: one span per ~8 points, at the points' parameters.
  std::vector<double> interior;
  const std::size_t spans0 = std::max<std::size_t>(1, (N0 - 1) / 8);
  for (std::size_t j = 1; j < spans0; ++j) interior.push_back(u0[(j * (N0 - 1)) / spans0]);

  std::vector<double> u = u0;  // fitting data: the points plus polyline subdivisions
  std::vector<Vec3> D = P;
  const double tol = options.tolerance;
  BSpline spline;
  bool ok = false;
  double max_dev = 0.0;
  for (int round = 0; round <= options.max_refinements; ++round) {
    const std::vector<double> knots = clamped_knots(0.0, L, interior);
    spline = fit_bspline(u, rows_of(D), knots);
    // Violations, as parameter values.
    std::vector<double> bad;
    max_dev = 0.0;
    for (std::size_t i = 0; i < D.size(); ++i) {
      const double e = (point_at(spline, u[i]) - D[i]).norm();
      max_dev = std::max(max_dev, e);
      if (e > tol) bad.push_back(u[i]);
      if (i + 1 == D.size()) break;
      for (double f : {0.25, 0.5, 0.75}) {
        const double uf = u[i] + f * (u[i + 1] - u[i]);
        const Vec3 c = point_at(spline, uf);
        const double ef = distance_to_segment(c, D[i], D[i + 1]);
        max_dev = std::max(max_dev, ef);
        if (ef > tol) bad.push_back(uf);
      }
    }
    if (bad.empty()) {
      ok = true;
      break;
    }
    if (round == options.max_refinements) break;
    // Each round may double the spans and the fitting data: bound them, so that a bound
    // that cannot be met (coordinates too large for the tolerance) fails instead of
    // growing for 60 rounds.
    if (knots.size() > kMaxKnots || D.size() > kMaxFitPoints) {
      std::ostringstream msg;
      msg << "smoothing: cannot keep the spline within " << tol * 1e3 << " mm of the path with " << kMaxKnots
          << " knots (deviation " << max_dev * 1e3 << " mm after " << round << " refinements)";
      throw ProcessingError(msg.str());
    }
    // Mark the knot spans holding a violation; split each at its middle.
    const std::vector<double>& k = knots;
    std::vector<char> marked(k.size(), 0);
    for (double ub : bad) {
      auto it = std::upper_bound(k.begin() + 3, k.end() - 4, ub);
      std::size_t s = static_cast<std::size_t>(it - k.begin()) - 1;
      marked[s] = 1;
    }
    std::vector<double> new_interior;
    std::vector<std::pair<double, double>> thin;  // spans with too few data points
    for (std::size_t s = 3; s + 4 < k.size(); ++s) {
      if (s > 3) new_interior.push_back(k[s]);
      if (!marked[s]) continue;
      const double lo = k[s], hi = k[s + 1];
      if (hi - lo < 1e-9) continue;
      new_interior.push_back(0.5 * (lo + hi));
      const auto first = std::lower_bound(u.begin(), u.end(), lo);
      const auto last = std::upper_bound(u.begin(), u.end(), hi);
      if (last - first < 8) thin.emplace_back(lo, hi);
    }
    std::sort(new_interior.begin(), new_interior.end());
    new_interior.erase(std::unique(new_interior.begin(), new_interior.end()), new_interior.end());
    interior = new_interior;
    if (!thin.empty()) {
      // Subdivide the polyline segments that overlap a thin span (new points on the polyline).
      std::vector<double> u2;
      std::vector<Vec3> D2;
      u2.reserve(u.size() * 2);
      D2.reserve(u.size() * 2);
      std::size_t t = 0;
      for (std::size_t i = 0; i < u.size(); ++i) {
        u2.push_back(u[i]);
        D2.push_back(D[i]);
        if (i + 1 == u.size()) break;
        while (t < thin.size() && thin[t].second < u[i]) ++t;
        const bool overlaps = t < thin.size() && thin[t].first <= u[i + 1] && thin[t].second >= u[i];
        if (overlaps && u[i + 1] - u[i] > 1e-7) {
          for (int m = 1; m <= 3; ++m) {
            const double f = m / 4.0;
            u2.push_back(u[i] + f * (u[i + 1] - u[i]));
            D2.push_back(D[i] + f * (D[i + 1] - D[i]));
          }
        }
      }
      u.swap(u2);
      D.swap(D2);
    }
  }
  if (!ok) {
    std::ostringstream msg;
    msg << "smoothing: cannot keep the spline within " << tol * 1e3 << " mm of the path after "
        << options.max_refinements << " refinements (deviation " << max_dev * 1e3 << " mm)";
    throw ProcessingError(msg.str());
  }
  out.position = spline;
  out.max_deviation = max_dev;

  Eigen::MatrixXd odata(N0, 6);
  for (std::size_t i = 0; i < N0; ++i) {
    const Mat3 R = Q[i].toRotationMatrix();
    odata.row(i) << R(0, 2), R(1, 2), R(2, 2), R(0, 0), R(1, 0), R(2, 0);
  }
  out.orientation = fit_bspline(u0, odata, spline.knots);
  double max_angle = 0.0;
  for (std::size_t i = 0; i < N0; ++i) {
    const Vec3 a_fit = out.evaluate(u0[i]).a;
    const Vec3 a_in = Q[i].toRotationMatrix().col(2);
    max_angle = std::max(max_angle, std::acos(std::clamp(a_fit.dot(a_in), -1.0, 1.0)));
  }
  out.max_approach_deviation = max_angle;
  return out;
}

}  // namespace aimpath::motion
