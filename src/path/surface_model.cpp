// Preparing a raw mesh for the planner: weld, clean, orient, then build BVH and topology.
#include "aimpath/path/surface_model.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <numbers>
#include <limits>
#include <atomic>
#include <mutex>
#include <string>
#include <utility>

#include "aimpath/core/error.hpp"
#include "aimpath/core/huge_pages.hpp"

namespace aimpath::path {
namespace {

// A face whose doubled area is below this fraction of its longest edge squared is a
// sliver (angles below ~1e-12 rad): its normal is rounding noise, so it cannot orient a tool.
constexpr double kSliverRatio = 1e-12;

Vec3 face_cross(const TriangleMesh& mesh, const Face& f) {
  const Vec3& v0 = mesh.vertices[f[0]];
  return (mesh.vertices[f[1]] - v0).cross(mesh.vertices[f[2]] - v0);
}

bool degenerate(const TriangleMesh& mesh, const Face& f) {
  const Vec3& v0 = mesh.vertices[f[0]];
  const Vec3& v1 = mesh.vertices[f[1]];
  const Vec3& v2 = mesh.vertices[f[2]];
  if (!v0.allFinite() || !v1.allFinite() || !v2.allFinite()) return true;
  if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) return true;
  const double longest2 = std::max({(v1 - v0).squaredNorm(), (v2 - v1).squaredNorm(),
                                    (v0 - v2).squaredNorm()});
  const double area2 = face_cross(mesh, f).norm();
  return !(area2 > kSliverRatio * longest2) || !std::isfinite(area2);
}

// Whether neighbour face g traverses the edge {a, b} in the same direction a -> b (then
// f and g are wound inconsistently).
bool same_direction(const Face& g, std::uint32_t a, std::uint32_t b) {
  for (int e = 0; e < 3; ++e) {
    if (g[e] == a && g[(e + 1) % 3] == b) return true;
  }
  return false;
}

// The faces around each vertex (CSR: around[start[v] .. start[v + 1]]).
struct VertexFaces {
  std::vector<std::uint32_t> start, around;
};

VertexFaces vertex_faces(const TriangleMesh& mesh) {
  VertexFaces vf;
  vf.start.assign(mesh.vertices.size() + 1, 0);
  for (const Face& f : mesh.faces) {
    for (std::uint32_t v : f) ++vf.start[v + 1];
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) vf.start[v + 1] += vf.start[v];
  vf.around.resize(vf.start.back());
  std::vector<std::uint32_t> fill(vf.start.begin(), vf.start.end() - 1);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (std::uint32_t v : mesh.faces[f]) vf.around[fill[v]++] = static_cast<std::uint32_t>(f);
  }
  return vf;
}

// A group of faces around a vertex is seeded by at most this many of them (a vertex with
// thousands of faces, a fan, costs a bounded multiple of its faces, not their square).
constexpr std::size_t kMaxGroupSeeds = 16;
// Float coordinates are rounded to 2^-24 of their magnitude: residuals within a few such
// roundings are not noise.
constexpr double kRoundingUlps = 4.0;

