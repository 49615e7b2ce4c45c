// PLY reader: ascii, binary_little_endian and binary_big_endian; any scalar type for any
// property; a vertex element with x, y, z (nx, ny, nz kept when all three are present);
// a face element with a vertex_indices or vertex_index list. Other elements and
// properties are parsed (to stay in step) and dropped.
#include <algorithm>
#include <array>
#include <optional>
#include <string>
#include <utility>

#include "binary.hpp"
#include "detail.hpp"

namespace aimpath::io::detail {
namespace {

struct PlyProperty {
  std::string name;
  Scalar type = Scalar::kFloat32;  // the item type for a list
  bool is_list = false;
  Scalar count_type = Scalar::kUint8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> props;
  std::size_t line = 0;
};

enum class PlyEncoding { kAscii, kBinaryLittle, kBinaryBig };

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::kAscii;
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;
  std::size_t body_first_line = 0;
  std::optional<std::pair<std::uint64_t, std::uint64_t>> grid;  // "comment aimpath grid W H"
};

constexpr std::string_view kKnownTypes =
    "char uchar short ushort int uint float double int8 uint8 int16 uint16 int32 uint32 float32 float64";

std::optional<Scalar> scalar_from_name(std::string_view s) {
  static constexpr std::array<std::pair<std::string_view, Scalar>, 16> kTypes{{
      {"char", Scalar::kInt8},     {"int8", Scalar::kInt8},       {"uchar", Scalar::kUint8},
      {"uint8", Scalar::kUint8},   {"short", Scalar::kInt16},     {"int16", Scalar::kInt16},
      {"ushort", Scalar::kUint16}, {"uint16", Scalar::kUint16},   {"int", Scalar::kInt32},
      {"int32", Scalar::kInt32},   {"uint", Scalar::kUint32},     {"uint32", Scalar::kUint32},
      {"float", Scalar::kFloat32}, {"float32", Scalar::kFloat32}, {"double", Scalar::kFloat64},
      {"float64", Scalar::kFloat64},
  }};
  for (const auto& [name, type] : kTypes)
    if (name == s) return type;
  return std::nullopt;
}

PlyHeader parse_header(const FileBuffer& file) {
  PlyHeader h;
  LineReader lines(file.bytes);
  std::string_view line;
  if (!lines.next(line) || line != "ply")
    fail(file, line_place(1), "not a PLY file: first line must be 'ply', found " + shown(line));
  bool have_format = false;
  std::vector<std::string_view> tok;
  auto type_of = [&](std::string_view name) {
    const auto t = scalar_from_name(name);
    if (!t) fail(file, line_place(lines.line_no()),
                 "unknown property type " + shown(name) + " (known: " + std::string(kKnownTypes) + ")");
    return *t;
  };
  while (true) {
    if (!lines.next(line)) fail(file, line_place(lines.line_no()), "header ends without 'end_header'");
    split_blanks(line, tok);
    if (tok.empty()) continue;
    const std::string place = line_place(lines.line_no());
    const std::string_view key = tok[0];
    if (key == "end_header") break;
    if (key == "comment" || key == "obj_info") {
      std::int64_t w = 0, hgt = 0;
      if (tok.size() == 5 && tok[1] == "aimpath" && tok[2] == "grid" && parse_int(tok[3], w) &&
          parse_int(tok[4], hgt) && w > 0 && hgt > 0)
        h.grid = {static_cast<std::uint64_t>(w), static_cast<std::uint64_t>(hgt)};
    } else if (key == "format") {
      if (tok.size() < 2) fail(file, place, "'format' without an encoding");
      if (tok[1] == "ascii") h.encoding = PlyEncoding::kAscii;
      else if (tok[1] == "binary_little_endian") h.encoding = PlyEncoding::kBinaryLittle;
      else if (tok[1] == "binary_big_endian") h.encoding = PlyEncoding::kBinaryBig;
      else fail(file, place, "unknown format " + shown(tok[1]) +
                                 " (known: ascii binary_little_endian binary_big_endian)");
      have_format = true;
    } else if (key == "element") {
      std::int64_t count = 0;
      if (tok.size() != 3) fail(file, place, "expected 'element <name> <count>'");
      if (!parse_int(tok[2], count) || count < 0)
        fail(file, place, "element " + shown(tok[1]) + ": count " + shown(tok[2]) + " is not a non-negative integer");
      for (const auto& e : h.elements)
        if (e.name == tok[1] && (e.name == "vertex" || e.name == "face"))
          fail(file, place, "element " + shown(tok[1]) + " declared twice");
      h.elements.push_back({std::string(tok[1]), static_cast<std::uint64_t>(count), {}, lines.line_no()});
    } else if (key == "property") {
      if (h.elements.empty()) fail(file, place, "'property' before any 'element'");
      PlyProperty p;
      if (tok.size() >= 2 && tok[1] == "list") {
        if (tok.size() != 5) fail(file, place, "expected 'property list <count type> <index type> <name>'");
        p.is_list = true;
        p.count_type = type_of(tok[2]);
        p.type = type_of(tok[3]);
        p.name = tok[4];
        if (!scalar_is_integer(p.count_type))
          fail(file, place, "list " + shown(p.name) + ": count type " + shown(tok[2]) + " is not an integer type");
      } else {
        if (tok.size() != 3) fail(file, place, "expected 'property <type> <name>'");
        p.type = type_of(tok[1]);
        p.name = tok[2];
      }
      h.elements.back().props.push_back(std::move(p));
    } else {
      fail(file, place, "unknown header keyword " + shown(key) +
                            " (known: format comment obj_info element property end_header)");
    }
  }
  if (!have_format) fail(file, line_place(lines.line_no()), "header has no 'format' line");
  h.body_offset = lines.offset();
  h.body_first_line = lines.line_no() + 1;
  return h;
}

// Where the reader's values go for one element.
struct ElementPlan {
  bool is_vertex = false;
  bool is_face = false;
  std::array<int, 6> coord_prop{-1, -1, -1, -1, -1, -1};  // x y z nx ny nz
  int index_list = -1;
};

ElementPlan plan_element(const FileBuffer& file, const PlyElement& e) {
  ElementPlan plan;
  plan.is_vertex = e.name == "vertex";
  plan.is_face = e.name == "face";
  static constexpr std::array<std::string_view, 6> kCoords{"x", "y", "z", "nx", "ny", "nz"};
  for (std::size_t i = 0; i < e.props.size(); ++i) {
    const PlyProperty& p = e.props[i];
    if (plan.is_vertex && !p.is_list) {
      for (std::size_t c = 0; c < kCoords.size(); ++c)
        if (p.name == kCoords[c]) plan.coord_prop[c] = static_cast<int>(i);
    }
    if (plan.is_face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
      if (!scalar_is_integer(p.type))
        fail(file, line_place(e.line), "face list " + shown(p.name) + ": index type is not an integer type");
      plan.index_list = static_cast<int>(i);
    }
  }
  if (plan.is_vertex) {
    for (int c = 0; c < 3; ++c)
      if (plan.coord_prop[c] < 0)
        fail(file, line_place(e.line), "element vertex has no property " + shown(kCoords[c]));
  }
  if (plan.is_face && plan.index_list < 0 && e.count > 0)
    fail(file, line_place(e.line), "element face has no list property 'vertex_indices' or 'vertex_index'");
  return plan;
}

const PlyElement* find_element(const PlyHeader& h, std::string_view name) {
  for (const auto& e : h.elements)
    if (e.name == name) return &e;
  return nullptr;
}

// Declared elements × their smallest encoding must fit in what follows the header; checked
// before anything is allocated, so a lying header cannot make us allocate beyond the file.
void check_fits(const FileBuffer& file, const PlyHeader& h) {
  const std::uint64_t left = file.bytes.size() - h.body_offset;
  std::uint64_t need = 0;
  for (const auto& e : h.elements) {
    std::uint64_t per = 0;
    for (const auto& p : e.props)
      per += h.encoding == PlyEncoding::kAscii ? 2 : scalar_size(p.is_list ? p.count_type : p.type);
    // Items with no properties hold nothing, so nothing bounds their count: refused.
    if (per == 0 && e.count > 0)
      fail(file, line_place(e.line),
           "element " + shown(e.name) + " declares " + std::to_string(e.count) + " items but no properties");
    if (per == 0) continue;
    if (e.count > (left + 1) / per || need + e.count * per > left + 1)
      fail(file, byte_place(h.body_offset),
           "element " + shown(e.name) + " declares " + std::to_string(e.count) + " elements of at least " +
               std::to_string(per) + " bytes each, but only " + std::to_string(left) +
               " bytes follow the header (file truncated or count wrong)");
    need += e.count * per;
  }
}

// A cursor over the body that yields one value at a time in either encoding.
class BodyReader {
 public:
  BodyReader(const FileBuffer& file, const PlyHeader& h)
      : file_(file), ascii_(h.encoding == PlyEncoding::kAscii),
        swap_(needs_swap(h.encoding == PlyEncoding::kBinaryBig)), pos_(h.body_offset),
        line_(h.body_first_line) {}

