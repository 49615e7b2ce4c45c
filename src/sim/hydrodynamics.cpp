#include "aimpath/sim/hydrodynamics.hpp"

#include <cmath>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::sim {
namespace {

// Lamb's coefficient for semi-axis `first` of the ellipsoid (a, b, c):
// abc ∫0^∞ dλ / ((first² + λ) Δ(λ)), Δ = sqrt((a²+λ)(b²+λ)(c²+λ)). With
// λ = L (1/(1-t)² - 1), L the largest squared semi-axis, the integrand on t ∈ [0, 1) is
// smooth and vanishes like (1-t)² at t = 1, so composite Simpson converges fast.
double lamb_coefficient(double first, double a, double b, double c) {
  const double a2 = a * a, b2 = b * b, c2 = c * c, f2 = first * first;
  const double L = std::max({a2, b2, c2});
  auto integrand = [&](double t) {
    if (t >= 1.0) return 0.0;
    const double u = 1.0 - t;
    const double lambda = L * (1.0 / (u * u) - 1.0);
    const double dlambda = 2.0 * L / (u * u * u);
    const double delta = std::sqrt((a2 + lambda) * (b2 + lambda) * (c2 + lambda));
    return dlambda / ((f2 + lambda) * delta);
  };
  constexpr int kIntervals = 4000;  // even; the result is exact to ~1e-13 (tested: α0+β0+γ0 = 2)
  const double h = 1.0 / kIntervals;
  double sum = integrand(0.0) + integrand(1.0);
  for (int i = 1; i < kIntervals; ++i) sum += integrand(i * h) * (i % 2 == 1 ? 4.0 : 2.0);
  return a * b * c * sum * h / 3.0;
}

// Added moment of inertia about the axis normal to semi-axes p, q with Lamb coefficients
// cp, cq (Lamb 1932): (1/5)(p²-q²)²(cq-cp) / (2(p²-q²) + (p²+q²)(cp-cq)) per unit fluid mass.
double rotational_factor(double p, double q, double cp, double cq) {
  const double p2 = p * p, q2 = q * q;
  if (std::abs(p2 - q2) <= 1e-12 * (p2 + q2)) return 0.0;  // a body of revolution about this axis
  return 0.2 * (p2 - q2) * (p2 - q2) * (cq - cp) / (2.0 * (p2 - q2) + (p2 + q2) * (cp - cq));
}

void require_positive(double v, const char* what) {
  if (!std::isfinite(v) || !(v > 0.0))
    throw InputError(std::string("vehicle hydrodynamics: ") + what + " must be finite and > 0, found " +
                     std::to_string(v));
}

}  // namespace

Vec6 ellipsoid_added_mass(double a, double b, double c, double rho) {
  const double alpha = lamb_coefficient(a, a, b, c);
  const double beta = lamb_coefficient(b, a, b, c);
  const double gamma = lamb_coefficient(c, a, b, c);
  const double m_fluid = rho * 4.0 / 3.0 * M_PI * a * b * c;
  Vec6 m;
  m << alpha / (2.0 - alpha), beta / (2.0 - beta), gamma / (2.0 - gamma),  //
      rotational_factor(b, c, beta, gamma), rotational_factor(c, a, gamma, alpha),
      rotational_factor(a, b, alpha, beta);
  return m * m_fluid;
}