// The flatness of one vertex: the largest, over the groups of its faces (the faces within
// the crease angle of a seed face; groups of one face measure nothing), of the group's
// vertices' largest distance from the group's area-weighted plane through v, less the
// float rounding, per the group's longest edge from v. Negative: nothing measured.
// `cross` holds the crosses of the faces around v, in vf's order (scratch, overwritten).
double vertex_flatness(const TriangleMesh& mesh, const VertexFaces& vf, std::vector<Vec3>& cross,
                       std::uint32_t v, double cos_crease) {
  const Vec3& p = mesh.vertices[v];
  const std::uint32_t begin = vf.start[v], end = vf.start[v + 1];
  cross.clear();
  for (std::uint32_t k = begin; k < end; ++k) cross.push_back(face_cross(mesh, mesh.faces[vf.around[k]]));
  double worst = -1.0;
  const std::uint32_t seeds = std::min<std::uint32_t>(end - begin, kMaxGroupSeeds);
  for (std::uint32_t s = begin; s < begin + seeds; ++s) {
    const Vec3 seed = cross[s - begin].normalized();
    Vec3 sum = Vec3::Zero();
    int members = 0;
    for (std::uint32_t k = begin; k < end; ++k) {
      const Vec3& c = cross[k - begin];
      if (c.dot(seed) >= cos_crease * c.norm()) {
        sum += c;
        ++members;
      }
    }
    if (members < 2 || !(sum.squaredNorm() > 0.0)) continue;
    const Vec3 normal = sum.normalized();
    double residual = 0.0, length = 0.0, magnitude = p.cwiseAbs().maxCoeff();
    for (std::uint32_t k = begin; k < end; ++k) {
      const Vec3& c = cross[k - begin];
      if (!(c.dot(seed) >= cos_crease * c.norm())) continue;
      for (std::uint32_t u : mesh.faces[vf.around[k]]) {
        const Vec3 d = mesh.vertices[u] - p;
        residual = std::max(residual, std::abs(normal.dot(d)));
        length = std::max(length, d.norm());
        magnitude = std::max(magnitude, mesh.vertices[u].cwiseAbs().maxCoeff());
      }
    }
    if (!(length > 0.0)) continue;
    const double rounding = kRoundingUlps * FLT_EPSILON * magnitude;
    worst = std::max(worst, std::max(0.0, residual - rounding) / length);
  }
  return worst;
}

// (the crosses of the sampled vertices' faces only, as they are needed)
double flatness_of(const TriangleMesh& mesh, const VertexFaces& vf, double crease_angle_deg) {
  const double cos_crease = std::cos(crease_angle_deg * std::numbers::pi / 180.0);
  std::vector<Vec3> cross;
  std::vector<double> measured;
  const std::size_t stride = std::max<std::size_t>(1, (mesh.vertices.size() + kFlatnessSample - 1) / kFlatnessSample);
  measured.reserve(mesh.vertices.size() / stride + 1);
  for (std::size_t v = 0; v < mesh.vertices.size(); v += stride) {
    const double f = vertex_flatness(mesh, vf, cross, static_cast<std::uint32_t>(v), cos_crease);
    if (f >= 0.0) measured.push_back(f);
  }
  if (measured.empty()) return 0.0;
  auto mid = measured.begin() + static_cast<std::ptrdiff_t>(measured.size() / 2);
  std::nth_element(measured.begin(), mid, measured.end());
  return *mid;
}

// Per face corner: the area-weighted normal of the faces around the corner's vertex within
// the crease angle of the face's own (MeshSurface::corner_normals).
std::vector<Vec3> crease_normals(const TriangleMesh& mesh, const VertexFaces& vf, const std::vector<Vec3>& cross,
                                 double crease_angle_deg) {
  const double cos_crease = std::cos(crease_angle_deg * std::numbers::pi / 180.0);
  std::vector<Vec3> out(3 * mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Vec3 own = cross[f].normalized();
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.faces[f][k];
      Vec3 sum = Vec3::Zero();
      for (std::uint32_t j = vf.start[v]; j < vf.start[v + 1]; ++j) {
        const Vec3& c = cross[vf.around[j]];
        if (c.dot(own) >= cos_crease * c.norm()) sum += c;
      }
      out[3 * f + k] = sum.squaredNorm() > 0.0 ? Vec3(sum.normalized()) : own;
    }
  }
  return out;
}

std::vector<Vec3> face_crosses(const TriangleMesh& mesh) {
  std::vector<Vec3> cross(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) cross[f] = face_cross(mesh, mesh.faces[f]);
  return cross;
}

}  // namespace

double mesh_flatness(const TriangleMesh& mesh, double crease_angle_deg) {
  return flatness_of(mesh, vertex_faces(mesh), crease_angle_deg);
}

