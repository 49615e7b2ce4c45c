// Reading triangle meshes from PLY, OBJ and STL, and writing them as PLY. Readers return
// vehicle-frame data (after LoadOptions::X_VS). Polygons with more than three vertices
// are split as a fan from their first vertex: right for convex polygons (what scanners
// and CAD exporters write), wrong for concave ones.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/io/format.hpp"
#include "aimpath/io/load_transform.hpp"

namespace aimpath::io {

/// Twice a triangle's area at or below this fraction of its longest edge squared counts
/// as zero area: collinear up to a few units of rounding in double.
inline constexpr double kDegenerateAreaRel = 1e-12;

/// A mesh as read, with what the reader had to do to it.
struct MeshLoad {
  TriangleMesh mesh;                   // p_V; vertex_normals from PLY nx,ny,nz if present
  std::size_t faces_read = 0;          // polygons in the file, before triangulation
  std::size_t dropped_degenerate = 0;  // triangles with a repeated index or zero area
  std::size_t dropped_duplicate = 0;   // triangles with the same vertex set as an earlier one
  std::vector<std::string> warnings;   // one line each; the library never prints
};

/// Reads a mesh (.ply with a face element, .obj, .stl); STL vertices at equal positions are
/// merged. Throws IoError when the file cannot be read; InputError (file and line or byte
/// offset) on malformed content, a format without faces, an index out of range (naming
/// the face), a non-finite vertex, or when no face remains.
MeshLoad read_mesh(const std::filesystem::path& path, const LoadOptions& options = {});

/// True when the file holds a mesh: a PLY with a non-empty face element, an OBJ with an
/// `f` line, any STL. Reads only what it needs (a PLY's header). Throws as read_mesh for
/// an unknown extension (InputError), a missing file (IoError) or a malformed PLY header.
bool is_mesh_file(const std::filesystem::path& path);

/// Writes vertices (doubles), vertex normals as nx, ny, nz when present, and faces as
/// `list uchar uint vertex_indices`. Written atomically; throws InputError when a face
/// index is out of range or normals do not match the vertices, IoError when writing fails.
void write_ply(const std::filesystem::path& path, const TriangleMesh& mesh,
               PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian);

}  // namespace aimpath::io