  // what() names the element and property for an error message.
  template <typename What>
  double read_double(Scalar t, const What& what) {
    if (ascii_) {
      const std::string_view tok = token(what);
      double v = 0;
      if (scalar_is_integer(t)) {
        std::int64_t i = 0;
        if (!parse_int(tok, i)) fail(file_, line_place(token_line_), what() + ": " + shown(tok) + " is not an integer");
        return static_cast<double>(i);
      }
      if (!parse_double(tok, v)) fail(file_, line_place(token_line_), what() + ": " + shown(tok) + " is not a number");
      return v;
    }
    const char* p = take(scalar_size(t), what);
    return load_double(p, t, swap_);
  }

  template <typename What>
  std::int64_t read_int(Scalar t, const What& what) {
    if (ascii_) {
      const std::string_view tok = token(what);
      std::int64_t i = 0;
      if (!parse_int(tok, i)) fail(file_, line_place(token_line_), what() + ": " + shown(tok) + " is not an integer");
      return i;
    }
    const char* p = take(scalar_size(t), what);
    return load_int(p, t, swap_);
  }

  // Skips n values of type t (binary: bounds-checked before the jump).
  template <typename What>
  void skip(Scalar t, std::uint64_t n, const What& what) {
    if (ascii_) {
      for (std::uint64_t i = 0; i < n; ++i) token(what);
      return;
    }
    const std::uint64_t bytes = n * scalar_size(t);
    if (n > remaining() || bytes > remaining()) ends(what);
    pos_ += bytes;
  }