struct MeshSurface::Prepared {
  TriangleMesh mesh;
  std::size_t dropped = 0;
  std::size_t flipped = 0;
  std::vector<Vec3> surface_normals;
  SurfaceAccuracy accuracy;
  std::vector<Vec3> measured_vertices;    // before smoothing; empty when not smoothed
  std::optional<raycast::Bvh> measured_bvh;  // over the measured mesh
  std::optional<cloud::NormalRegion> region;  // where the normals were estimated (none: everywhere)
  surface::MeshTopology topology;            // of mesh.faces as oriented
  bool noise_free = false;
  std::vector<Vec3> corner_normals;

  void estimate(const MeshSurfaceOptions& options, const std::optional<cloud::NormalRegion>& region);

  // known_topology: raw's (or null); separation: a lower bound on the distance between
  // raw's vertices (surface::MeshResult::min_separation; 0: unknown).
  static Prepared from(TriangleMesh raw, const MeshSurfaceOptions& options,
                       std::optional<surface::MeshTopology> known_topology = std::nullopt, double separation = 0.0);
};

MeshSurface::Prepared MeshSurface::Prepared::from(TriangleMesh raw, const MeshSurfaceOptions& options,
                                                  std::optional<surface::MeshTopology> known_topology,
                                                  double separation) {
  Prepared prepared;
  const std::size_t n = raw.vertices.size();
  for (std::size_t f = 0; f < raw.faces.size(); ++f) {
    for (std::uint32_t v : raw.faces[f]) {
      if (v >= n) {
        throw InputError("mesh: face " + std::to_string(f + 1) + ": vertex index " +
                         std::to_string(v) + " out of range (" + std::to_string(n) +
                         " vertices)");
      }
    }
  }
  const std::size_t input_faces = raw.faces.size();
  // vertices farther apart than the tolerance: the weld would merge none
  if (!(options.weld_tolerance > 0.0 && separation > options.weld_tolerance)) surface::weld_vertices(raw, options.weld_tolerance);
  raw.vertex_normals.clear();

  // Drop degenerate faces (in place, in order), then unused vertices (renumbered in the
  // order the faces first use them; raw's own arrays taken where nothing changes).
  std::size_t kept = 0;
  for (const Face& f : raw.faces) {
    if (!degenerate(raw, f)) raw.faces[kept++] = f;
  }
  if (kept == 0) {
    throw InputError("mesh: no valid triangle among " + std::to_string(input_faces) +
                     " faces (all degenerate or non-finite)");
  }
  raw.faces.resize(kept);
  prepared.dropped = input_faces - kept;
  std::vector<std::uint32_t> remap(raw.vertices.size(), UINT32_MAX);
  TriangleMesh& mesh = prepared.mesh;
  bool renumbered = false;  // whether a vertex's index changed (faces are kept in order)
  std::uint32_t used = 0;
  for (Face& f : raw.faces) {
    for (std::uint32_t& v : f) {
      if (remap[v] == UINT32_MAX) {
        remap[v] = used++;
        renumbered = renumbered || remap[v] != v;
      }
      v = remap[v];
    }
  }
  if (!renumbered && used == raw.vertices.size()) {
    mesh.vertices = std::move(raw.vertices);
  } else {
    mesh.vertices.resize(used);
    for (std::size_t v = 0; v < remap.size(); ++v) {
      if (remap[v] != UINT32_MAX) mesh.vertices[remap[v]] = raw.vertices[v];
    }
  }
  remap = {};
  mesh.faces = std::move(raw.faces);
  // raw's topology is the mesh's when the faces and their vertices' indices are raw's
  const bool same_faces = prepared.dropped == 0 && !renumbered;

  // Consistent winding per connected component (breadth-first over adjacency),
  // then the component's side: a closed object outwards (positive signed volume),
  // an open sheet towards +z, where the sensor looks down from.
  if (same_faces && known_topology && known_topology->neighbour.size() == mesh.faces.size()) {
    prepared.topology = std::move(*known_topology);
  } else {
    prepared.topology = surface::build_topology(mesh);
  }
  surface::MeshTopology& topology = prepared.topology;
  const std::size_t n_faces = mesh.faces.size();
  std::vector<std::int8_t> flip(n_faces, -1);
  std::vector<std::uint32_t> queue;
  std::vector<std::uint32_t> component;
  Eigen::AlignedBox3d box;
  box.setEmpty();
  for (const Vec3& p : mesh.vertices) box.extend(p);
  // signed volume about the box centre: exact in theory anywhere, better rounded here
  const Vec3 centre = box.center();
  for (std::uint32_t seed = 0; seed < n_faces; ++seed) {
    if (flip[seed] >= 0) continue;
    flip[seed] = 0;
    queue.assign(1, seed);
    component.clear();
    bool closed = true;
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const std::uint32_t f = queue[q];
      component.push_back(f);
      const Face& face = mesh.faces[f];
      for (int e = 0; e < 3; ++e) {
        const std::int32_t g = topology.neighbour[f][e];
        if (g == surface::kNoFace) {
          closed = false;
          continue;
        }
        if (flip[g] >= 0) continue;
        const bool same = same_direction(mesh.faces[g], face[e], face[(e + 1) % 3]);
        flip[g] = static_cast<std::int8_t>(flip[f] ^ (same ? 1 : 0));
        queue.push_back(static_cast<std::uint32_t>(g));
      }
    }
    double orientation = 0.0;
    for (std::uint32_t f : component) {
      Face face = mesh.faces[f];
      if (flip[f]) std::swap(face[1], face[2]);
      if (closed) {
        const Vec3 v0 = mesh.vertices[face[0]] - centre;
        const Vec3 v1 = mesh.vertices[face[1]] - centre;
        const Vec3 v2 = mesh.vertices[face[2]] - centre;
        orientation += v0.dot(v1.cross(v2));
      } else {
        orientation += face_cross(mesh, face).z();
      }
    }
    if (orientation < 0.0) {
      for (std::uint32_t f : component) flip[f] = static_cast<std::int8_t>(flip[f] ^ 1);
    }
  }
  for (std::size_t f = 0; f < n_faces; ++f) {
    if (flip[f]) {
      // (a, b, c) becomes (a, c, b): edge a–c is the old edge 2, b–a the old edge 0
      std::swap(mesh.faces[f][1], mesh.faces[f][2]);
      std::swap(topology.neighbour[f][0], topology.neighbour[f][2]);
      ++prepared.flipped;
    }
  }
  prepared.measured_bvh.emplace(mesh);
  if (options.check_measured) options.check_measured(*prepared.measured_bvh);
  if (options.estimate_normals) {
    std::optional<cloud::NormalRegion> region;
    if (options.model_region) region = options.model_region(*prepared.measured_bvh);
    const VertexFaces vf = vertex_faces(mesh);
    const double crease = options.normals.crease_angle_deg;
    prepared.accuracy.flatness = flatness_of(mesh, vf, crease);
    prepared.noise_free = options.noise_free_as_measured && prepared.accuracy.flatness <= kNoiseFreeFlatness;
    if (prepared.noise_free) {
      prepared.corner_normals = crease_normals(mesh, vf, face_crosses(mesh), crease);
    } else {
      prepared.estimate(options, region);
    }
  }
  return prepared;
}

