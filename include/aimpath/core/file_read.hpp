// Reading a whole input file with a message that says why it cannot be read: missing, a
// folder, a name or path too long for the system, a symbolic-link loop, no permission.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace aimpath {

/// The longest file name (one path component) and whole path the system accepts, bytes.
inline constexpr std::size_t kMaxFileNameBytes = 255;
inline constexpr std::size_t kMaxPathBytes = 4095;

/// The bytes of a file that is not a regular file (a pipe, a device) are read up to this
/// many; a longer stream is an IoError.
inline constexpr std::size_t kMaxStreamBytes = std::size_t{1} << 30;

/// Why path cannot be opened, given the errno of the failed call: "no such file",
/// "a name in the path is longer than 255 bytes", "the path is longer than 4095 bytes",
/// "too many symbolic links (a loop?)", "permission denied", "a part of the path is not a
/// folder", or strerror(err).
std::string path_problem(const std::filesystem::path& path, int err);

/// A path as a message names it: printable() and, when over 200 bytes, its first 60 and
/// last 120 bytes around "..." (whole characters).
std::string shown_path(const std::filesystem::path& path);

/// A file's bytes (at most max_bytes of them; *complete, when given, says whether that was
/// all). Throws IoError "<path>: <path_problem>", "<path>: is a folder, not a file" or
/// "<path>: read failed: <reason>".
std::string read_file_bytes(const std::filesystem::path& path, std::size_t max_bytes = SIZE_MAX,
                            bool* complete = nullptr);

}  // namespace aimpath
