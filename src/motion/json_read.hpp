// Reading our JSON files with errors naming the file and the JSON path. Private to the
// motion stage and the arm stage after it (src/ only, never installed).
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

#include "aimpath/core/error.hpp"
#include "aimpath/core/types.hpp"

namespace aimpath::motion::detail {

inline std::string read_text_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw IoError(path.string() + ": read error");
  return text.str();
}

class JsonReader {
 public:
  explicit JsonReader(std::string_view name) : name_(name) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InputError(name_ + ": " + (where.empty() ? "" : where + ": ") + what);
  }

  nlohmann::json parse(std::string_view text) const {
    try {
      return nlohmann::json::parse(text.begin(), text.end());
    } catch (const nlohmann::json::exception& e) {
      std::string what = e.what();
      const auto close = what.find("] ");
      if (close != std::string::npos) what = what.substr(close + 2);
      throw InputError(name_ + ": " + what);
    }
  }

  const nlohmann::json& member(const nlohmann::json& obj, const std::string& key,
                               const std::string& where) const {
    if (!obj.is_object()) fail(where, "expected an object");
    const auto it = obj.find(key);
    if (it == obj.end()) fail(where.empty() ? key : where + "." + key, "missing");
    return *it;
  }

  double number(const nlohmann::json& j, const std::string& where) const {
    if (!j.is_number()) fail(where, "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(where, "expected a finite number");
    return v;
  }

  Vec3 vec3(const nlohmann::json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 3) fail(where, "expected 3 numbers");
    Vec3 v;
    for (int i = 0; i < 3; ++i) {
      if (!j[i].is_number()) fail(where, "expected 3 numbers");
      v[i] = j[i].get<double>();
      if (!std::isfinite(v[i])) fail(where, "expected finite numbers");
    }
    return v;
  }

  std::string string(const nlohmann::json& j, const std::string& where) const {
    if (!j.is_string()) fail(where, "expected a string");
    return j.get<std::string>();
  }

  const std::string& name() const { return name_; }

 private:
  std::string name_;
};

inline nlohmann::json to_json(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

}  // namespace aimpath::motion::detail