// The scan normals at the tool's scale from the vertices, turned to the oriented mesh's
// side (its area-weighted vertex normals), and the optional smoothing of the vertices.
void MeshSurface::Prepared::estimate(const MeshSurfaceOptions& options,
                                     const std::optional<cloud::NormalRegion>& where) {
  std::vector<Vec3> reference(mesh.vertices.size(), Vec3::Zero());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Vec3 cross = face_cross(mesh, mesh.faces[f]);
    for (std::uint32_t v : mesh.faces[f]) reference[v] += cross;
  }
  // the vertices lent to the cloud for the estimate (no copy), and given back below
  PointCloud cloud;
  cloud.points = std::move(mesh.vertices);
  cloud.width = cloud.points.size();
  cloud::NormalOptions normal_options = options.normals;
  normal_options.region = where;
  cloud::PointNormals normals = cloud::estimate_normals(cloud, normal_options, reference);
  mesh.vertices = std::move(cloud.points);
  surface_normals = std::move(normals.normal);
  // in the region: whether each vertex was estimated (the rest keep the measured faces' normals)
  std::vector<std::uint8_t> inside;
  if (where) {
    region = where;
    inside.resize(mesh.vertices.size());
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      inside[v] = where->contains(mesh.vertices[v]);
      if (!inside[v]) surface_normals[v] = reference[v].squaredNorm() > 0.0 ? Vec3(reference[v].normalized()) : Vec3::UnitZ();
    }
  }
  accuracy.noise = std::move(normals.noise);
  accuracy.position_sigma = std::move(normals.position_sigma);
  accuracy.angle_sigma_rad = std::move(normals.angle_sigma_rad);
  accuracy.radius = normals.radius;
  accuracy.needed_radius = normals.automatic_radius ? normals.choice.needed : normals.radius;
  accuracy.smooth_radius = normals.smooth_radius;
  accuracy.automatic_radius = normals.automatic_radius;
  accuracy.spacing = normals.choice.spacing;
  accuracy.tool_radius = options.normals.min_radius;
  accuracy.noise_median = normals.scan_noise;
  for (std::uint8_t e : normals.edge) accuracy.edge_vertices += e;
  if (accuracy.spacing == 0.0 && mesh.vertices.size() > 1) {
    // an explicit radius skips the pilot: density from the neighbour counts instead
    double sum = 0.0, count = 0.0;
    for (std::size_t v = 0; v < normals.neighbours.size(); ++v) {
      if (!inside.empty() && !inside[v]) continue;
      sum += normals.neighbours[v];
      count += 1.0;
    }
    const double mean = count > 0.0 ? sum / count : 0.0;
    if (mean > 0.0) accuracy.spacing = normals.radius * std::sqrt(std::numbers::pi / mean);
  }
  if (normals.smooth_radius > 0.0) {
    measured_vertices = std::move(mesh.vertices);
    mesh.vertices = std::move(normals.position);
  }
}

