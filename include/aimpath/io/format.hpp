// File formats the io stage reads, chosen by the file's extension.
#pragma once

#include <filesystem>
#include <string_view>

namespace aimpath::io {

enum class FileFormat {
  kPly,  // .ply: clouds and meshes
  kPcd,  // .pcd: PCL point clouds
  kXyz,  // .xyz .csv .txt: one point per line
  kObj,  // .obj: Wavefront meshes
  kStl,  // .stl: ascii or binary triangle soups
};

/// The extensions read, for messages: ".ply .pcd .xyz .csv .txt .obj .stl".
std::string_view known_extensions();

/// The format of a file from its extension (case-insensitive). Throws InputError naming
/// the file and listing the known extensions when it has none or an unknown one.
FileFormat format_from_path(const std::filesystem::path& path);

/// Encodings the PLY writers produce.
enum class PlyEncoding { kBinaryLittleEndian, kAscii };

}  // namespace aimpath::io
