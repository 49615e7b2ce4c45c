#include "aimpath/collision/checker.hpp"

#include <Eigen/Geometry>

#include <cmath>

#include "aimpath/collision/self_collision.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "checker_impl.hpp"

namespace aimpath::collision {
namespace {

using Bvh = fcl::BVHModel<fcl::OBBRSSd>;

std::shared_ptr<fcl::CollisionGeometryd> make_bvh(const TriangleMesh& mesh, const Vec3& scale,
                                                  const std::string& what) {
  if (mesh.faces.empty()) throw InputError(what + ": the mesh has no faces");
  std::vector<fcl::Vector3d> vertices;
  vertices.reserve(mesh.vertices.size());
  for (const Vec3& v : mesh.vertices) vertices.push_back(v.cwiseProduct(scale));
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(mesh.faces.size());
  for (const Face& f : mesh.faces) {
    if (f[0] >= vertices.size() || f[1] >= vertices.size() || f[2] >= vertices.size())
      throw InputError(what + ": a face index is out of range");
    triangles.emplace_back(f[0], f[1], f[2]);
  }
  auto bvh = std::make_shared<Bvh>();
  bvh->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size()));
  bvh->addSubModel(vertices, triangles);
  bvh->endModel();
  bvh->computeLocalAABB();
  return bvh;
}

// The farthest a point of the shape lies from its own origin.
double bounding_radius(const arm::CollisionShape& shape, const TriangleMesh* mesh) {
  switch (shape.type) {
    case arm::CollisionShape::Type::kBox:
      return 0.5 * shape.size.norm();
    case arm::CollisionShape::Type::kCylinder:
      return std::hypot(shape.size.x(), 0.5 * shape.size.y());
    case arm::CollisionShape::Type::kSphere:
      return shape.size.x();
    case arm::CollisionShape::Type::kMesh: {
      double r = 0.0;
      for (const Vec3& v : mesh->vertices) r = std::max(r, v.cwiseProduct(shape.size).norm());
      return r;
    }
  }
  return 0.0;
}

// FCL's distance of two geometries. FCL leaves min_distance implementation-defined for a
// penetrating pair (−1, or a denormal seen for a sphere into a mesh): a small or negative
// distance is confirmed by a collision query, and a collision is 0.
// With both = true, the smaller of the distances FCL's two GJK solvers (libccd's and its own)
// find: on pairs of cylinders each alone returns a distance too large at times (libccd up to
// 1.3 mm, FCL's own up to 10 mm, in 3000 random pairs against a brute-force bound; the
// smaller of the two at most 1e-5 m), and a distance too large is a collision missed.
double fcl_distance(const fcl::CollisionGeometryd* a, const fcl::Transform3d& X_a, const fcl::CollisionGeometryd* b,
                    const fcl::Transform3d& X_b, bool both = false) {
  fcl::DistanceRequestd request;
  fcl::DistanceResultd result;
  fcl::distance(a, X_a, b, X_b, request, result);
  double d = result.min_distance;
  if (both && d >= 1e-6) {
    request.gjk_solver_type = fcl::GST_INDEP;
    fcl::DistanceResultd other;
    fcl::distance(a, X_a, b, X_b, request, other);
    d = std::min(d, other.min_distance);
  }
  if (d >= 1e-6) return d;
  fcl::CollisionRequestd creq;
  fcl::CollisionResultd cres;
  fcl::collide(a, X_a, b, X_b, creq, cres);
  return cres.isCollision() || !(d > 0.0) ? 0.0 : d;
}

}  // namespace

const char* obstacle_name(int o) { return o == Checker::Impl::kHull ? "hull" : "surface"; }

Box paper_hull() {
  Box box;
  box.size = Vec3(1.2, 0.9, 1.5);
  return box;
}

bool Checker::Impl::checks(std::size_t s, int o, Phase phase) const {
  if (!present(o)) return false;
  const arm::CollisionShape& shape = model.collision[s];
  if (o == kHull) return shape.body >= 0;
  return !(shape.tool && phase != Phase::kTransit);
}

void Checker::Impl::body_frames(const Eigen::VectorXd& q, std::vector<Iso3>& frames) const {
  frames.resize(model.dof() + 1);
  Iso3 X = X_VB;
  frames[0] = X;
  for (std::size_t i = 0; i < model.dof(); ++i) {
    const arm::ArmJoint& j = model.joints[i];
    X = X * j.X_PJ;
    if (j.type == arm::ArmJoint::Type::kRevolute) {
      X.rotate(Eigen::AngleAxisd(q[static_cast<Eigen::Index>(i)], j.axis_J));
    } else {
      X.translate(j.axis_J * q[static_cast<Eigen::Index>(i)]);
    }
    frames[i + 1] = X;
  }
}

