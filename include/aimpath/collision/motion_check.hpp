// Every sample of a joint motion checked against the hull, the surface and the arm's own
// links (Checker's pairs), and the motion between samples: where two samples are far apart
// in joint space, the straight joint-space step between them is subdivided so that no point
// of a link moves more than max_step between two checked states (nor, then, relative to
// another link). The smallest clearances over the whole motion (to the obstacles, and
// between the links) are exact; the distance queries are skipped where a state's bound on
// how far the links moved since the last exact distance shows that pair can be neither
// closer than its margin nor the closest so far (conservative advancement, per pair: for
// two links, how far the chain between them moved one relative to the other).
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>

#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/collision/checker.hpp"

namespace aimpath::collision {

struct MotionCheckOptions {
  // m: the most any point of a link moves between two checked states (samples, or the
  // states a step between two samples is divided into). Between them the clearance can be
  // at most this much smaller than checked. > 0.
  double max_step = 0.005;
  unsigned threads = 0;  // 0 = the hardware's concurrency
};

/// Where along the motion: a sample, or a state between sample i and i + 1.
struct MotionPlace {
  std::size_t sample = 0;  // index into the samples
  double fraction = 0.0;   // 0: the sample itself; in (0, 1): that far towards sample + 1
  double t = 0.0;          // s
  Phase phase = Phase::kPath;
  Clearance clearance;     // at that place (the pair closest there)
};

struct MotionCheck {
  std::size_t samples = 0;
  std::size_t states = 0;             // samples plus the states between them that were checked
  std::size_t queries = 0;            // exact distance queries made (pairs × states, less the skipped)
  // The earliest place where a pair is closer than its margin (its clearance: the pair
  // nearest its margin there); none: free.
  std::optional<MotionPlace> first_hit;
  std::optional<MotionPlace> closest;       // the smallest clearance to the obstacles (none: none checked)
  std::optional<MotionPlace> closest_self;  // the smallest between two links (none: no pair checked)
  double clearance_margin = 0.0;  // m: to the obstacles
  double self_margin = 0.0;       // m: between two links

  bool collision_free() const { return !first_hit.has_value(); }
  /// The refusal, one line: "collision in the path phase at sample 120 of 2001 (t = 1.200 s):
  /// link 'link3' is 12.0 mm from the surface (clearance 20.0 mm)", or "... link 'link4'
  /// is 3.0 mm from link 'link1' (clearance 5.0 mm)"; "" when free.
  std::string message() const;
  /// "clearance: smallest 43.0 mm (link 'link4' to the surface, path phase at sample 12 of
  /// 2001 (t = 0.120 s)), margin 20.0 mm; between the links: smallest 210.0 mm (link 'tool0'
  /// to link 'link2', path phase at sample 0 of 2001 (t = 0.000 s)), margin 5.0 mm; 2001
  /// samples, 3 states between them, 5200 distance queries" (the second part only when some
  /// pair of links is checked).
  std::string summary() const;
};

/// "link 'link3' is 12.0 mm from the surface (clearance 20.0 mm)", "link 'link4' is 3.0 mm
/// from link 'link1' (clearance 5.0 mm)", or "link 'link3' touches or enters the hull
/// (clearance 20.0 mm)" at distance 0; the clearance is the pair's own margin.
std::string pair_text(const Clearance& clearance);
/// What the pair's link is near: "the hull", "the surface", "link 'link1'".
std::string obstacle_text(const Clearance& clearance);

/// Checks samples[i].q at samples[i].t in phase phases[i] (one phase for all when
/// phases.size() == 1). Throws InputError when phases has another size, a q has the wrong
/// size or is not finite, or options.max_step is not > 0; ProcessingError when a step
/// between two samples would need more than 10⁶ states.
MotionCheck check_motion(const Checker& checker, std::span<const arm::JointSample> samples,
                         std::span<const Phase> phases, const MotionCheckOptions& options = {});

}  // namespace aimpath::collision
