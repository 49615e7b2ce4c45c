// PCD reader (PCL's format, v0.5–0.7): ascii, binary (point by point) and
// binary_compressed (LZF over the fields stored one after another: all x, then all y, …).
// Fields other than x, y, z are skipped; VIEWPOINT's translation is the sensor's origin.
#include <liblzf/lzf.h>

#include <array>
#include <cmath>
#include <optional>
#include <string>

#include "binary.hpp"
#include "detail.hpp"

namespace aimpath::io::detail {
namespace {

// One LZF back-reference of 3 bytes expands to at most 264 bytes: no valid stream
// inflates more than this, so a larger declared size is a lie we need not allocate for.
constexpr std::uint64_t kLzfMaxExpansion = 88;

struct PcdField {
  std::string name;
  std::size_t size = 0;
  char type = 'F';
  std::size_t count = 1;
  Scalar scalar = Scalar::kFloat32;
};

enum class PcdData { kAscii, kBinary, kBinaryCompressed };

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t width = 0, height = 1, points = 0;
  PcdData data = PcdData::kAscii;
  std::size_t body_offset = 0;
  std::size_t body_first_line = 0;
  std::array<int, 3> xyz{-1, -1, -1};
  std::size_t point_size = 0;   // bytes of one point, all fields
  std::size_t point_values = 0; // values of one point (ascii)
  Vec3 viewpoint = Vec3::Zero();  // VIEWPOINT's translation: the sensor's origin in S
};

std::optional<Scalar> scalar_of(char type, std::size_t size) {
  if (type == 'F') {
    if (size == 4) return Scalar::kFloat32;
    if (size == 8) return Scalar::kFloat64;
  } else if (type == 'I' || type == 'U') {
    const bool u = type == 'U';
    switch (size) {
      case 1: return u ? Scalar::kUint8 : Scalar::kInt8;
      case 2: return u ? Scalar::kUint16 : Scalar::kInt16;
      case 4: return u ? Scalar::kUint32 : Scalar::kInt32;
      case 8: return u ? Scalar::kUint64 : Scalar::kInt64;
      default: break;
    }
  }
  return std::nullopt;
}

PcdHeader parse_header(const FileBuffer& file) {
  PcdHeader h;
  LineReader lines(file.bytes);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::vector<std::string_view> sizes, types, counts;
  std::size_t sizes_line = 0, types_line = 0, counts_line = 0;
  bool have_fields = false, have_width = false, have_points = false, have_data = false;
  std::size_t header_line = 0;
  auto uint_value = [&](std::string_view key, const std::string& place) {
    std::int64_t v = 0;
    if (tok.size() != 2 || !parse_int(tok[1], v) || v < 0)
      fail(file, place, key == "POINTS" || key == "WIDTH" || key == "HEIGHT"
                            ? std::string(key) + " must be one non-negative integer"
                            : std::string(key) + ": bad value");
    return static_cast<std::uint64_t>(v);
  };
  while (!have_data) {
    if (!lines.next(line))
      fail(file, line_place(lines.line_no()), "header ends without a DATA line (not a PCD file?)");
    split_blanks(line, tok);
    if (tok.empty() || tok[0].front() == '#') continue;
    const std::string place = line_place(lines.line_no());
    header_line = lines.line_no();
    const std::string_view key = tok[0];
    if (key == "VERSION") {
      continue;
    } else if (key == "VIEWPOINT") {
      // tx ty tz qw qx qy qz: the sensor's pose in the file's frame; its origin is kept.
      if (tok.size() != 8) fail(file, place, "VIEWPOINT: expected 7 numbers (tx ty tz qw qx qy qz), found " +
                                                 std::to_string(tok.size() - 1));
      for (int k = 0; k < 3; ++k)
        if (!parse_double(tok[static_cast<std::size_t>(k) + 1], h.viewpoint[k]) || !std::isfinite(h.viewpoint[k]))
          fail(file, place, "VIEWPOINT: " + shown(tok[static_cast<std::size_t>(k) + 1]) + " is not a finite number");
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      for (std::size_t i = 1; i < tok.size(); ++i) h.fields.push_back({std::string(tok[i])});
      have_fields = true;
    } else if (key == "SIZE") {
      sizes.assign(tok.begin() + 1, tok.end());
      sizes_line = lines.line_no();
    } else if (key == "TYPE") {
      types.assign(tok.begin() + 1, tok.end());
      types_line = lines.line_no();
    } else if (key == "COUNT") {
      counts.assign(tok.begin() + 1, tok.end());
      counts_line = lines.line_no();
    } else if (key == "WIDTH") {
      h.width = uint_value(key, place);
      have_width = true;
    } else if (key == "HEIGHT") {
      h.height = uint_value(key, place);
    } else if (key == "POINTS") {
      h.points = uint_value(key, place);
      have_points = true;
    } else if (key == "DATA") {
      if (tok.size() != 2) fail(file, place, "expected 'DATA ascii|binary|binary_compressed'");
      if (tok[1] == "ascii") h.data = PcdData::kAscii;
      else if (tok[1] == "binary") h.data = PcdData::kBinary;
      else if (tok[1] == "binary_compressed") h.data = PcdData::kBinaryCompressed;
      else fail(file, place, "unknown DATA encoding " + shown(tok[1]) + " (known: ascii binary binary_compressed)");
      have_data = true;
    } else {
      fail(file, place, "unknown header keyword " + shown(key) +
                            " (known: VERSION FIELDS SIZE TYPE COUNT WIDTH HEIGHT VIEWPOINT POINTS DATA)");
    }
  }
  const std::string data_place = line_place(header_line);
  if (!have_fields || h.fields.empty()) fail(file, data_place, "header has no FIELDS line");
  const std::size_t nf = h.fields.size();
  if (sizes.size() != nf)
    fail(file, line_place(sizes_line ? sizes_line : header_line),
         "SIZE lists " + std::to_string(sizes.size()) + " values for " + std::to_string(nf) + " FIELDS");
  if (types.size() != nf)
    fail(file, line_place(types_line ? types_line : header_line),
         "TYPE lists " + std::to_string(types.size()) + " values for " + std::to_string(nf) + " FIELDS");
  if (!counts.empty() && counts.size() != nf)
    fail(file, line_place(counts_line), "COUNT lists " + std::to_string(counts.size()) + " values for " +
                                            std::to_string(nf) + " FIELDS");
  for (std::size_t i = 0; i < nf; ++i) {
    PcdField& f = h.fields[i];
    std::int64_t size = 0, count = 1;
    if (!parse_int(sizes[i], size) || size <= 0)
      fail(file, line_place(sizes_line), "field " + shown(f.name) + ": SIZE " + shown(sizes[i]) + " is not a positive integer");
    if (!counts.empty() && (!parse_int(counts[i], count) || count <= 0 || count > (1 << 20)))
      fail(file, line_place(counts_line), "field " + shown(f.name) + ": COUNT " + shown(counts[i]) + " is not a positive integer");
    if (types[i].size() != 1)
      fail(file, line_place(types_line), "field " + shown(f.name) + ": TYPE " + shown(types[i]) + " (known: F I U)");
    const auto scalar = scalar_of(types[i][0], static_cast<std::size_t>(size));
    if (!scalar)
      fail(file, line_place(types_line), "field " + shown(f.name) + ": TYPE " + shown(types[i]) + " with SIZE " +
                                             std::to_string(size) + " (known: F 4|8, I 1|2|4|8, U 1|2|4|8)");
    f.size = static_cast<std::size_t>(size);
    f.type = types[i][0];
    f.count = static_cast<std::size_t>(count);
    f.scalar = *scalar;
    for (int c = 0; c < 3; ++c)
      if (f.name == std::string_view("xyz").substr(static_cast<std::size_t>(c), 1)) h.xyz[c] = static_cast<int>(i);
    h.point_size += f.size * f.count;
    h.point_values += f.count;
  }
  for (int c = 0; c < 3; ++c) {
    if (h.xyz[c] < 0)
      fail(file, data_place, std::string("FIELDS has no '") + "xyz"[c] + "' field");
    if (h.fields[static_cast<std::size_t>(h.xyz[c])].count != 1)
      fail(file, data_place, std::string("field '") + "xyz"[c] + "' must have COUNT 1");
  }
  if (!have_width) fail(file, data_place, "header has no WIDTH line");
  if (h.height == 0) fail(file, data_place, "HEIGHT 0");
  if (h.height > 0 && h.width > UINT64_MAX / h.height)
    fail(file, data_place, "WIDTH x HEIGHT overflows");
  if (!have_points) h.points = h.width * h.height;
  if (h.width * h.height != h.points)
    fail(file, data_place, "WIDTH x HEIGHT = " + std::to_string(h.width) + " x " + std::to_string(h.height) +
                               " = " + std::to_string(h.width * h.height) + " but POINTS = " +
                               std::to_string(h.points));
  h.body_offset = lines.offset();
  h.body_first_line = lines.line_no() + 1;
  return h;
}

// Copies x, y, z out of decoded binary data: AoS (point by point) or SoA (field by field).
void extract_binary(const PcdHeader& h, const char* data, bool soa, RawData& raw) {
  std::array<std::size_t, 3> base{}, stride{};
  for (int c = 0; c < 3; ++c) {
    const auto fi = static_cast<std::size_t>(h.xyz[c]);
    std::size_t offset = 0;
    for (std::size_t g = 0; g < fi; ++g) offset += h.fields[g].size * h.fields[g].count;
    base[c] = soa ? offset * h.points : offset;
    stride[c] = soa ? h.fields[fi].size : h.point_size;
  }
  const bool swap = needs_swap(false);
  raw.points.resize(h.points);
  for (std::size_t i = 0; i < h.points; ++i)
    for (int c = 0; c < 3; ++c)
      raw.points[i][c] = load_double(data + base[c] + i * stride[c],
                                     h.fields[static_cast<std::size_t>(h.xyz[c])].scalar, swap);
}

}  // namespace