  // Ensures n values of type t can follow (binary), so a list count cannot run past the end.
  template <typename What>
  void expect(Scalar t, std::uint64_t n, const What& what) {
    if (ascii_) {
      if (n > remaining()) ends(what);
      return;
    }
    if (n > remaining() || n * scalar_size(t) > remaining()) ends(what);
  }

  bool binary() const { return !ascii_; }
  bool swap() const { return swap_; }

  // Binary: the next n bytes as one block (bounds-checked).
  template <typename What>
  const char* take_block(std::uint64_t n, const What& what) {
    if (remaining() < n) ends(what);
    return take(static_cast<std::size_t>(n), what);
  }

  std::string place() const { return ascii_ ? line_place(line_) : byte_place(pos_); }
  std::string value_place() const { return ascii_ ? line_place(token_line_) : byte_place(value_pos_); }
  std::uint64_t remaining() const { return file_.bytes.size() - pos_; }

  // What is left once every element is read: trailing bytes, or (ascii) extra tokens.
  std::size_t trailing() {
    if (!ascii_) return remaining();
    std::size_t n = 0;
    std::string_view tok;
    while (next_token(tok)) ++n;
    return n;
  }

 private:
  template <typename What>
  [[noreturn]] void ends(const What& what) {
    // ascii: the last line with a value, not the empty line after the final newline.
    fail(file_, ascii_ && token_line_ > 0 ? line_place(token_line_) : place(), what() + ": file ends");
  }

  template <typename What>
  const char* take(std::size_t n, const What& what) {
    if (remaining() < n) ends(what);
    value_pos_ = pos_;
    const char* p = file_.bytes.data() + pos_;
    pos_ += n;
    return p;
  }

