#include "aimpath/cloud/dvl_beams.hpp"

#include <sstream>
#include <string>

#include "aimpath/core/error.hpp"
#include "common/json_reader.hpp"

namespace aimpath::cloud {

Vec3 bottom_point(const DvlBeam& beam) { return beam.origin_V + beam.range * beam.direction_V.stableNormalized(); }

std::vector<DvlBeam> parse_dvl_json(std::string_view text, std::string_view source) {
  const jsonio::JsonReader r(source);
  const nlohmann::json doc = r.parse(text);
  r.expect_object(doc, "");
  const nlohmann::json& beams_json = r.member(doc, "beams", "");
  r.expect_array(beams_json, "beams");

  std::vector<DvlBeam> beams;
  beams.reserve(beams_json.size());
  for (std::size_t i = 0; i < beams_json.size(); ++i) {
    const nlohmann::json& b = beams_json[i];
    const std::string where = jsonio::element_path("beams", i);
    r.expect_object(b, where);
    DvlBeam beam;
    beam.origin_V = r.vec3(r.member(b, "origin", where), where + ".origin");
    beam.direction_V = r.vec3(r.member(b, "direction", where), where + ".direction");
    if (beam.direction_V.squaredNorm() == 0.0) r.fail(where + ".direction", "zero vector");
    beam.range = r.number(r.member(b, "range", where), where + ".range");
    if (beam.range <= 0.0) {
      std::ostringstream what;
      what << beam.range << ", expected > 0 (metres)";
      r.fail(where + ".range", what.str());
    }
    beams.push_back(beam);
  }
  return beams;
}

std::vector<DvlBeam> read_dvl_json(const std::filesystem::path& path) {
  return parse_dvl_json(jsonio::read_text_file(path), shown_path(path));
}

}  // namespace aimpath::cloud
