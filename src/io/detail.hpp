// Internal to the io stage: the whole file in memory, error messages with a place, the
// text scanning every text format shares, and the raw result every reader fills.
#pragma once

#include <charconv>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath::io::detail {

/// A file's bytes and the name used in messages.
struct FileBuffer {
  std::string name;
  std::string bytes;
  bool complete = true;  // false when only a prefix was read (max_bytes)
};

/// Reads a file (at most max_bytes of it). Throws IoError when it is missing, a folder or
/// unreadable.
FileBuffer read_file(const std::filesystem::path& path, std::size_t max_bytes = SIZE_MAX);

/// Throws InputError "name: place: what" (place omitted when empty).
[[noreturn]] void fail(const FileBuffer& file, const std::string& place, const std::string& what);

inline std::string line_place(std::size_t line) { return "line " + std::to_string(line); }
inline std::string byte_place(std::size_t offset) { return "byte " + std::to_string(offset); }

/// What a reader found, in the file's frame S, before cleaning and the load transform.
struct RawData {
  std::vector<Vec3> points;
  std::vector<Vec3> normals;  // empty or one per point
  std::size_t width = 0;
  std::size_t height = 1;  // > 1: organized grid, NaN points kept in place
  // Polygons, indices already checked against points.size(): polygon k holds
  // corners[starts[k] .. starts[k+1]).
  std::vector<std::uint32_t> corners;
  std::vector<std::size_t> starts{0};
  std::vector<std::string> warnings;
  Vec3 sensor_S = Vec3::Zero();  // the sensor's origin in S (PCD VIEWPOINT), else S's origin

  std::size_t num_polygons() const { return starts.size() - 1; }
};

// Readers. want_faces = false lets a reader skip building polygons it would discard.
RawData read_ply(const FileBuffer& file, bool want_faces);
bool ply_has_faces(const FileBuffer& file);  // parses the header only
RawData read_pcd(const FileBuffer& file);
RawData read_xyz(const FileBuffer& file);
RawData read_obj(const FileBuffer& file, bool want_faces);
RawData read_stl(const FileBuffer& file);

// ---- text scanning ----

/// Parses a whole token as a double (from_chars: locale-free; "nan"/"inf" accepted; a
/// leading '+' allowed).
inline bool parse_double(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

/// Parses a whole token as a signed 64-bit integer.
inline bool parse_int(std::string_view s, std::int64_t& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

/// Splits text into lines ("\n" or "\r\n"), counting from line 1.
class LineReader {
 public:
  explicit LineReader(std::string_view text, std::size_t first_line = 1)
      : text_(text), next_line_(first_line) {}
  /// The next line without its end of line; false at the end of the text.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t eol = text_.find('\n', pos_);
    const std::size_t end = eol == std::string_view::npos ? text_.size() : eol;
    line = text_.substr(pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = eol == std::string_view::npos ? text_.size() : eol + 1;
    line_no_ = next_line_++;
    return true;
  }
  std::size_t line_no() const { return line_no_; }  // of the line last returned
  std::size_t offset() const { return pos_; }       // of the next line

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t next_line_;
  std::size_t line_no_ = 0;
};

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

/// Splits on runs of blanks (space, tab).
inline void split_blanks(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
}

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

/// A token quoted for a message, cut to a readable length.
std::string shown(std::string_view token);

}  // namespace aimpath::io::detail