MeshSurface::MeshSurface(TriangleMesh raw, const MeshSurfaceOptions& options)
    : MeshSurface(Prepared::from(std::move(raw), options)) {}

MeshSurface::MeshSurface(surface::MeshResult meshed, const MeshSurfaceOptions& options)
    : MeshSurface(Prepared::from(std::move(meshed.mesh), options, std::move(meshed.topology), meshed.min_separation)) {}

MeshSurface::MeshSurface(Prepared&& prepared)
    : mesh(std::move(prepared.mesh)),
      // the measured mesh's tree, refitted below if smoothing moved the vertices
      bvh(std::move(*prepared.measured_bvh)),
      topology(std::move(prepared.topology)),
      surface_normals(std::move(prepared.surface_normals)),
      accuracy(std::move(prepared.accuracy)),
      measured_vertices(std::move(prepared.measured_vertices)),
      faces_dropped(prepared.dropped),
      faces_flipped(prepared.flipped) {
  model_region = std::move(prepared.region);
  lazy_ = std::make_shared<Lazy>();
  if (!measured_vertices.empty()) bvh.refit(mesh);
  noise_free = prepared.noise_free;
  corner_normals = std::move(prepared.corner_normals);
  face_normals.resize(mesh.faces.size());
  mesh.vertex_normals.assign(mesh.vertices.size(), Vec3::Zero());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Vec3 cross = face_cross(mesh, mesh.faces[f]);
    // smoothing may have collapsed a sliver: keep the face's normal from before
    if (cross.norm() > 0.0 || measured_vertices.empty()) {
      face_normals[f] = cross.normalized();
    } else {
      const Face& face = mesh.faces[f];
      const Vec3& v0 = measured_vertices[face[0]];
      face_normals[f] = (measured_vertices[face[1]] - v0).cross(measured_vertices[face[2]] - v0).normalized();
    }
    // area weighting: large faces dominate, slivers barely count
    for (std::uint32_t v : mesh.faces[f]) mesh.vertex_normals[v] += cross;
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    Vec3& n = mesh.vertex_normals[v];
    // opposite faces cancelling (a zero-thickness fin): the normal is undefined, use +z
    n = n.norm() > 0.0 ? Vec3(n.normalized()) : Vec3::UnitZ();
  }
  bounds.setEmpty();
  for (const Vec3& p : measured_vertices.empty() ? mesh.vertices : measured_vertices) bounds.extend(p);
  for (std::size_t v = 0; v < measured_vertices.size(); ++v) {
    measured_shift = std::max(measured_shift, (measured_vertices[v] - mesh.vertices[v]).norm());
  }
}