Iso3 Checker::Impl::shape_pose(std::size_t s, const std::vector<Iso3>& frames) const {
  const arm::CollisionShape& shape = model.collision[s];
  return frames[static_cast<std::size_t>(shape.body + 1)] * shape.X_FS;
}

double Checker::Impl::distance(std::size_t s, const Iso3& X_VS, int o, double cap) const {
  const Shape& shape = shapes[s];
  const fcl::Transform3d X(X_VS.matrix());
  if (o == kSurface) {
    const Vec3 a = X_VS * shape.a_S, b = X_VS * shape.b_S;
    const arm::CollisionShape::Type type = model.collision[s].type;
    // A box or a cylinder: its capsule prunes, and the triangles it leaves open are measured
    // against the shape itself (GJK), so a short, wide cylinder is not taken for the capsule
    // reaching its radius beyond each end face. A sphere is its capsule; a mesh keeps its
    // bounding sphere.
    if (type != arm::CollisionShape::Type::kBox && type != arm::CollisionShape::Type::kCylinder)
      return surface->distance(a, b, shape.radius, cap);
    // The shape lies in the slab along each of its axes it has an extent on: the cylinder's
    // axis, the box's three.
    detail::CapsuleBvh::Slab slabs[3];
    std::size_t n_slabs = 0;
    const Vec3 centre = X_VS.translation();
    const Vec3 half = 0.5 * model.collision[s].size;
    for (int k = 0; k < 3; ++k) {
      if (type == arm::CollisionShape::Type::kCylinder && k != 2) continue;
      const Vec3 u = X_VS.linear().col(k);
      slabs[n_slabs++] = {u, u.dot(centre), type == arm::CollisionShape::Type::kCylinder ? half.y() : half[k]};
    }
    const fcl::detail::GJKSolver_libccd<double> solver;
    const auto exact = [&](const Vec3& p, const Vec3& q, const Vec3& r) {
      double d = 0.0;
      const bool apart = type == arm::CollisionShape::Type::kBox
                             ? solver.shapeTriangleDistance(static_cast<const fcl::Boxd&>(*shape.geometry), X, p, q, r, &d)
                             : solver.shapeTriangleDistance(static_cast<const fcl::Cylinderd&>(*shape.geometry), X, p, q,
                                                            r, &d);
      return apart && d > 0.0 ? d : 0.0;
    };
    return surface->distance(a, b, shape.radius, cap, std::span(slabs, n_slabs), exact);
  }
  return fcl_distance(shape.geometry.get(), X, hull.get(), X_V_hull);
}

double Checker::Impl::self_distance(std::size_t a, const Iso3& X_VA, std::size_t b, const Iso3& X_VB) const {
  return fcl_distance(shapes[a].geometry.get(), fcl::Transform3d(X_VA.matrix()), shapes[b].geometry.get(),
                      fcl::Transform3d(X_VB.matrix()), true);
}

double Checker::Impl::shape_motion(std::size_t s, const Eigen::VectorXd& q_a, const Eigen::VectorXd& q_b) const {
  const std::vector<double>& w = shapes[s].weight;
  double m = 0.0;
  for (std::size_t j = 0; j < w.size(); ++j) m += w[j] * std::abs(q_b[static_cast<Eigen::Index>(j)] - q_a[static_cast<Eigen::Index>(j)]);
  return m;
}

double Checker::Impl::self_lower_bound(std::size_t a, const Iso3& X_VA, std::size_t b, const Iso3& X_VB) const {
  const Shape& A = shapes[a];
  const Shape& B = shapes[b];
  const double d = std::sqrt(detail::segment_segment_sq(X_VA * A.a_S, X_VA * A.b_S, X_VB * B.a_S, X_VB * B.b_S));
  return std::max(0.0, d - A.radius - B.radius);
}

double Checker::Impl::relative_motion(std::size_t a, std::size_t b, const Eigen::VectorXd& q_a,
                                      const Eigen::VectorXd& q_b) const {
  // Joints up to the inner shape's body move both together, rigidly: their distance does not
  // change. The joints after it move the outer one relative to it.
  if (model.collision[a].body > model.collision[b].body) std::swap(a, b);
  const std::vector<double>& w = shapes[b].weight;
  double m = 0.0;
  for (std::size_t j = static_cast<std::size_t>(model.collision[a].body + 1); j < w.size(); ++j)
    m += w[j] * std::abs(q_b[static_cast<Eigen::Index>(j)] - q_a[static_cast<Eigen::Index>(j)]);
  return m;
}

