#include "aimpath/link/document.hpp"

#include <nlohmann/json.hpp>

#include <cmath>

#include "aimpath/core/error.hpp"

namespace aimpath::link {
namespace {

using nlohmann::json;

double finite_number(const json& j, const std::string& where) {
  if (!j.is_number()) throw InputError(where + ": expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw InputError(where + ": not finite");
  return v;
}

void finite_vector(const json& sample, const char* key, std::size_t size, const std::string& where) {
  const std::string at = where + "." + key;
  if (!sample.contains(key) || !sample[key].is_array()) throw InputError(at + ": expected an array");
  if (sample[key].size() != size)
    throw InputError(at + ": expected " + std::to_string(size) + " numbers, found " +
                     std::to_string(sample[key].size()));
  for (std::size_t i = 0; i < size; ++i) finite_number(sample[key][i], at + "[" + std::to_string(i) + "]");
}

}  // namespace

DocumentSummary inspect_document(std::span<const std::uint8_t> document, std::string_view name) {
  const std::string file(name);
  json doc = json::parse(document.begin(), document.end(), nullptr, false);
  if (doc.is_discarded()) throw InputError(file + ": not valid JSON");
  if (!doc.is_object() || !doc.contains("format") || !doc["format"].is_string())
    throw InputError(file + ": format: missing (expected \"" + std::string(kTimedFormat) + "\" or \"" +
                     std::string(kJointsFormat) + "\")");
  DocumentSummary s;
  s.format = doc["format"].get<std::string>();
  const bool timed = s.format == kTimedFormat;
  if (!timed && s.format != kJointsFormat)
    throw InputError(file + ": format: expected \"" + std::string(kTimedFormat) + "\" or \"" +
                     std::string(kJointsFormat) + "\", found \"" + s.format + "\"");
  if (!timed) {
    if (!doc.contains("joints") || !doc["joints"].is_array() || doc["joints"].empty())
      throw InputError(file + ": joints: expected a non-empty array");
    s.joints = doc["joints"].size();
  }
  if (!doc.contains("samples") || !doc["samples"].is_array() || doc["samples"].empty())
    throw InputError(file + ": samples: expected a non-empty array");
  const json& samples = doc["samples"];
  double previous_t = -INFINITY;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const std::string where = file + ": samples[" + std::to_string(i) + "]";
    const json& sample = samples[i];
    if (!sample.is_object() || !sample.contains("t")) throw InputError(where + ".t: missing");
    const double t = finite_number(sample["t"], where + ".t");
    if (t <= previous_t) throw InputError(where + ".t: not strictly increasing");
    previous_t = t;
    if (timed) {
      for (const char* key : {"p", "a", "n"}) finite_vector(sample, key, 3, where);
    } else {
      for (const char* key : {"q", "qd", "qdd"}) finite_vector(sample, key, s.joints, where);
    }
  }
  s.samples = samples.size();
  s.duration_s = previous_t;
  return s;
}

}  // namespace aimpath::link
