// Internal to the io stage: raw reader output to CloudLoad / MeshLoad.
#pragma once

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "detail.hpp"

namespace aimpath::io::detail {

/// Drops (unorganized) or NaN-marks (organized) non-finite points, applies X_VS, warns.
/// Throws InputError "file: no finite points" when nothing finite remains.
CloudLoad finish_cloud(const FileBuffer& file, RawData&& raw, const LoadOptions& options);

/// Fan-triangulates, drops degenerate and duplicate triangles, normalizes normals, applies
/// X_VS. Throws InputError on a non-finite vertex or when no face remains.
MeshLoad finish_mesh(const FileBuffer& file, RawData&& raw, const LoadOptions& options);

}  // namespace aimpath::io::detail
