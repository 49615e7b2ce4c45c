// Choosing the reader by extension, and the public read_cloud / read_mesh / is_mesh_file.
#include <algorithm>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/format.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "detail.hpp"
#include "mesh_build.hpp"

namespace aimpath::io {
namespace {

using detail::FileBuffer;

FileBuffer read_nonempty(const std::filesystem::path& path, std::size_t max_bytes = SIZE_MAX) {
  FileBuffer file = detail::read_file(path, max_bytes);
  if (file.bytes.empty()) detail::fail(file, "", "empty file");
  return file;
}

}  // namespace

std::string_view known_extensions() { return ".ply .pcd .xyz .csv .txt .obj .stl"; }

FileFormat format_from_path(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".ply") return FileFormat::kPly;
  if (ext == ".pcd") return FileFormat::kPcd;
  if (ext == ".xyz" || ext == ".csv" || ext == ".txt") return FileFormat::kXyz;
  if (ext == ".obj") return FileFormat::kObj;
  if (ext == ".stl") return FileFormat::kStl;
  throw InputError(path.string() + ": " +
                   (ext.empty() ? std::string("no file extension") : "unknown extension " + detail::shown(ext)) +
                   " (known: " + std::string(known_extensions()) + ")");
}

CloudLoad read_cloud(const std::filesystem::path& path, const LoadOptions& options) {
  const FileFormat format = format_from_path(path);
  const FileBuffer file = read_nonempty(path);
  detail::RawData raw;
  switch (format) {
    case FileFormat::kPly: raw = detail::read_ply(file, false); break;
    case FileFormat::kPcd: raw = detail::read_pcd(file); break;
    case FileFormat::kXyz: raw = detail::read_xyz(file); break;
    case FileFormat::kObj: raw = detail::read_obj(file, false); break;
    case FileFormat::kStl: raw = detail::read_stl(file); break;
  }
  return detail::finish_cloud(file, std::move(raw), options);
}

MeshLoad read_mesh(const std::filesystem::path& path, const LoadOptions& options) {
  const FileFormat format = format_from_path(path);
  if (format == FileFormat::kPcd || format == FileFormat::kXyz)
    throw InputError(path.string() + ": a point-cloud format, not a mesh (meshes: .ply .obj .stl)");
  const FileBuffer file = read_nonempty(path);
  detail::RawData raw;
  switch (format) {
    case FileFormat::kPly: raw = detail::read_ply(file, true); break;
    case FileFormat::kObj: raw = detail::read_obj(file, true); break;
    default: raw = detail::read_stl(file); break;
  }
  return detail::finish_mesh(file, std::move(raw), options);
}

bool is_mesh_file(const std::filesystem::path& path) {
  switch (format_from_path(path)) {
    case FileFormat::kPcd:
    case FileFormat::kXyz: detail::read_file(path, 0); return false;  // IoError if missing
    case FileFormat::kStl: detail::read_file(path, 0); return true;
    case FileFormat::kPly: {
      // A header is a few hundred bytes; read the whole file only if it is longer.
      constexpr std::size_t kHeaderPrefix = 1 << 20;
      FileBuffer file = read_nonempty(path, kHeaderPrefix);
      if (!file.complete && file.bytes.find("end_header") == std::string::npos) file = read_nonempty(path);
      return detail::ply_has_faces(file);
    }
    case FileFormat::kObj: {
      const FileBuffer file = detail::read_file(path);
      detail::LineReader lines(file.bytes);
      std::string_view line;
      while (lines.next(line)) {
        line = detail::trim(line);
        if (line.size() >= 2 && line[0] == 'f' && detail::is_space(line[1])) return true;
      }
      return false;
    }
  }
  return false;
}

}  // namespace aimpath::io