RawData read_pcd(const FileBuffer& file) {
  const PcdHeader h = parse_header(file);
  RawData raw;
  raw.sensor_S = h.viewpoint;
  const std::uint64_t left = file.bytes.size() - h.body_offset;
  const std::string body_place = byte_place(h.body_offset);
  const std::string n_points = std::to_string(h.points);
  if (h.data == PcdData::kAscii) {
    // Each value is at least one character and a separator.
    if (h.points > (left + 1) / (2 * h.point_values))
      fail(file, body_place, "POINTS " + n_points + " of " + std::to_string(h.point_values) +
                                 " values cannot fit in the " + std::to_string(left) + " bytes that follow");
    raw.points.reserve(h.points);
    LineReader lines(std::string_view(file.bytes).substr(h.body_offset), h.body_first_line);
    std::string_view line;
    std::vector<std::string_view> tok;
    while (raw.points.size() < h.points) {
      if (!lines.next(line))
        fail(file, line_place(lines.line_no() + 1),
             "file ends after " + std::to_string(raw.points.size()) + " of " + n_points + " points");
      split_blanks(line, tok);
      if (tok.empty()) continue;
      const std::string place = line_place(lines.line_no());
      const std::string point = "point " + std::to_string(raw.points.size()) + " of " + n_points;
      if (tok.size() != h.point_values)
        fail(file, place, point + ": expected " + std::to_string(h.point_values) + " values, found " +
                              std::to_string(tok.size()));
      Vec3 p;
      for (int c = 0; c < 3; ++c) {
        std::size_t col = 0;
        for (int g = 0; g < h.xyz[c]; ++g) col += h.fields[static_cast<std::size_t>(g)].count;
        if (!parse_double(tok[col], p[c]))
          fail(file, place, point + ": " + "xyz"[c] + " = " + shown(tok[col]) + " is not a number");
      }
      raw.points.push_back(p);
    }
    std::size_t extra = 0;
    while (lines.next(line)) extra += trim(line).empty() ? 0 : 1;
    if (extra > 0) raw.warnings.push_back(file.name + ": " + std::to_string(extra) + " lines after the last point ignored");
  } else if (h.data == PcdData::kBinary) {
    if (h.points > left / h.point_size)
      fail(file, body_place, "POINTS " + n_points + " of " + std::to_string(h.point_size) + " bytes need " +
                                 std::to_string(h.points * h.point_size) + " bytes, but only " +
                                 std::to_string(left) + " follow the header (file truncated?)");
    extract_binary(h, file.bytes.data() + h.body_offset, false, raw);
    if (const std::uint64_t extra = left - h.points * h.point_size; extra > 0)
      raw.warnings.push_back(file.name + ": " + std::to_string(extra) + " bytes after the last point ignored");
  } else {
    if (left < 8) fail(file, body_place, "file ends inside the compressed-data sizes (8 bytes)");
    const char* p = file.bytes.data() + h.body_offset;
    const std::uint32_t compressed = load_bits<std::uint32_t>(p, needs_swap(false));
    const std::uint32_t uncompressed = load_bits<std::uint32_t>(p + 4, needs_swap(false));
    if (h.points > UINT32_MAX / h.point_size)
      fail(file, body_place, "POINTS " + n_points + " of " + std::to_string(h.point_size) +
                                 " bytes exceed what binary_compressed can hold (4 GiB)");
    const std::uint64_t expected = h.points * h.point_size;
    if (compressed > left - 8)
      fail(file, body_place, "compressed size " + std::to_string(compressed) + " but only " +
                                 std::to_string(left - 8) + " bytes follow (file truncated?)");
    if (uncompressed != expected)
      fail(file, byte_place(h.body_offset + 4),
           "uncompressed size " + std::to_string(uncompressed) + " does not match POINTS x point size = " +
               n_points + " x " + std::to_string(h.point_size) + " = " + std::to_string(expected));
    if (uncompressed > kLzfMaxExpansion * compressed)
      fail(file, byte_place(h.body_offset + 4),
           "uncompressed size " + std::to_string(uncompressed) + " is more than LZF can expand " +
               std::to_string(compressed) + " compressed bytes to (bad LZF data)");
    if (expected > 0) {
      std::vector<char> decoded(expected);
      const unsigned n = lzf_decompress(p + 8, compressed, decoded.data(), static_cast<unsigned>(expected));
      if (n != expected)
        fail(file, byte_place(h.body_offset + 8),
             "bad LZF data: decompressed " + std::to_string(n) + " of " + std::to_string(expected) + " bytes");
      extract_binary(h, decoded.data(), true, raw);
    }
    // Bytes after the compressed block are not reported: PCL's own writer leaves padding
    // there (its real files carry a few kB), so a warning would fire on every real file.
  }
  raw.width = h.width;
  raw.height = h.height;
  if (h.height <= 1) {
    raw.width = raw.points.size();
    raw.height = 1;
  }
  return raw;
}

}  // namespace aimpath::io::detail