  bool next_token(std::string_view& tok) {
    const std::string& b = file_.bytes;
    while (pos_ < b.size() && (is_space(b[pos_]) || b[pos_] == '\n')) {
      if (b[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= b.size()) return false;
    const std::size_t start = pos_;
    while (pos_ < b.size() && !is_space(b[pos_]) && b[pos_] != '\n') ++pos_;
    tok = std::string_view(b).substr(start, pos_ - start);
    token_line_ = line_;
    return true;
  }

  template <typename What>
  std::string_view token(const What& what) {
    std::string_view tok;
    if (!next_token(tok)) ends(what);
    return tok;
  }

  const FileBuffer& file_;
  bool ascii_;
  bool swap_;
  std::size_t pos_;
  std::size_t line_;
  std::size_t token_line_ = 0;
  std::size_t value_pos_ = 0;
};

}  // namespace

bool ply_has_faces(const FileBuffer& file) {
  const PlyHeader h = parse_header(file);
  const PlyElement* face = find_element(h, "face");
  if (face == nullptr || face->count == 0) return false;
  plan_element(file, *face);  // a face element without an index list is malformed
  return true;
}

RawData read_ply(const FileBuffer& file, bool want_faces) {
  const PlyHeader h = parse_header(file);
  const PlyElement* vertex = find_element(h, "vertex");
  if (vertex == nullptr) fail(file, line_place(h.body_first_line - 1), "header declares no 'vertex' element");
  std::vector<ElementPlan> plans;
  for (const auto& e : h.elements) plans.push_back(plan_element(file, e));
  check_fits(file, h);

  RawData raw;
  const std::uint64_t num_vertices = vertex->count;
  if (want_faces && num_vertices > UINT32_MAX)
    fail(file, line_place(vertex->line), "more vertices than 32-bit face indices can address");
  const auto& vplan = plans[static_cast<std::size_t>(vertex - h.elements.data())];
  const bool has_normals = vplan.coord_prop[3] >= 0 && vplan.coord_prop[4] >= 0 && vplan.coord_prop[5] >= 0;

  BodyReader body(file, h);
  for (std::size_t ei = 0; ei < h.elements.size(); ++ei) {
    const PlyElement& e = h.elements[ei];
    const ElementPlan& plan = plans[ei];
    const bool keep_faces = plan.is_face && want_faces;
    if (plan.is_vertex) {
      raw.points.reserve(e.count);
      if (has_normals) raw.normals.reserve(e.count);
    }
    if (keep_faces) raw.starts.reserve(e.count + 1);
    // Binary elements without lists have a fixed size: one bounds check for the whole
    // block and the coordinate offsets worked out once, not per value.
    const bool fixed = body.binary() && std::none_of(e.props.begin(), e.props.end(),
                                                     [](const PlyProperty& p) { return p.is_list; });
    if (fixed) {
      std::uint64_t size = 0;
      for (const auto& p : e.props) size += scalar_size(p.type);
      if (size == 0) continue;
      const char* block = body.take_block(e.count <= UINT64_MAX / size ? e.count * size : UINT64_MAX, [&] {
        return "element " + e.name + ": " + std::to_string(e.count) + " elements of " + std::to_string(size) +
               " bytes";
      });
      if (!plan.is_vertex) continue;
      std::array<std::size_t, 6> offset{};
      std::array<Scalar, 6> type{};
      for (int c = 0; c < (has_normals ? 6 : 3); ++c) {
        const auto pi = static_cast<std::size_t>(plan.coord_prop[static_cast<std::size_t>(c)]);
        for (std::size_t q = 0; q < pi; ++q) offset[static_cast<std::size_t>(c)] += scalar_size(e.props[q].type);
        type[static_cast<std::size_t>(c)] = e.props[pi].type;
      }
      const bool swap = body.swap();
      for (std::uint64_t k = 0; k < e.count; ++k) {
        const char* p = block + k * size;
        raw.points.emplace_back(load_double(p + offset[0], type[0], swap), load_double(p + offset[1], type[1], swap),
                                load_double(p + offset[2], type[2], swap));
        if (has_normals)
          raw.normals.emplace_back(load_double(p + offset[3], type[3], swap), load_double(p + offset[4], type[4], swap),
                                   load_double(p + offset[5], type[5], swap));
      }
      continue;
    }
    for (std::uint64_t k = 0; k < e.count; ++k) {
      std::array<double, 6> c{0, 0, 0, 0, 0, 0};
      for (std::size_t pi = 0; pi < e.props.size(); ++pi) {
        const PlyProperty& p = e.props[pi];
        auto what = [&] {
          return "element " + e.name + " " + std::to_string(k) + " of " + std::to_string(e.count) +
                 ": property " + p.name;
        };
        if (!p.is_list) {
          if (plan.is_vertex) {
            const double v = body.read_double(p.type, what);
            for (int ci = 0; ci < 6; ++ci)
              if (plan.coord_prop[ci] == static_cast<int>(pi)) c[ci] = v;
          } else {
            body.skip(p.type, 1, what);
          }
          continue;
        }
        const std::int64_t n = body.read_int(p.count_type, what);
        if (n < 0) fail(file, body.value_place(), what() + ": negative list count " + std::to_string(n));
        const auto count = static_cast<std::uint64_t>(n);
        if (!(keep_faces && plan.index_list == static_cast<int>(pi))) {
          body.skip(p.type, count, what);
          continue;
        }
        body.expect(p.type, count, what);
        for (std::uint64_t j = 0; j < count; ++j) {
          const std::int64_t idx = body.read_int(p.type, what);
          if (idx < 0 || static_cast<std::uint64_t>(idx) >= num_vertices)
            fail(file, body.value_place(),
                 "face " + std::to_string(k) + " of " + std::to_string(e.count) + ": vertex index " +
                     std::to_string(idx) + " out of range (" + std::to_string(num_vertices) + " vertices)");
          raw.corners.push_back(static_cast<std::uint32_t>(idx));
        }
        raw.starts.push_back(raw.corners.size());
      }
      if (plan.is_vertex) {
        raw.points.emplace_back(c[0], c[1], c[2]);
        if (has_normals) raw.normals.emplace_back(c[3], c[4], c[5]);
      }
    }
  }
  if (const std::size_t extra = body.trailing(); extra > 0)
    raw.warnings.push_back(file.name + ": " + std::to_string(extra) +
                           (h.encoding == PlyEncoding::kAscii ? " values" : " bytes") +
                           " after the last element ignored");
  raw.width = raw.points.size();
  if (h.grid && h.grid->second > 1 && h.grid->first * h.grid->second == raw.points.size()) {
    raw.width = h.grid->first;
    raw.height = h.grid->second;
  }
  return raw;
}

}  // namespace aimpath::io::detail
