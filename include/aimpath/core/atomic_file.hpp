// Writing output without ever leaving a partial file: write to a temporary file in the
// same folder, flush, then rename over the target. On any failure the temporary file is
// removed and the target (if it existed) is left as it was.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>

namespace aimpath {

/// Calls write(stream) on a temporary file next to path, then renames it to path.
/// Throws IoError (naming the path) when the file cannot be created, written or renamed;
/// exceptions thrown by write propagate after the temporary file is removed.
void write_file_atomic(const std::filesystem::path& path,
                       const std::function<void(std::ostream&)>& write, bool binary = true);

}  // namespace aimpath
