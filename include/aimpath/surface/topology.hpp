// Mesh connectivity: which face lies across each edge. Transects walk it (paper §4) and
// the mesher reports boundary loops from it.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath::surface {

inline constexpr std::int32_t kNoFace = -1;

/// neighbour[f][e] is the face across edge e of face f — edge e runs from vertex e to
/// vertex (e + 1) % 3 of faces[f] — or kNoFace at a border or a non-manifold edge
/// (an edge shared by more than two faces joins none of them).
struct MeshTopology {
  std::vector<std::array<std::int32_t, 3>> neighbour;
};

/// Connectivity by vertex index, O(faces). @pre mesh vertices welded (see weld_vertices)
/// where faces share positions but not indices. Throws InputError on a face index out of
/// range.
MeshTopology build_topology(const TriangleMesh& mesh);

/// Number of closed loops of border edges (0 for a closed surface, 1 for a disc); loops
/// that touch at a vertex (two holes meeting at a corner) count as one. Throws
/// InputError when topology was not built from this mesh.
std::size_t count_boundary_loops(const TriangleMesh& mesh, const MeshTopology& topology);

/// Number of connected components of the graph of undirected edges (vertex index pairs):
/// the loops of a mesh's border edges, counted as count_boundary_loops does. O(n).
std::size_t count_edge_loops(const std::vector<std::array<std::uint32_t, 2>>& edges);

/// Merges vertices closer than tolerance (metres) and remaps faces; faces that become
/// degenerate are removed. Returns the number of vertices merged away.
std::size_t weld_vertices(TriangleMesh& mesh, double tolerance = 1e-9);

}  // namespace aimpath::surface
