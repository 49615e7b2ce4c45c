// Cleaning and orienting triangle meshes: degenerate faces, long edges, normals.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath::surface {

/// Twice the area below which a triangle is degenerate, relative to its longest edge
/// squared: a triangle whose height is under 1e-12 of its longest edge has no reliable
/// normal in double precision.
inline constexpr double kDegenerateRelativeArea = 1e-12;

/// True when the triangle a, b, c has a NaN/infinite corner or (near) zero area.
bool is_degenerate_triangle(const Vec3& a, const Vec3& b, const Vec3& c);

/// Removes faces with a repeated or out-of-range index, a non-finite vertex or zero area
/// (see kDegenerateRelativeArea). Returns the number removed.
std::size_t remove_degenerate_faces(TriangleMesh& mesh);

/// Removes faces with an edge longer than max_edge (metres, > 0). Returns the number
/// removed. Throws InputError if max_edge is not a positive finite number.
std::size_t remove_long_edge_faces(TriangleMesh& mesh, double max_edge);

/// Drops vertices no face uses and renumbers faces (vertex_normals follow). Returns,
/// per kept vertex, its index before the call.
std::vector<std::uint32_t> remove_unused_vertices(TriangleMesh& mesh);

/// Unit normal of each face from its winding (right-hand rule); zero for a degenerate face.
std::vector<Vec3> face_normals(const TriangleMesh& mesh);

/// Reverses the winding of every face whose normal points away from the sensor, i.e.
/// with normal · (−view_V) < 0; view_V is the direction the sensor looks (any length > 0).
/// Returns the number of faces flipped.
std::size_t orient_faces_to_view(TriangleMesh& mesh, const Vec3& view_V);

/// As orient_faces_to_view, for a sensor at p_VS: a face is flipped when its normal
/// points away from p_VS as seen from the face's centroid.
std::size_t orient_faces_to_point(TriangleMesh& mesh, const Vec3& p_VS);

/// Sets vertex_normals to the area-weighted mean of the adjacent face normals, normalized
/// (faces' winding decides the side: orient faces first). A vertex with no face, or whose
/// faces cancel, gets (0, 0, 0).
void compute_vertex_normals(TriangleMesh& mesh);

/// Median length of the faces' edges (each interior edge counted from both faces);
/// 0 for a mesh with no face. Uses at most max_samples faces, evenly spread.
double median_edge_length(const TriangleMesh& mesh, std::size_t max_samples = 200000);

}  // namespace aimpath::surface
