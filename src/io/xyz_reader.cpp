// XYZ / CSV / TXT: one point per line, values separated by commas, or else by blanks;
// `#` starts a comment; an optional first line of column names (x, y, z found by name,
// case-insensitive); without one, x, y, z are the first three columns. Extra columns
// (intensity, colour) are ignored.
#include <algorithm>
#include <array>
#include <string>

#include "detail.hpp"

namespace aimpath::io::detail {
namespace {

void split_fields(std::string_view line, std::vector<std::string_view>& out) {
  if (line.find(',') == std::string_view::npos) {
    split_blanks(line, out);
    return;
  }
  out.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

RawData read_xyz(const FileBuffer& file) {
  RawData raw;
  std::array<std::size_t, 3> col{0, 1, 2};
  std::size_t needed = 3;
  bool first = true;
  LineReader lines(file.bytes);
  std::string_view line;
  std::vector<std::string_view> tok;
  while (lines.next(line)) {
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    line = trim(line);
    if (line.empty()) continue;
    split_fields(line, tok);
    const std::string place = line_place(lines.line_no());
    double v = 0;
    if (first) {
      first = false;
      if (!parse_double(tok[0], v)) {  // a header line of column names
        for (int c = 0; c < 3; ++c) {
          const std::string name(1, "xyz"[c]);
          const auto it = std::find_if(tok.begin(), tok.end(), [&](std::string_view t) { return lower(t) == name; });
          if (it == tok.end())
            fail(file, place, "header line has no column named '" + name + "' (expected names such as x,y,z)");
          col[static_cast<std::size_t>(c)] = static_cast<std::size_t>(it - tok.begin());
        }
        needed = *std::max_element(col.begin(), col.end()) + 1;
        continue;
      }
    }
    if (tok.size() < needed)
      fail(file, place, "expected at least " + std::to_string(needed) + " values, found " + std::to_string(tok.size()));
    Vec3 p;
    for (int c = 0; c < 3; ++c) {
      const std::string_view t = tok[col[static_cast<std::size_t>(c)]];
      if (!parse_double(t, p[c]))
        fail(file, place, "column " + std::to_string(col[static_cast<std::size_t>(c)] + 1) + " (" + "xyz"[c] +
                              "): " + shown(t) + " is not a number");
    }
    raw.points.push_back(p);
  }
  raw.width = raw.points.size();
  return raw;
}

}  // namespace aimpath::io::detail