MeshSurfaceOptions mesh_surface_options_for(Orientation orientation) {
  MeshSurfaceOptions options;
  const bool surface = orientation == Orientation::kSurface;
  options.estimate_normals = surface;
  options.normals.smooth_radius = surface ? cloud::kSmoothAtNormalRadius : 0.0;
  return options;
}

std::shared_ptr<const MeshSurface> make_mesh_surface(TriangleMesh raw,
                                                     const MeshSurfaceOptions& options) {
  return std::make_shared<const MeshSurface>(std::move(raw), options);
}

std::shared_ptr<const MeshSurface> make_mesh_surface(surface::MeshResult meshed,
                                                     const MeshSurfaceOptions& options) {
  return std::make_shared<const MeshSurface>(std::move(meshed), options);
}

struct MeshSurface::Lazy {
  std::once_flag measured_once;
  std::optional<raycast::Bvh> measured;
  std::atomic<std::size_t> vertical_rays{0};
  std::once_flag vertical_once;
  std::optional<raycast::VerticalGrid> vertical;
  std::atomic<bool> vertical_built{false};
};

const raycast::Bvh* MeshSurface::measured_bvh() const {
  if (measured_vertices.empty()) return nullptr;
  std::call_once(lazy_->measured_once, [this] {
    TriangleMesh measured;
    measured.vertices = measured_vertices;
    measured.faces = mesh.faces;
    lazy_->measured.emplace(measured);
  });
  return &*lazy_->measured;
}

std::optional<raycast::Hit> MeshSurface::first_hit_vertical(const raycast::Ray& ray) const {
  if (!lazy_->vertical_built.load(std::memory_order_acquire)) {
    if (lazy_->vertical_rays.fetch_add(1, std::memory_order_relaxed) < kVerticalGridAfter) {
      if (ray.direction.x() != 0.0 || ray.direction.y() != 0.0) {
        throw InputError("vertical grid: the ray's direction must be vertical, (0, 0, ±k)");
      }
      return bvh.first_hit(ray);
    }
    std::call_once(lazy_->vertical_once, [this] {
      lazy_->vertical.emplace(mesh);
      lazy_->vertical_built.store(true, std::memory_order_release);
    });
  }
  return lazy_->vertical->first_hit(ray);
}

bool modelled(const MeshSurface& surface, std::uint32_t triangle) {
  if (!surface.model_region) return true;
  const std::vector<Vec3>& measured =
      surface.measured_vertices.empty() ? surface.mesh.vertices : surface.measured_vertices;
  for (std::uint32_t v : surface.mesh.faces[triangle]) {
    if (!surface.model_region->contains(measured[v])) return false;
  }
  return true;
}