bool Checker::Impl::clear(const Eigen::VectorXd& q, Phase phase) const {
  std::vector<Iso3> frames;
  body_frames(q, frames);
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    const Iso3 X_VS = shape_pose(s, frames);
    for (int o = 0; o < 2; ++o)
      if (checks(s, o, phase) && distance(s, X_VS, o, clearance) < clearance) return false;
  }
  for (const auto& [a, b] : self_pairs) {
    const Iso3 X_VA = shape_pose(a, frames), X_VB = shape_pose(b, frames);
    if (self_lower_bound(a, X_VA, b, X_VB) < self_clearance && self_distance(a, X_VA, b, X_VB) < self_clearance)
      return false;
  }
  return true;
}

Checker::Checker(const arm::ArmModel& model, const Iso3& X_VB, const Obstacles& obstacles)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.model = model;
  m.X_VB = X_VB;
  if (!std::isfinite(obstacles.clearance) || obstacles.clearance < 0.0)
    throw InputError("clearance: must be finite and >= 0, got " + std::to_string(obstacles.clearance));
  m.clearance = obstacles.clearance;
  if (!std::isfinite(obstacles.self_clearance) || !(obstacles.self_clearance > 0.0))
    throw InputError("self clearance: must be finite and > 0, got " + std::to_string(obstacles.self_clearance));
  m.self_clearance = obstacles.self_clearance;

  const std::size_t n = model.dof();
  for (const arm::CollisionShape& shape : model.collision) {
    Impl::Shape out;
    const std::string what = "link '" + shape.link + "'";
    TriangleMesh mesh;
    switch (shape.type) {
      case arm::CollisionShape::Type::kBox: {
        out.geometry = std::make_shared<fcl::Boxd>(shape.size.x(), shape.size.y(), shape.size.z());
        // The capsule along the longest side, through the box's corners.
        int axis = 0;
        shape.size.maxCoeff(&axis);
        Vec3 across = 0.5 * shape.size;
        across[axis] = 0.0;
        out.b_S[axis] = 0.5 * shape.size[axis];
        out.a_S = -out.b_S;
        out.radius = across.norm();
        break;
      }
      case arm::CollisionShape::Type::kCylinder:
        out.geometry = std::make_shared<fcl::Cylinderd>(shape.size.x(), shape.size.y());
        out.a_S = Vec3(0, 0, -0.5 * shape.size.y());
        out.b_S = Vec3(0, 0, 0.5 * shape.size.y());
        out.radius = shape.size.x();
        break;
      case arm::CollisionShape::Type::kSphere:
        out.geometry = std::make_shared<fcl::Sphered>(shape.size.x());
        out.radius = shape.size.x();
        break;
      case arm::CollisionShape::Type::kMesh:
        try {
          mesh = io::read_mesh(shape.mesh_file).mesh;
        } catch (const InputError& e) {
          throw InputError(what + ": collision mesh: " + e.what());
        }
        out.geometry = make_bvh(mesh, shape.size, what + ": collision mesh " + shape.mesh_file);
        out.radius = bounding_radius(shape, &mesh);  // its bounding sphere
        break;
    }
    const double reach = shape.X_FS.translation().norm() + bounding_radius(shape, &mesh);
    out.weight.assign(n, 0.0);
    // Joints up to the shape's body move it; joint j by at most |Δq_j| times the distance
    // from its axis, bounded by the chain's lengths from joint j to the shape.
    double along = reach;  // from joint j's centre to the farthest point of the shape
    for (int j = shape.body; j >= 0; --j) {
      const arm::ArmJoint& joint = model.joints[static_cast<std::size_t>(j)];
      const bool prismatic = joint.type == arm::ArmJoint::Type::kPrismatic;
      out.weight[static_cast<std::size_t>(j)] = prismatic ? 1.0 : along;
      along += joint.X_PJ.translation().norm() + (prismatic ? std::max(std::abs(joint.lower), std::abs(joint.upper)) : 0.0);
    }
    m.shapes.push_back(std::move(out));
  }
  for (std::size_t a = 0; a < model.collision.size(); ++a)
    for (std::size_t b = a + 1; b < model.collision.size(); ++b)
      if (model.collision[a].link != model.collision[b].link &&
          pair_rule(model, model.collision[a].link, model.collision[b].link) == PairRule::kChecked)
        m.self_pairs.emplace_back(a, b);

  m.X_V_hull.setIdentity();
  if (obstacles.hull_mesh) {
    m.hull = make_bvh(*obstacles.hull_mesh, Vec3::Ones(), "hull mesh");
  } else if (obstacles.hull_box) {
    const Box& b = *obstacles.hull_box;
    if (!b.size.allFinite() || !(b.size.minCoeff() > 0.0)) throw InputError("hull: box sizes must be finite and > 0");
    m.hull = std::make_shared<fcl::Boxd>(b.size.x(), b.size.y(), b.size.z());
    m.X_V_hull = fcl::Transform3d(b.X_VH.matrix());
  }
  if (obstacles.surface) m.surface = std::make_unique<detail::CapsuleBvh>(*obstacles.surface);
}

