// Writing output without ever leaving a partial file: write to a hidden temporary file in
// the same folder, flush, then rename over the target. On any failure the temporary file
// is removed and the target (if it existed) is left as it was. A symbolic link stays a
// link (the file it names is replaced); an existing file that is not a regular file (a
// device such as /dev/null, a pipe) is never replaced: the bytes are made in memory and
// then written into it as it is.
#pragma once

#include <filesystem>
#include <functional>
#include <span>
#include <ostream>

namespace aimpath {

/// Calls write(stream) on a temporary file next to path, then renames it to path.
/// Throws IoError (naming the path and why: the folder is missing or not writable, the
/// path is a folder, a name is longer than 255 bytes, the path longer than 4095, a link
/// loop, the disk or device is full) when the file cannot be created, written or renamed;
/// exceptions thrown by write propagate after the temporary file is removed.
void write_file_atomic(const std::filesystem::path& path,
                       const std::function<void(std::ostream&)>& write, bool binary = true);

/// One file of write_files_atomic.
struct AtomicOutput {
  std::filesystem::path path;
  std::function<void(std::ostream&)> write;
  bool binary = true;
};

/// Writes several files as one: every file is first written to its temporary, and only
/// when all have been written are they renamed into place. A failure while writing leaves
/// every destination as it was (existing files untouched, no temporaries). Throws as
/// write_file_atomic.
void write_files_atomic(std::span<const AtomicOutput> outputs);

}  // namespace aimpath
