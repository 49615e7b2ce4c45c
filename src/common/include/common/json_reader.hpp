// Reading our JSON files through nlohmann's DOM, with errors that name the file and the
// JSON path ("targets.json: rays[1].direction: expected 3 numbers, found an array of 2"),
// worded by json_rules.hpp. Private to the stages (the aimpath::common target): never
// installed.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

#include "aimpath/core/error.hpp"
#include "aimpath/core/file_read.hpp"
#include "aimpath/core/quote.hpp"
#include "aimpath/core/types.hpp"
#include "common/json_rules.hpp"

namespace aimpath::jsonio {

inline std::string read_text_file(const std::filesystem::path& path) { return read_file_bytes(path); }

// nlohmann's message without its "[json.exception.…] " tag, the text it quotes from the
// input ("last read: '…'", "number overflow parsing '…'") cut and escaped.
inline std::string parser_message(std::string what) {
  const auto close = what.find("] ");
  if (close != std::string::npos) what = what.substr(close + 2);
  const auto open = what.find('\'');
  const auto last = what.rfind('\'');
  if (open != std::string::npos && last > open)
    what = what.substr(0, open) + quote(std::string_view(what).substr(open + 1, last - open - 1)) +
           what.substr(last + 1);
  return printable(what);
}

// What a JSON value is, for "expected …, found …" messages.
inline std::string kind_of(const nlohmann::json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return array_of(j.size());
  return "an object";
}

class JsonReader {
 public:
  explicit JsonReader(std::string_view name) : name_(name) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    jsonio::fail(name_, where, what);
  }

  nlohmann::json parse(std::string_view text) const {
    try {
      return nlohmann::json::parse(text.begin(), text.end());
    } catch (const nlohmann::json::parse_error& e) {
      // e.what() is "[json.exception.parse_error.101] parse error at line 1, column 5: …".
      fail_at_byte(name_, e.byte, parser_message(e.what()));
    } catch (const nlohmann::json::exception& e) {  // e.g. a number out of double range
      fail("", parser_message(e.what()));
    }
  }

  void expect_object(const nlohmann::json& j, const std::string& where) const {
    if (!j.is_object()) fail(where, expected("an object", kind_of(j)));
  }
  void expect_array(const nlohmann::json& j, const std::string& where) const {
    if (!j.is_array()) fail(where, expected("an array", kind_of(j)));
  }

  const nlohmann::json& member(const nlohmann::json& object, const char* key,
                               const std::string& where) const {
    const auto it = object.find(key);
    if (it == object.end()) fail(where, missing(key));
    return *it;
  }

  static std::string path(const std::string& where, const char* key) {
    return member_path(where, key);
  }

  double number(const nlohmann::json& j, const std::string& where) const {
    if (!j.is_number()) fail(where, expected("a number", kind_of(j)));
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(where, std::string(kNotFinite));
    return v;
  }

  template <std::size_t N>
  std::array<double, N> numbers(const nlohmann::json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != N) fail(where, expected(numbers_text(N), kind_of(j)));
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      if (!j[i].is_number()) fail(element_path(where, i), expected("a number", kind_of(j[i])));
      out[i] = j[i].get<double>();
      if (!std::isfinite(out[i])) fail(where, "expected " + std::to_string(N) + " finite numbers");
    }
    return out;
  }

  Vec3 vec3(const nlohmann::json& j, const std::string& where) const {
    const auto v = numbers<3>(j, where);
    return {v[0], v[1], v[2]};
  }

  // A position in V: three finite numbers, each within ±kMaxPositionM.
  Vec3 position(const nlohmann::json& j, const std::string& where) const {
    const Vec3 v = vec3(j, where);
    for (int k = 0; k < 3; ++k)
      if (!(std::abs(v[k]) <= kMaxPositionM)) {
        char what[160];
        std::snprintf(what, sizeof what, "%c = %.6g m is farther than %.0f m from the vehicle", "xyz"[k], v[k],
                      kMaxPositionM);
        fail(where, what);
      }
    return v;
  }

  std::string string(const nlohmann::json& j, const std::string& where) const {
    if (!j.is_string()) fail(where, expected("a string", kind_of(j)));
    return j.get<std::string>();
  }

  bool boolean(const nlohmann::json& j, const std::string& where) const {
    if (!j.is_boolean()) fail(where, expected("true or false", kind_of(j)));
    return j.get<bool>();
  }

  // A non-negative integer that fits in T.
  template <typename T>
  T index(const nlohmann::json& j, const std::string& where) const {
    if (!j.is_number_unsigned() ||
        j.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<T>::max())) {
      fail(where, expected("a non-negative integer", kind_of(j)));
    }
    return static_cast<T>(j.get<std::uint64_t>());
  }

  // "format" must equal tag (when present, or always if required); "frame", when present,
  // must be "vehicle": nothing is ever stored in another frame.
  void check_format(const nlohmann::json& doc, const char* tag, bool required) const {
    const auto format = doc.find("format");
    if (format == doc.end()) {
      if (required) fail("", missing("format") + ": expected \"" + tag + "\"");
    } else if (!format->is_string() || format->get<std::string>() != tag) {
      fail("format", std::string("expected \"") + tag + "\", found " +
                         (format->is_string() ? quote(format->get<std::string>())
                                              : kind_of(*format)));
    }
    const auto frame = doc.find("frame");
    if (frame != doc.end() && (!frame->is_string() || frame->get<std::string>() != "vehicle")) {
      fail("frame", "expected \"vehicle\", found " +
                        (frame->is_string() ? quote(frame->get<std::string>())
                                            : kind_of(*frame)));
    }
  }

 private:
  std::string name_;
};

/// A vector as a JSON array [x, y, z].
inline nlohmann::json to_json(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

}  // namespace aimpath::jsonio
