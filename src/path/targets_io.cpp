#include "aimpath/path/targets_io.hpp"

#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>
#include <string>

#include "aimpath/core/error.hpp"
#include "common/json_reader.hpp"

namespace aimpath::path {

std::vector<Indication> parse_targets_json(std::string_view text, std::string_view name) {
  const jsonio::JsonReader reader(name);
  const nlohmann::json doc = reader.parse(text);
  reader.expect_object(doc, "");
  reader.check_format(doc, "aimpath.targets/1", /*required=*/false);
  const bool has_rays = doc.contains("rays");
  const bool has_camera = doc.contains("camera");
  if (has_rays == has_camera) {
    throw InputError(std::string(name) +
                     ": expected exactly one of \"rays\" or \"camera\" at the top level");
  }
  std::vector<Indication> indications;
  if (has_rays) {
    const auto& rays = doc["rays"];
    reader.expect_array(rays, "rays");
    for (std::size_t i = 0; i < rays.size(); ++i) {
      const std::string where = "rays[" + std::to_string(i) + "]";
      reader.expect_object(rays[i], where);
      Indication indication;
      indication.origin_V = reader.position(reader.member(rays[i], "origin", where), where + ".origin");
      indication.direction_V =
          reader.vec3(reader.member(rays[i], "direction", where), where + ".direction");
      if (indication.direction_V.squaredNorm() == 0.0) {
        throw InputError(std::string(name) + ": " + where + ".direction: is zero");
      }
      indications.push_back(indication);
    }
  } else {
    const auto& camera = doc["camera"];
    reader.expect_object(camera, "camera");
    const Vec3 position =
        reader.position(reader.member(camera, "position", "camera"), "camera.position");
    const auto& angles = reader.member(camera, "pan_tilt_deg", "camera");
    reader.expect_array(angles, "camera.pan_tilt_deg");
    for (std::size_t i = 0; i < angles.size(); ++i) {
      const std::string where = "camera.pan_tilt_deg[" + std::to_string(i) + "]";
      const auto pan_tilt = reader.numbers<2>(angles[i], where);
      indications.push_back(indication_from_pan_tilt_deg(position, pan_tilt[0], pan_tilt[1]));
    }
  }
  if (indications.empty()) {
    throw InputError(std::string(name) + ": " + (has_rays ? "rays" : "camera.pan_tilt_deg") +
                     ": no indication given");
  }
  return indications;
}

std::vector<Indication> read_targets_json(const std::filesystem::path& path) {
  return parse_targets_json(jsonio::read_text_file(path), shown_path(path));
}

}  // namespace aimpath::path