namespace {

// Barycentric weights (w0, w1, w2) of p_V projected onto the triangle's plane.
Vec3 barycentric(const MeshSurface& surface, std::uint32_t triangle, const Vec3& p_V) {
  const Face& f = surface.mesh.faces[triangle];
  const Vec3& v0 = surface.mesh.vertices[f[0]];
  const Vec3 e1 = surface.mesh.vertices[f[1]] - v0;
  const Vec3 e2 = surface.mesh.vertices[f[2]] - v0;
  const Vec3 q = p_V - v0;
  const double d11 = e1.dot(e1), d12 = e1.dot(e2), d22 = e2.dot(e2);
  const double q1 = q.dot(e1), q2 = q.dot(e2);
  const double det = d11 * d22 - d12 * d12;
  const double u = (d22 * q1 - d12 * q2) / det;
  const double v = (d11 * q2 - d12 * q1) / det;
  return {1.0 - u - v, u, v};
}

// Weights clamped to the triangle: a point a hair outside must not extrapolate.
Vec3 clamped(const Vec3& weights) {
  Vec3 w = weights.cwiseMax(0.0);
  const double sum = w.sum();
  return sum > 0.0 ? Vec3(w / sum) : Vec3(1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0);
}

Vec3 smooth_normal(const MeshSurface& surface, std::uint32_t triangle, const Vec3& weights,
                   const std::vector<Vec3>& normals) {
  const Face& f = surface.mesh.faces[triangle];
  const Vec3 w = clamped(weights);
  const Vec3 n = w[0] * normals[f[0]] + w[1] * normals[f[1]] + w[2] * normals[f[2]];
  const double length = n.norm();
  return length > 0.0 ? Vec3(n / length) : surface.face_normals[triangle];
}

// The corner normals of a noise-free mesh interpolated at the weights.
Vec3 corner_normal(const MeshSurface& surface, std::uint32_t triangle, const Vec3& weights) {
  const Vec3 w = clamped(weights);
  const Vec3* c = &surface.corner_normals[3 * static_cast<std::size_t>(triangle)];
  const Vec3 n = w[0] * c[0] + w[1] * c[1] + w[2] * c[2];
  const double length = n.norm();
  return length > 0.0 ? Vec3(n / length) : surface.face_normals[triangle];
}

std::optional<raycast::Hit> vertical_hit(const MeshSurface& surface, double x, double y,
                                         double direction_z) {
  if (!std::isfinite(x) || !std::isfinite(y)) return std::nullopt;
  // Start a clear margin outside the box so the ray origin is never on a face.
  const double margin = 1.0 + surface.bounds.sizes().maxCoeff();
  raycast::Ray ray;
  ray.origin = Vec3(x, y,
                    direction_z < 0 ? surface.bounds.max().z() + margin
                                    : surface.bounds.min().z() - margin);
  ray.direction = Vec3(0.0, 0.0, direction_z);
  return surface.first_hit_vertical(ray);
}

const std::vector<Vec3>& vertex_normals(const MeshSurface& surface, Orientation orientation) {
  return orientation == Orientation::kSurface && !surface.surface_normals.empty()
             ? surface.surface_normals
             : surface.mesh.vertex_normals;
}

}  // namespace

double interpolate_at(const MeshSurface& surface, std::uint32_t triangle, const Vec3& p_V,
                      const std::vector<double>& values) {
  const Face& f = surface.mesh.faces[triangle];
  const Vec3 w = clamped(barycentric(surface, triangle, p_V));
  return w[0] * values[f[0]] + w[1] * values[f[1]] + w[2] * values[f[2]];
}

Vec3 outward_normal(const MeshSurface& surface, std::uint32_t triangle, const Vec3& p_V,
                    Orientation orientation) {
  if (orientation == Orientation::kFace) return surface.face_normals[triangle];
  if (orientation == Orientation::kSurface && !surface.corner_normals.empty()) {
    return corner_normal(surface, triangle, barycentric(surface, triangle, p_V));
  }
  return smooth_normal(surface, triangle, barycentric(surface, triangle, p_V),
                       vertex_normals(surface, orientation));
}

Vec3 outward_normal(const MeshSurface& surface, const raycast::Hit& hit,
                    Orientation orientation) {
  if (orientation == Orientation::kFace) return surface.face_normals[hit.triangle];
  if (orientation == Orientation::kSurface && !surface.corner_normals.empty()) {
    return corner_normal(surface, hit.triangle, Vec3(hit.w(), hit.u, hit.v));
  }
  return smooth_normal(surface, hit.triangle, Vec3(hit.w(), hit.u, hit.v),
                       vertex_normals(surface, orientation));
}

std::optional<raycast::Hit> topmost_hit(const MeshSurface& surface, double x, double y) {
  return vertical_hit(surface, x, y, -1.0);
}

std::optional<raycast::Hit> bottommost_hit(const MeshSurface& surface, double x, double y) {
  return vertical_hit(surface, x, y, 1.0);
}

}  // namespace aimpath::path
