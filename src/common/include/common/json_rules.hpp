// The rules and messages every reader of our JSON documents shares, whichever parser it
// uses (the DOM reader json_reader.hpp, the link's scanner src/link/json_scan.hpp): one
// message shape, "<file>: <JSON path>: <what>" or "<file>: byte <offset>: <what>", the
// same words for the same fault, and the same tolerances. No JSON library here.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>

#include "aimpath/core/error.hpp"

namespace aimpath::jsonio {

/// A unit vector read from a file may be off by this much in length (|‖v‖ − 1|): files
/// carry 17 significant digits, so this is the writer's arithmetic, not the text's.
inline constexpr double kUnitTolerance = 1e-6;

/// Deepest nesting the link's scanner follows: it recurses, and hostile input must not
/// make it recurse without bound (nlohmann's DOM parser keeps an explicit stack).
inline constexpr int kMaxDepth = 64;

/// Positions in our documents (tool points, camera origins, in the vehicle frame) lie
/// within this many metres of the vehicle on every axis: farther is no tool point, and the
/// arithmetic that follows (splines, timing) would lose its millimetres (at 1e18 m a double
/// holds no digit below 100 m).
inline constexpr double kMaxPositionM = 1e5;

/// A TIMED document's rate_hz is at most this (motion::kMaxRate): samples 0.1 ms apart.
inline constexpr double kMaxRateHz = 1e4;

inline bool is_unit_length(double norm) { return std::abs(norm - 1.0) <= kUnitTolerance; }

// A sample's "phase" (motion::Phase): one of these names; the message for any other.
inline bool is_phase_name(std::string_view s) {
  return s == "transit" || s == "approach" || s == "path" || s == "retreat";
}
inline std::string not_a_phase(std::string_view found) {
  return "expected \"transit\", \"approach\", \"path\" or \"retreat\", found \"" + std::string(found) + "\"";
}

/// "<name>: <where>: <what>" ("<name>: <what>" when where is empty).
[[noreturn]] inline void fail(std::string_view name, const std::string& where, const std::string& what) {
  std::string message(name);
  message += ": ";
  if (!where.empty()) message += where + ": ";
  message += what;
  throw InputError(message);
}
/// A syntax error: "<name>: byte <offset>: <what>".
[[noreturn]] inline void fail_at_byte(std::string_view name, std::size_t byte, const std::string& what) {
  fail(name, "byte " + std::to_string(byte), what);
}

/// JSON paths: member_path("samples[2]", "t") is "samples[2].t"; element_path("samples", 2)
/// is "samples[2]".
inline std::string member_path(const std::string& where, std::string_view key) {
  return where.empty() ? std::string(key) : where + "." + std::string(key);
}
inline std::string element_path(const std::string& where, std::size_t i) {
  return where + "[" + std::to_string(i) + "]";
}

/// The words of the messages: what a value is ("a number", "an array of 2", …) and what
/// was expected of it.
inline std::string array_of(std::size_t n) { return "an array of " + std::to_string(n); }
inline std::string expected(std::string_view what, std::string_view found) {
  return "expected " + std::string(what) + ", found " + std::string(found);
}
/// A number as a message shows it: 6 significant digits.
inline std::string shown_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}
inline std::string missing(std::string_view key) { return "missing \"" + std::string(key) + "\""; }
inline std::string numbers_text(std::size_t n) { return std::to_string(n) + " numbers"; }
inline constexpr std::string_view kNotFinite = "expected a finite number";
inline constexpr std::string_view kNotUnit = "expected a unit vector";
inline constexpr std::string_view kNotIncreasing = "time not strictly increasing";
inline constexpr std::string_view kNoSamples = "no samples";

}  // namespace aimpath::jsonio
