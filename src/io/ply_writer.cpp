// PLY writers: doubles for coordinates so a binary round trip is bit-exact, and the
// shortest text that reads back to the same double in ascii.
#include <bit>
#include <charconv>
#include <cstring>
#include <ostream>
#include <string>

#include "aimpath/core/atomic_file.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"

namespace aimpath::io {
namespace {

void put_le(std::ostream& out, double v) {
  std::uint64_t u = std::bit_cast<std::uint64_t>(v);
  if constexpr (std::endian::native == std::endian::big) u = __builtin_bswap64(u);
  char b[8];
  std::memcpy(b, &u, 8);
  out.write(b, 8);
}

void put_le(std::ostream& out, std::uint32_t v) {
  if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap32(v);
  char b[4];
  std::memcpy(b, &v, 4);
  out.write(b, 4);
}

void put_text(std::ostream& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.write(buf, r.ptr - buf);
}

std::string header_start(PlyEncoding encoding) {
  return std::string("ply\nformat ") +
         (encoding == PlyEncoding::kAscii ? "ascii" : "binary_little_endian") +
         " 1.0\ncomment aimpath frame vehicle\n";
}

void write_vertices(std::ostream& out, const std::vector<Vec3>& v, const std::vector<Vec3>* normals,
                    PlyEncoding encoding) {
  const bool ascii = encoding == PlyEncoding::kAscii;
  for (std::size_t i = 0; i < v.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      if (ascii) {
        if (c > 0) out.put(' ');
        put_text(out, v[i][c]);
      } else {
        put_le(out, v[i][c]);
      }
    }
    if (normals != nullptr)
      for (int c = 0; c < 3; ++c) {
        if (ascii) {
          out.put(' ');
          put_text(out, (*normals)[i][c]);
        } else {
          put_le(out, (*normals)[i][c]);
        }
      }
    if (ascii) out.put('\n');
  }
}

}  // namespace

void write_ply(const std::filesystem::path& path, const PointCloud& cloud, PlyEncoding encoding) {
  std::string header = header_start(encoding);
  if (cloud.organized() && cloud.width * cloud.height == cloud.points.size())
    header += "comment aimpath grid " + std::to_string(cloud.width) + " " + std::to_string(cloud.height) + "\n";
  header += "element vertex " + std::to_string(cloud.points.size()) +
            "\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  write_file_atomic(path, [&](std::ostream& out) {
    out << header;
    write_vertices(out, cloud.points, nullptr, encoding);
  });
}

void write_ply(const std::filesystem::path& path, const TriangleMesh& mesh, PlyEncoding encoding) {
  const std::size_t nv = mesh.vertices.size();
  if (!mesh.vertex_normals.empty() && mesh.vertex_normals.size() != nv)
    throw InputError(path.string() + ": cannot write mesh: " + std::to_string(mesh.vertex_normals.size()) +
                     " vertex normals for " + std::to_string(nv) + " vertices");
  for (std::size_t k = 0; k < mesh.faces.size(); ++k)
    for (std::uint32_t i : mesh.faces[k])
      if (i >= nv)
        throw InputError(path.string() + ": cannot write mesh: face " + std::to_string(k) + ": vertex index " +
                         std::to_string(i) + " out of range (" + std::to_string(nv) + " vertices)");
  const bool normals = !mesh.vertex_normals.empty();
  std::string header = header_start(encoding);
  header += "element vertex " + std::to_string(nv) + "\nproperty double x\nproperty double y\nproperty double z\n";
  if (normals) header += "property double nx\nproperty double ny\nproperty double nz\n";
  header += "element face " + std::to_string(mesh.faces.size()) +
            "\nproperty list uchar uint vertex_indices\nend_header\n";
  const bool ascii = encoding == PlyEncoding::kAscii;
  write_file_atomic(
      path,
      [&](std::ostream& out) {
        out << header;
        write_vertices(out, mesh.vertices, normals ? &mesh.vertex_normals : nullptr, encoding);
        for (const Face& f : mesh.faces) {
          if (ascii) {
            out << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
          } else {
            out.put(3);
            for (std::uint32_t i : f) put_le(out, i);
          }
        }
      },
      true);
}

}  // namespace aimpath::io