HydroCoefficients vehicle_coefficients(const VehicleShape& s, double displaced_volume, double rho) {
  require_positive(s.length, "length");
  require_positive(s.width, "width");
  require_positive(s.height, "height");
  require_positive(s.drag_coefficient, "drag coefficient");
  require_positive(s.linear_crossover_speed, "linear crossover speed");
  require_positive(displaced_volume, "displaced volume");
  require_positive(rho, "water density");
  const double L = s.length, W = s.width, H = s.height;
  const double k = 0.5 * rho * s.drag_coefficient;
  HydroCoefficients c;
  // Translation: ½ρ C_D A with the face normal to the motion.
  // Rotation: each face pair as strips of ½ρ C_D (width) |ω r| ω r dr at lever r, integrated
  // over the face: ∫_{-h}^{h} |r| r² dr = h⁴/2 = (2h)⁴/32.
  c.quadratic_damping << k * W * H, k * L * H, k * L * W,  //
      k * L * (std::pow(H, 4) + std::pow(W, 4)) / 32.0,   //
      k * W * (std::pow(H, 4) + std::pow(L, 4)) / 32.0,   //
      k * H * (std::pow(W, 4) + std::pow(L, 4)) / 32.0;
  // Linear damping: equal to the quadratic term at the crossover speed u_c (translation) and
  // at the rotation rate that moves the outermost edge at u_c (rotation).
  const double uc = s.linear_crossover_speed;
  const Vec3 reach(std::max(H, W) / 2.0, std::max(H, L) / 2.0, std::max(W, L) / 2.0);
  for (int i = 0; i < 3; ++i) c.linear_damping[i] = c.quadratic_damping[i] * uc;
  for (int i = 0; i < 3; ++i) c.linear_damping[3 + i] = c.quadratic_damping[3 + i] * uc / reach[i];
  // Added mass: the ellipsoid with the box's proportions holding the displaced volume (the
  // solid parts of an open frame: buoyancy foam, housings), not the whole envelope.
  const double envelope = 4.0 / 3.0 * M_PI * (L / 2) * (W / 2) * (H / 2);
  const double scale = std::cbrt(displaced_volume / envelope);
  c.added_mass = ellipsoid_added_mass(scale * L / 2, scale * W / 2, scale * H / 2, rho);
  return c;
}

Vec6 damping_wrench(const HydroCoefficients& c, const Vec6& nu_r) {
  return -(c.linear_damping.array() + c.quadratic_damping.array() * nu_r.array().abs()) * nu_r.array();
}

Vec6 added_mass_coriolis_wrench(const HydroCoefficients& c, const Vec6& nu_r) {
  const Vec6 a = c.added_mass.cwiseProduct(nu_r);
  const Vec3 v = nu_r.head<3>(), w = nu_r.tail<3>(), a1 = a.head<3>(), a2 = a.tail<3>();
  Vec6 out;
  out.head<3>() = -w.cross(a1);
  out.tail<3>() = -(v.cross(a1) + w.cross(a2));
  return out;
}

Vec6 restoring_wrench(double weight, double buoyancy, const Vec3& r_G, const Vec3& r_B, const Mat3& R_WB) {
  const Vec3 f_g = R_WB.transpose() * Vec3(0, 0, -weight);
  const Vec3 f_b = R_WB.transpose() * Vec3(0, 0, buoyancy);
  Vec6 out;
  out.head<3>() = f_g + f_b;
  out.tail<3>() = r_G.cross(f_g) + r_B.cross(f_b);
  return out;
}

double LinkHydro::volume() const { return M_PI * diameter * diameter / 4.0 * length(); }

Vec6 link_drag_wrench(const LinkHydro& link, const Vec6& nu_r, double rho) {
  Vec6 out = Vec6::Zero();
  const double length = link.length();
  if (!(length > 0.0) || link.strips < 1) return out;
  const Vec3 e = (link.p1 - link.p0) / length;
  const Vec3 v = nu_r.head<3>(), w = nu_r.tail<3>();
  const double ds = length / link.strips;
  const double k = 0.5 * rho * link.drag_coefficient * link.diameter * ds;
  for (int i = 0; i < link.strips; ++i) {
    const Vec3 p = link.p0 + (i + 0.5) * ds * e;
    const Vec3 vp = v + w.cross(p);
    const Vec3 vn = vp - vp.dot(e) * e;
    const Vec3 f = -k * vn.norm() * vn;
    out.head<3>() += f;
    out.tail<3>() += p.cross(f);
  }
  return out;
}

}  // namespace aimpath::sim
