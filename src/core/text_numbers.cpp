#include "aimpath/core/text_numbers.hpp"

#include <charconv>
#include <cmath>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/core/geometry.hpp"
#include "aimpath/core/quote.hpp"

namespace aimpath {
namespace {

bool separator(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ',' || c == ';'; }

std::vector<std::string_view> tokens(std::string_view text) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && separator(text[i])) ++i;
    const std::size_t start = i;
    while (i < text.size() && !separator(text[i])) ++i;
    if (i > start) out.push_back(text.substr(start, i - start));
  }
  return out;
}

// Whether token is one finite number, the whole of it.
bool finite_number(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && ptr == token.data() + token.size() && std::isfinite(value);
}

}  // namespace

std::vector<double> parse_number_list(std::string_view text, std::string_view what) {
  std::vector<double> out;
  for (const std::string_view token : tokens(text)) {
    double v = 0.0;
    if (!finite_number(token, v)) throw InputError(std::string(what) + ": " + quote(token) + " is not a finite number");
    out.push_back(v);
  }
  return out;
}

Iso3 parse_xyz_rpy_deg(std::string_view text, std::string_view what) {
  static constexpr const char* kNames[] = {"x", "y", "z", "roll", "pitch", "yaw"};
  const std::vector<std::string_view> tok = tokens(text);
  if (tok.size() != 6)
    throw InputError(std::string(what) + ": expected \"x y z roll pitch yaw\" (6 numbers: m, deg), found " +
                     std::to_string(tok.size()));
  double v[6];
  for (std::size_t i = 0; i < 6; ++i)
    if (!finite_number(tok[i], v[i]))
      throw InputError(std::string(what) + ": " + kNames[i] + ": " + quote(tok[i]) + " is not a finite number");
  return pose_from_xyz_rpy_deg(v[0], v[1], v[2], v[3], v[4], v[5]);
}

}  // namespace aimpath
