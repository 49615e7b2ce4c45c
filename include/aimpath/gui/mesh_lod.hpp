// A lighter mesh for drawing a large scan: vertex clustering on a regular grid.
#pragma once

#include <cstddef>

#include "aimpath/core/types.hpp"

namespace aimpath::gui {

/// A copy of mesh with at most max_faces faces for display (the view's level of detail):
/// vertices merged per cell of a regular grid (each cell's mean), faces left with fewer
/// than three distinct cells dropped, the cell grown until the count fits. The mesh as it
/// is when it has at most max_faces faces. Vertex normals are not kept.
TriangleMesh display_lod(const TriangleMesh& mesh, std::size_t max_faces);

}  // namespace aimpath::gui
