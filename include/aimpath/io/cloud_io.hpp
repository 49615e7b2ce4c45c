// Reading point clouds from PLY, PCD (ascii, binary, binary_compressed) and XYZ/CSV/TXT,
// and writing them as PLY. Readers return vehicle-frame data (after LoadOptions::X_VS).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/io/format.hpp"
#include "aimpath/io/load_transform.hpp"

namespace aimpath::io {

/// A cloud as read, with what the reader had to do to it.
struct CloudLoad {
  PointCloud cloud;                   // p_V; organized when the file is (PCD height > 1)
  std::size_t points_read = 0;        // points (or mesh vertices) stored in the file
  std::size_t dropped_nonfinite = 0;  // unorganized: NaN/Inf points removed
  std::size_t invalid_kept = 0;       // organized: NaN/Inf points kept in place as NaN
  std::vector<std::string> warnings;  // one line each; the library never prints
};

/// Reads a cloud; the format comes from the extension (format_from_path). A mesh file
/// gives its vertices (an STL's vertices after merging equal positions). Throws IoError
/// when the file cannot be read, InputError (file and line or byte offset) on malformed
/// content or when no finite point remains ("…: no finite points").
CloudLoad read_cloud(const std::filesystem::path& path, const LoadOptions& options = {});

/// Writes x, y, z as doubles (bit-exact in binary; shortest round-trip text in ascii).
/// An organized cloud keeps its NaNs and records width × height in a comment that
/// read_cloud honours. Written atomically; throws IoError when the file cannot be written.
void write_ply(const std::filesystem::path& path, const PointCloud& cloud,
               PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian);

}  // namespace aimpath::io
