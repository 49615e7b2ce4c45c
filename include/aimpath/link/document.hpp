// The documents the link carries: TIMED.json ("aimpath.timed/1") and JOINTS.json
// ("aimpath.joints/1"), sent as their file bytes. inspect_document checks what a controller
// needs before it may execute one, without depending on the motion or arm stages: the
// format tag, samples present, t finite and strictly increasing, and the per-sample vectors
// of the right size and finite (layouts in docs/formats.md).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace aimpath::link {

inline constexpr std::string_view kTimedFormat = "aimpath.timed/1";
inline constexpr std::string_view kJointsFormat = "aimpath.joints/1";

struct DocumentSummary {
  std::string format;        // kTimedFormat or kJointsFormat
  std::size_t samples = 0;
  std::size_t joints = 0;    // joints documents only
  double duration_s = 0.0;   // t of the last sample
};

/// Throws InputError naming name and the JSON path ("traj.json: samples[3].t: not strictly
/// increasing"), for text that is not JSON, an unknown or missing "format", or bad samples.
DocumentSummary inspect_document(std::span<const std::uint8_t> document, std::string_view name);

}  // namespace aimpath::link
