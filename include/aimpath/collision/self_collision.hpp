// Which of the arm's links are checked against each other (self-collision), and a survey of
// the pairs over sampled joint positions, as MoveIt's setup assistant makes one for an SRDF.
//
// Two links with collision shapes are checked against each other unless
// - they are on one rigid body (fixed joints join links into one: they cannot move apart),
// - they are adjacent: on two bodies one movable joint apart, where bodies without collision
//   shapes count as not there (a spherical wrist's middle body, as the setup assistant treats
//   a link without geometry), so the shapes that meet at a joint by construction are not
//   taken for a collision, or
// - the arm model declares them allowed (arm::ArmModel::allowed_collisions, the SRDF's
//   <disable_collisions> in the URDF).
// A pair in contact at every sampled configuration is reported by survey_self_collisions but
// never left out silently: declare it in the arm file when the contact is by construction.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "aimpath/arm/arm_model.hpp"

namespace aimpath::collision {

enum class PairRule {
  kChecked,   // checked against each other
  kSameBody,  // on one rigid body
  kAdjacent,  // one movable joint apart (bodies without shapes skipped)
  kAllowed,   // declared in the arm model
};

/// "checked", "same body", "adjacent", "allowed".
const char* to_string(PairRule rule);

/// How links a and b of model (links with collision shapes; a != b) are treated. Throws
/// InputError when either has no collision shape in model.collision.
PairRule pair_rule(const arm::ArmModel& model, std::string_view link_a, std::string_view link_b);

struct SelfCollisionSurveyOptions {
  std::size_t configurations = 1000;  // joint positions drawn uniformly within the limits, >= 1
  std::uint32_t seed = 1;
  double margin = 0.005;  // m: closer than this counts as contact (Obstacles::self_clearance), > 0
};

struct LinkPairSurvey {
  std::string link1, link2;  // link1 nearer the base
  PairRule rule = PairRule::kChecked;
  std::string reason;         // kAllowed: the reason declared
  std::size_t in_contact = 0;  // of the configurations, those where the pair is closer than the margin
  double smallest = 1e300;     // m: the smallest distance seen over the configurations
};

struct SelfCollisionSurvey {
  std::size_t configurations = 0;
  std::vector<LinkPairSurvey> pairs;  // every pair of links with shapes, in chain order
  /// The checked pairs in contact at every configuration: refused wherever the arm is,
  /// "always in collision" (the setup assistant's word); to declare if by construction.
  std::vector<const LinkPairSurvey*> always_in_contact() const;
  /// One line per pair: "link3 - tool0: adjacent", "link1 - link3: checked, in contact at 0 of
  /// 1000 configurations, closest 12.0 mm".
  std::vector<std::string> lines() const;
};

/// Every pair of the model's links with collision shapes, its rule, and for all pairs
/// (checked or not) how often they are in contact over the configurations: exact distances
/// (FCL) between the links' shapes, the arm at the identity mount (self-collision does not
/// depend on the mount). Throws InputError for bad options, as Checker for a mesh that
/// cannot be read.
SelfCollisionSurvey survey_self_collisions(const arm::ArmModel& model, const SelfCollisionSurveyOptions& options = {});

}  // namespace aimpath::collision
