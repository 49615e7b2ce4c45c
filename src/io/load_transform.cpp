#include "aimpath/io/load_transform.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <string>
#include <vector>

#include "aimpath/core/error.hpp"
#include "aimpath/core/geometry.hpp"
#include "aimpath/core/text_numbers.hpp"
#include "detail.hpp"

namespace aimpath::io {
namespace {

[[noreturn]] void bad(std::string_view what, const std::string& msg) {
  throw InputError(std::string(what) + ": " + msg);
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

Iso3 rigid_from_row_major(const std::array<double, 16>& m, std::string_view what) {
  for (std::size_t i = 0; i < m.size(); ++i)
    if (!std::isfinite(m[i])) bad(what, "matrix entry " + std::to_string(i + 1) + " is not finite");
  if (m[12] != 0.0 || m[13] != 0.0 || m[14] != 0.0 || m[15] != 1.0)
    bad(what, "last row of the 4x4 matrix must be 0 0 0 1 (a rigid transform)");
  Mat3 R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = m[static_cast<std::size_t>(4 * r + c)];
  const double err = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (!(err <= kRotationOrthonormalTol))
    bad(what, "rotation part is not orthonormal (|R^T R - I| = " + std::to_string(err) +
                  " > 1e-6): scale or shear is not a rigid transform");
  if (R.determinant() < 0.0) bad(what, "rotation part has determinant -1 (a reflection, not a rotation)");
  Iso3 X = Iso3::Identity();
  X.linear() = R;
  X.translation() = Vec3(m[3], m[7], m[11]);
  return X;
}

namespace {

std::vector<std::string_view> number_tokens(const std::string& s) {
  std::vector<std::string_view> tok;
  detail::split_blanks(s, tok);
  return tok;
}

std::string with_blanks(std::string_view text) {
  std::string s(text);
  for (char& c : s)
    if (c == ',' || c == ';' || c == '\n') c = ' ';
  return s;
}

}  // namespace

Iso3 parse_rigid_matrix(std::string_view text, std::string_view what) {
  const std::string s = with_blanks(text);
  const std::vector<std::string_view> tok = number_tokens(s);
  if (tok.size() != 16)
    bad(what, "expected 16 numbers (a row-major 4x4 matrix), found " + std::to_string(tok.size()));
  std::array<double, 16> m{};
  for (std::size_t i = 0; i < 16; ++i)
    if (!detail::parse_double(tok[i], m[i]))
      bad(what, "matrix entry " + std::to_string(i + 1) + ": " + detail::shown(tok[i]) + " is not a number");
  return rigid_from_row_major(m, what);
}

Iso3 named_frame_conversion(std::string_view name, std::string_view what) {
  const std::string n = lower(detail::trim(name));
  if (n == "identity") return Iso3::Identity();
  if (n == "ned" || n == "frd") {
    // z down to z up with x kept forward: half a turn about x.
    Iso3 X = Iso3::Identity();
    X.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
    return X;
  }
  if (n == "optical") {
    // Camera optical (REP-103: z forward, x right, y down) to x forward, y left, z up.
    Iso3 X = Iso3::Identity();
    X.linear() << 0.0, 0.0, 1.0,  //
        -1.0, 0.0, 0.0,           //
        0.0, -1.0, 0.0;
    return X;
  }
  bad(what, "unknown frame conversion " + detail::shown(name) +
                " (known: identity, ned, frd, optical, \"x y z roll pitch yaw\" (m, deg) or 16 numbers of a "
                "row-major 4x4 matrix)");
}

Iso3 parse_load_transform(std::string_view spec, std::string_view what) {
  const std::string_view s = detail::trim(spec);
  const bool looks_numeric =
      !s.empty() && (std::isdigit(static_cast<unsigned char>(s.front())) || s.front() == '-' ||
                     s.front() == '+' || s.front() == '.');
  if (!looks_numeric) return named_frame_conversion(s, what);
  const std::string blanks = with_blanks(s);
  const std::vector<std::string_view> tok = number_tokens(blanks);
  if (tok.size() == 6) return parse_xyz_rpy_deg(blanks, what);
  if (tok.size() != 16)
    bad(what, "expected 6 numbers \"x y z roll pitch yaw\" (m, deg) or 16 (a row-major 4x4 matrix), found " +
                  std::to_string(tok.size()));
  return parse_rigid_matrix(s, what);
}

}  // namespace aimpath::io
