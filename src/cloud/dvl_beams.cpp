#include "aimpath/cloud/dvl_beams.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::cloud {
namespace {

using nlohmann::json;

[[noreturn]] void fail(std::string_view source, const std::string& where, const std::string& what) {
  std::string msg(source);
  msg += ": ";
  msg += where;
  msg += ": ";
  msg += what;
  throw InputError(msg);
}

// nlohmann's what() is "[json.exception.parse_error.101] parse error at line 1, …";
// keep the human part after the bracketed id.
std::string without_id(std::string what) {
  const auto close = what.find("] ");
  return close == std::string::npos ? what : what.substr(close + 2);
}

std::string type_of(const json& j) { return j.type_name(); }

double read_number(std::string_view source, const std::string& where, const json& j) {
  if (!j.is_number()) fail(source, where, std::string("expected a number, found ") + type_of(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(source, where, "not finite");
  return v;
}

Vec3 read_vec3(std::string_view source, const std::string& where, const json& beam, const char* key) {
  const auto it = beam.find(key);
  if (it == beam.end()) fail(source, where, "missing");
  if (!it->is_array()) fail(source, where, std::string("expected [x, y, z], found ") + type_of(*it));
  if (it->size() != 3) fail(source, where, "expected 3 numbers, found " + std::to_string(it->size()));
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    v[i] = read_number(source, where + "[" + std::to_string(i) + "]", (*it)[static_cast<std::size_t>(i)]);
  }
  return v;
}

}  // namespace

Vec3 bottom_point(const DvlBeam& beam) { return beam.origin_V + beam.range * beam.direction_V.stableNormalized(); }

std::vector<DvlBeam> parse_dvl_json(std::string_view text, std::string_view source) {
  json doc;
  try {
    doc = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    fail(source, "byte " + std::to_string(e.byte), without_id(e.what()));
  } catch (const json::exception& e) {
    // A number too large for a double (out_of_range.406) carries no byte position.
    throw InputError(std::string(source) + ": " + without_id(e.what()));
  }
  if (!doc.is_object()) fail(source, "top level", std::string("expected an object, found ") + type_of(doc));
  const auto beams_it = doc.find("beams");
  if (beams_it == doc.end()) fail(source, "beams", "missing");
  if (!beams_it->is_array()) fail(source, "beams", std::string("expected an array, found ") + type_of(*beams_it));

  std::vector<DvlBeam> beams;
  beams.reserve(beams_it->size());
  for (std::size_t i = 0; i < beams_it->size(); ++i) {
    const json& b = (*beams_it)[i];
    const std::string where = "beams[" + std::to_string(i) + "]";
    if (!b.is_object()) fail(source, where, std::string("expected an object, found ") + type_of(b));
    DvlBeam beam;
    beam.origin_V = read_vec3(source, where + ".origin", b, "origin");
    beam.direction_V = read_vec3(source, where + ".direction", b, "direction");
    if (beam.direction_V.squaredNorm() == 0.0) fail(source, where + ".direction", "zero vector");
    const auto range_it = b.find("range");
    if (range_it == b.end()) fail(source, where + ".range", "missing");
    beam.range = read_number(source, where + ".range", *range_it);
    if (beam.range <= 0.0) {
      std::ostringstream what;
      what << beam.range << ", expected > 0 (metres)";
      fail(source, where + ".range", what.str());
    }
    beams.push_back(beam);
  }
  return beams;
}

std::vector<DvlBeam> read_dvl_json(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw IoError(path.string() + ": read failed");
  return parse_dvl_json(text.str(), path.string());
}

}  // namespace aimpath::cloud
