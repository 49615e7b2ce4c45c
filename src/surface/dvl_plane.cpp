#include "aimpath/surface/dvl_plane.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <sstream>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::surface {
namespace {

// Unit directions whose cross product is below this are parallel (5.7e-8 degrees):
// parallel beams sample one line of the bottom, not a plane.
constexpr double kParallelSine = 1e-9;
// Bottom points closer than this fraction of the beam ranges are the same point.
constexpr double kSamePointRelative = 1e-9;
// Same criterion as the cloud fit: spread across the line below 1e-7 of its length
// (the eigenvalue ratio resolves no better than sqrt(eps)).
constexpr double kCollinearRatio = 1e-7;

[[noreturn]] void beam_error(std::size_t i, const std::string& what) {
  throw InputError("beams[" + std::to_string(i) + "]: " + what);
}

std::string vec_text(const Vec3& v) {
  std::ostringstream s;
  s << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return s.str();
}

}  // namespace

PlaneFit dvl_plane(const std::vector<DvlBeam>& beams, const DvlPlaneOptions& options) {
  const std::size_t n = beams.size();
  if (n < 3) throw InputError("beams: " + std::to_string(n) + " given, at least 3 needed");

  std::vector<Vec3> p_V(n);
  std::vector<Vec3> u_V(n);
  for (std::size_t i = 0; i < n; ++i) {
    const DvlBeam& b = beams[i];
    if (!b.origin_V.allFinite()) beam_error(i, "origin " + vec_text(b.origin_V) + " is not finite");
    if (!b.direction_V.allFinite()) beam_error(i, "direction " + vec_text(b.direction_V) + " is not finite");
    if (b.direction_V.squaredNorm() == 0.0) beam_error(i, "direction is the zero vector");
    if (std::isnan(b.range)) beam_error(i, "range missing (NaN)");
    if (!(b.range > 0.0) || !std::isfinite(b.range)) {
      std::ostringstream what;
      what << "range " << b.range << ", expected a finite value > 0 (metres)";
      beam_error(i, what.str());
    }
    u_V[i] = b.direction_V.stableNormalized();  // no overflow for huge components
    p_V[i] = b.origin_V + b.range * u_V[i];
  }
  for (std::size_t i = 1; i < n; ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      const double scale = std::max(beams[i].range, beams[j].range);
      if ((p_V[i] - p_V[j]).norm() <= kSamePointRelative * scale) {
        beam_error(i, "same bottom point as beams[" + std::to_string(j) + "] " + vec_text(p_V[i]));
      }
      if (u_V[i].cross(u_V[j]).norm() <= kParallelSine && u_V[i].dot(u_V[j]) > 0.0) {
        beam_error(i, "parallel to beams[" + std::to_string(j) + "] (direction " + vec_text(beams[i].direction_V) + ")");
      }
    }
  }

  // Recentred, as in fit_plane: vehicle-frame ranges are small, but the same code serves
  // beams given in a georeferenced frame.
  Vec3 centroid_V = Vec3::Zero();
  for (const Vec3& p : p_V) centroid_V += p;
  centroid_V /= static_cast<double>(n);
  Mat3 scatter = Mat3::Zero();
  for (const Vec3& p : p_V) scatter += (p - centroid_V) * (p - centroid_V).transpose();
  const Eigen::SelfAdjointEigenSolver<Mat3> eigen(scatter);
  const Vec3 lambda = eigen.eigenvalues().cwiseMax(0.0);
  if (!(lambda(2) > 0.0) || std::sqrt(lambda(1) / lambda(2)) < kCollinearRatio) {
    throw InputError("beams[0.." + std::to_string(n - 1) + "]: bottom points are collinear; no plane");
  }

  Vec3 normal;
  if (n == 3) {
    // The exact plane through the three points; the cross product is exact to rounding
    // where the eigenvector of a rank-2 scatter would be only as good as the solver.
    normal = (p_V[1] - p_V[0]).cross(p_V[2] - p_V[0]);
  } else {
    normal = eigen.eigenvectors().col(0);
  }

  PlaneFit fit;
  fit.plane = oriented_plane(normal, centroid_V);
  fit.centroid = centroid_V;
  fit.points = n;
  fit.inliers = n;
  fit.residuals.resize(n);
  double sum_r2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = fit.plane.signed_distance(p_V[i]);
    fit.residuals[i] = r;
    sum_r2 += r * r;
    fit.max_abs_residual = std::max(fit.max_abs_residual, std::abs(r));
  }
  fit.rms = std::sqrt(sum_r2 / static_cast<double>(n));
  fit.noise_sigma = n > 3 ? std::sqrt(sum_r2 / static_cast<double>(n - 3)) : 0.0;
  fit.inlier_threshold = fit.max_abs_residual;
  fit.flat = fit.rms <= options.flat_rms;
  return fit;
}

}  // namespace aimpath::surface