Checker::~Checker() = default;
Checker::Checker(Checker&&) noexcept = default;
Checker& Checker::operator=(Checker&&) noexcept = default;

const arm::ArmModel& Checker::model() const { return impl_->model; }
const Iso3& Checker::X_VB() const { return impl_->X_VB; }
double Checker::clearance_margin() const { return impl_->clearance; }
double Checker::self_clearance_margin() const { return impl_->self_clearance; }
const std::vector<std::pair<std::size_t, std::size_t>>& Checker::self_pairs() const { return impl_->self_pairs; }
bool Checker::has_surface() const { return impl_->surface != nullptr; }
bool Checker::has_hull() const { return impl_->hull != nullptr; }

Clearance Checker::query(const Eigen::VectorXd& q, Phase phase, Pairs pairs) const {
  return query(Iso3::Identity(), q, phase, pairs);
}

Clearance Checker::query(const Iso3& X_VVm, const Eigen::VectorXd& q, Phase phase, Pairs pairs) const {
  const Impl& m = *impl_;
  std::vector<Iso3> frames;
  m.body_frames(q, frames);
  Clearance out;
  double slack = 1e300;  // distance − margin of the pair kept
  const auto consider = [&](double d, double margin, std::size_t s, const char* obstacle, const std::string& other) {
    if (d - margin >= slack) return;
    slack = d - margin;
    out.distance = d;
    out.margin = margin;
    out.link = m.model.collision[s].link;
    out.obstacle = obstacle;
    out.other_link = other;
    out.collision = d < margin;
  };
  if (pairs != Pairs::kSelf) {
    for (std::size_t s = 0; s < m.shapes.size(); ++s) {
      // Against the hull the arm and the hull move together: the unmoved poses.
      const Iso3 X_VS = m.shape_pose(s, frames);
      for (int o = 0; o < 2; ++o) {
        if (!m.checks(s, o, phase)) continue;
        consider(m.distance(s, o == Impl::kHull ? X_VS : X_VVm * X_VS, o), m.clearance, s, obstacle_name(o), "");
      }
    }
  }
  if (pairs != Pairs::kObstacles) {
    // The arm moves as one with the vehicle: the pairs of links do not depend on X_VVm.
    for (const auto& [a, b] : m.self_pairs) {
      const Iso3 X_VA = m.shape_pose(a, frames), X_VB = m.shape_pose(b, frames);
      // The capsules' distance bounds the shapes' from below: a pair it puts no nearer its
      // margin than the one kept cannot be the answer.
      if (m.self_lower_bound(a, X_VA, b, X_VB) - m.self_clearance >= slack) continue;
      consider(m.self_distance(a, X_VA, b, X_VB), m.self_clearance, b, "self", m.model.collision[a].link);
    }
  }
  return out;
}

bool Checker::clear(const Iso3& X_VVm, const Eigen::VectorXd& q, Phase phase) const {
  const Impl& m = *impl_;
  std::vector<Iso3> frames;
  m.body_frames(q, frames);
  for (std::size_t s = 0; s < m.shapes.size(); ++s) {
    const Iso3 X_VS = m.shape_pose(s, frames);
    for (int o = 0; o < 2; ++o)
      if (m.checks(s, o, phase) && m.distance(s, o == Impl::kHull ? X_VS : X_VVm * X_VS, o, m.clearance) < m.clearance)
        return false;
  }
  for (const auto& [a, b] : m.self_pairs) {
    const Iso3 X_VA = m.shape_pose(a, frames), X_VB = m.shape_pose(b, frames);
    if (m.self_lower_bound(a, X_VA, b, X_VB) < m.self_clearance && m.self_distance(a, X_VA, b, X_VB) < m.self_clearance)
      return false;
  }
  return true;
}

double Checker::motion_bound(const Eigen::VectorXd& q_a, const Eigen::VectorXd& q_b) const {
  double m = 0.0;
  for (std::size_t s = 0; s < impl_->shapes.size(); ++s) m = std::max(m, impl_->shape_motion(s, q_a, q_b));
  return m;
}

double Checker::relative_motion_bound(std::size_t a, std::size_t b, const Eigen::VectorXd& q_a,
                                      const Eigen::VectorXd& q_b) const {
  return impl_->relative_motion(a, b, q_a, q_b);
}

}  // namespace aimpath::collision
