// STL, ascii and binary. Binary is recognised by its size (80-byte header, uint32 n,
// 50 bytes per triangle: 84 + 50·n), not by the word "solid", which many binary
// exporters put in their header. STL stores each triangle's corners by value; corners at
// exactly equal positions are merged into one vertex so the mesh has connectivity.
#include <array>
#include <bit>
#include <string>
#include <unordered_map>

#include "binary.hpp"
#include "detail.hpp"

namespace aimpath::io::detail {
namespace {

class Welder {
 public:
  explicit Welder(RawData& raw) : raw_(raw) {}
  std::uint32_t add(const Vec3& p) {
    // +0.0 turns -0.0 into +0.0, so the two zeros merge.
    const std::array<std::uint64_t, 3> key{std::bit_cast<std::uint64_t>(p.x() + 0.0),
                                           std::bit_cast<std::uint64_t>(p.y() + 0.0),
                                           std::bit_cast<std::uint64_t>(p.z() + 0.0)};
    const auto [it, inserted] = index_.try_emplace(key, static_cast<std::uint32_t>(raw_.points.size()));
    if (inserted) raw_.points.push_back(p);
    return it->second;
  }

 private:
  struct KeyHash {
    std::size_t operator()(const std::array<std::uint64_t, 3>& k) const {
      std::uint64_t h = 1469598103934665603ull;
      for (std::uint64_t v : k) h = (h ^ v) * 1099511628211ull;
      return static_cast<std::size_t>(h ^ (h >> 29));
    }
  };
  RawData& raw_;
  std::unordered_map<std::array<std::uint64_t, 3>, std::uint32_t, KeyHash> index_;
};

constexpr std::size_t kHeader = 84;
constexpr std::size_t kTriangle = 50;

void read_binary(const FileBuffer& file, std::uint32_t n, RawData& raw) {
  Welder weld(raw);
  const bool swap = needs_swap(false);
  raw.corners.reserve(3 * std::size_t{n});
  raw.starts.reserve(std::size_t{n} + 1);
  for (std::size_t t = 0; t < n; ++t) {
    const char* p = file.bytes.data() + kHeader + t * kTriangle + 12;  // past the facet normal
    for (int c = 0; c < 3; ++c, p += 12) {
      const Vec3 v(load_double(p, Scalar::kFloat32, swap), load_double(p + 4, Scalar::kFloat32, swap),
                   load_double(p + 8, Scalar::kFloat32, swap));
      raw.corners.push_back(weld.add(v));
    }
    raw.starts.push_back(raw.corners.size());
  }
}

void read_ascii(const FileBuffer& file, RawData& raw) {
  enum class State { kTop, kSolid, kFacet, kLoop, kEndLoop };
  State state = State::kTop;
  Welder weld(raw);
  LineReader lines(file.bytes);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::size_t loop_start = 0;
  auto expected = [&](const std::string& what) {
    fail(file, line_place(lines.line_no()), "expected " + what + ", found " + shown(tok[0]));
  };
  while (lines.next(line)) {
    split_blanks(line, tok);
    if (tok.empty()) continue;
    const std::string_view key = tok[0];
    switch (state) {
      case State::kTop:
        if (key != "solid") expected("'solid'");
        state = State::kSolid;
        break;
      case State::kSolid:
        if (key == "endsolid") state = State::kTop;
        else if (key == "facet") state = State::kFacet;
        else expected("'facet' or 'endsolid'");
        break;
      case State::kFacet:
        if (key != "outer" || tok.size() < 2 || tok[1] != "loop") expected("'outer loop'");
        loop_start = raw.corners.size();
        state = State::kLoop;
        break;
      case State::kLoop:
        if (key == "vertex") {
          Vec3 v;
          if (tok.size() != 4) fail(file, line_place(lines.line_no()), "vertex needs x y z");
          for (int c = 0; c < 3; ++c)
            if (!parse_double(tok[static_cast<std::size_t>(c) + 1], v[c]))
              fail(file, line_place(lines.line_no()), std::string("vertex ") + "xyz"[c] + " = " +
                                                          shown(tok[static_cast<std::size_t>(c) + 1]) + " is not a number");
          raw.corners.push_back(weld.add(v));
        } else if (key == "endloop") {
          if (raw.corners.size() - loop_start < 3)
            fail(file, line_place(lines.line_no()), "facet " + std::to_string(raw.num_polygons()) + " has " +
                                                        std::to_string(raw.corners.size() - loop_start) +
                                                        " vertices, needs 3");
          state = State::kEndLoop;
        } else {
          expected("'vertex' or 'endloop'");
        }
        break;
      case State::kEndLoop:
        if (key != "endfacet") expected("'endfacet'");
        raw.starts.push_back(raw.corners.size());
        state = State::kSolid;
        break;
    }
  }
  if (state == State::kSolid)
    raw.warnings.push_back(file.name + ": ascii STL ends without 'endsolid'");
  else if (state != State::kTop)
    fail(file, line_place(lines.line_no()), "file ends inside facet " + std::to_string(raw.num_polygons()));
}

}  // namespace

RawData read_stl(const FileBuffer& file) {
  RawData raw;
  const std::size_t size = file.bytes.size();
  if (size >= kHeader) {
    const std::uint32_t n = load_bits<std::uint32_t>(file.bytes.data() + 80, needs_swap(false));
    if (kHeader + kTriangle * std::uint64_t{n} == size) {
      read_binary(file, n, raw);
      raw.width = raw.points.size();
      return raw;
    }
  }
  std::string_view head = trim(std::string_view(file.bytes).substr(0, 1024));
  while (!head.empty() && head.front() == '\n') head = trim(head.substr(1));
  const bool says_solid = head.substr(0, 5) == "solid";
  // A binary header may begin with "solid" too; NUL bytes mean it is binary after all.
  const bool has_nul = std::string_view(file.bytes).substr(0, 1024).find('\0') != std::string_view::npos;
  if (!says_solid || has_nul) {
    if (size < kHeader)
      fail(file, byte_place(0), "not an STL: " + std::to_string(size) +
                                    " bytes, shorter than a binary header (84), and not ascii ('solid')");
    const std::uint32_t n = load_bits<std::uint32_t>(file.bytes.data() + 80, needs_swap(false));
    fail(file, byte_place(80), "binary STL declares " + std::to_string(n) + " triangles, which need 84 + 50 x " +
                                   std::to_string(n) + " = " + std::to_string(kHeader + kTriangle * std::uint64_t{n}) +
                                   " bytes, but the file has " + std::to_string(size) + " (truncated?)");
  }
  read_ascii(file, raw);
  raw.width = raw.points.size();
  return raw;
}

}  // namespace aimpath::io::detail
