// Wavefront OBJ: `v x y z [w | r g b]` and `f` with v, v/vt, v//vn or v/vt/vn corners,
// 1-based or negative (relative to the vertices so far). Every other statement (vt, vn,
// g, o, s, usemtl, mtllib, l, p) is ignored: only positions and faces are used.
#include <string>

#include "detail.hpp"

namespace aimpath::io::detail {

RawData read_obj(const FileBuffer& file, bool want_faces) {
  RawData raw;
  std::vector<std::size_t> polygon_line;  // for messages about forward references
  LineReader lines(file.bytes);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::size_t faces = 0;
  while (lines.next(line)) {
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    split_blanks(line, tok);
    if (tok.empty()) continue;
    const std::string place = line_place(lines.line_no());
    if (tok[0] == "v") {
      if (tok.size() < 4) fail(file, place, "vertex needs x y z, found " + std::to_string(tok.size() - 1) + " values");
      Vec3 p;
      for (int c = 0; c < 3; ++c)
        if (!parse_double(tok[static_cast<std::size_t>(c) + 1], p[c]))
          fail(file, place, std::string("vertex ") + "xyz"[c] + " = " + shown(tok[static_cast<std::size_t>(c) + 1]) +
                                " is not a number");
      raw.points.push_back(p);
    } else if (tok[0] == "f") {
      const std::string face = "face " + std::to_string(faces++);
      if (!want_faces) continue;
      if (tok.size() < 2) fail(file, place, face + ": no vertices");
      for (std::size_t i = 1; i < tok.size(); ++i) {
        const std::string_view corner = tok[i];
        const std::string_view v = corner.substr(0, corner.find('/'));
        std::int64_t idx = 0;
        if (!parse_int(v, idx) || idx == 0)
          fail(file, place, face + ": corner " + shown(corner) + " does not start with a vertex index (1-based or negative)");
        const auto n = static_cast<std::int64_t>(raw.points.size());
        if (idx < 0) {
          if (-idx > n)
            fail(file, place, face + ": relative vertex index " + std::to_string(idx) + " reaches before the first vertex (" +
                                  std::to_string(n) + " vertices so far)");
          idx = n + idx;
        } else {
          idx -= 1;
        }
        if (idx > static_cast<std::int64_t>(UINT32_MAX))
          fail(file, place, face + ": vertex index " + std::to_string(idx + 1) + " out of range");
        raw.corners.push_back(static_cast<std::uint32_t>(idx));
      }
      raw.starts.push_back(raw.corners.size());
      polygon_line.push_back(lines.line_no());
    }
  }
  // A positive index may name a vertex defined later in the file; check at the end.
  for (std::size_t k = 0; k < raw.num_polygons(); ++k)
    for (std::size_t j = raw.starts[k]; j < raw.starts[k + 1]; ++j)
      if (raw.corners[j] >= raw.points.size())
        fail(file, line_place(polygon_line[k]),
             "face " + std::to_string(k) + ": vertex index " + std::to_string(raw.corners[j] + 1ull) +
                 " out of range (" + std::to_string(raw.points.size()) + " vertices)");
  raw.width = raw.points.size();
  return raw;
}

}  // namespace aimpath::io::detail
