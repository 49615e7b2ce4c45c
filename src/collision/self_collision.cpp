#include "aimpath/collision/self_collision.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "aimpath/collision/checker.hpp"
#include "aimpath/core/error.hpp"
#include "checker_impl.hpp"

namespace aimpath::collision {
namespace {

int body_of(const arm::ArmModel& model, std::string_view link) {
  for (const arm::CollisionShape& s : model.collision)
    if (s.link == link) return s.body;
  throw InputError("self-collision: link '" + std::string(link) + "' has no collision shape");
}

}  // namespace

const char* to_string(PairRule rule) {
  switch (rule) {
    case PairRule::kChecked: return "checked";
    case PairRule::kSameBody: return "same body";
    case PairRule::kAdjacent: return "adjacent";
    case PairRule::kAllowed: return "allowed";
  }
  return "?";
}

PairRule pair_rule(const arm::ArmModel& model, std::string_view link_a, std::string_view link_b) {
  int a = body_of(model, link_a), b = body_of(model, link_b);
  if (a == b) return PairRule::kSameBody;
  if (a > b) std::swap(a, b);
  // Adjacent: no body with a shape between them along the chain.
  bool between = false;
  for (const arm::CollisionShape& s : model.collision) between = between || (s.body > a && s.body < b);
  if (!between) return PairRule::kAdjacent;
  if (model.collision_allowed(link_a, link_b)) return PairRule::kAllowed;
  return PairRule::kChecked;
}

std::vector<const LinkPairSurvey*> SelfCollisionSurvey::always_in_contact() const {
  std::vector<const LinkPairSurvey*> out;
  for (const LinkPairSurvey& p : pairs)
    if (p.rule == PairRule::kChecked && configurations > 0 && p.in_contact == configurations) out.push_back(&p);
  return out;
}

std::vector<std::string> SelfCollisionSurvey::lines() const {
  std::vector<std::string> out;
  for (const LinkPairSurvey& p : pairs) {
    std::ostringstream line;
    line.precision(1);
    line << std::fixed << p.link1 << " - " << p.link2 << ": " << to_string(p.rule);
    if (p.rule == PairRule::kAllowed && !p.reason.empty()) line << " (" << p.reason << ")";
    line << ", in contact at " << p.in_contact << " of " << configurations << " configurations, closest "
         << p.smallest * 1e3 << " mm";
    if (p.rule == PairRule::kChecked && configurations > 0 && p.in_contact == configurations)
      line << ": always in collision";
    out.push_back(line.str());
  }
  return out;
}

SelfCollisionSurvey survey_self_collisions(const arm::ArmModel& model, const SelfCollisionSurveyOptions& options) {
  if (options.configurations < 1 || options.configurations > 10000000)
    throw InputError("self-collision survey: configurations must be in [1, 10^7]");
  if (!(options.margin > 0.0) || !std::isfinite(options.margin))
    throw InputError("self-collision survey: margin must be finite and > 0");
  Obstacles none;
  none.self_clearance = options.margin;
  const Checker checker(model, Iso3::Identity(), none);
  const Checker::Impl& m = checker.impl();

  // The links with shapes in chain order, and each one's shapes.
  std::vector<std::string> links;
  std::vector<std::vector<std::size_t>> shapes_of;
  for (std::size_t s = 0; s < model.collision.size(); ++s) {
    const auto at = std::find(links.begin(), links.end(), model.collision[s].link);
    if (at == links.end()) {
      links.push_back(model.collision[s].link);
      shapes_of.push_back({s});
    } else {
      shapes_of[static_cast<std::size_t>(at - links.begin())].push_back(s);
    }
  }
  SelfCollisionSurvey out;
  out.configurations = options.configurations;
  for (std::size_t i = 0; i < links.size(); ++i)
    for (std::size_t k = i + 1; k < links.size(); ++k) {
      LinkPairSurvey p;
      p.link1 = links[i];
      p.link2 = links[k];
      p.rule = pair_rule(model, p.link1, p.link2);
      for (const arm::AllowedCollision& a : model.allowed_collisions)
        if ((a.link1 == p.link1 && a.link2 == p.link2) || (a.link1 == p.link2 && a.link2 == p.link1)) p.reason = a.reason;
      out.pairs.push_back(std::move(p));
    }

  std::mt19937 rng(options.seed);
  Eigen::VectorXd q(static_cast<Eigen::Index>(model.dof()));
  std::vector<Iso3> frames;
  for (std::size_t c = 0; c < options.configurations; ++c) {
    for (std::size_t j = 0; j < model.dof(); ++j) {
      // Continuous joints (±1e9) over one turn.
      const double lo = std::max(model.joints[j].lower, -M_PI), hi = std::min(model.joints[j].upper, M_PI);
      q[static_cast<Eigen::Index>(j)] = lo < hi ? std::uniform_real_distribution<double>(lo, hi)(rng) : lo;
    }
    m.body_frames(q, frames);
    std::size_t n = 0;
    for (std::size_t i = 0; i < links.size(); ++i)
      for (std::size_t k = i + 1; k < links.size(); ++k, ++n) {
        double d = 1e300;
        for (const std::size_t a : shapes_of[i])
          for (const std::size_t b : shapes_of[k])
            d = std::min(d, m.self_distance(a, m.shape_pose(a, frames), b, m.shape_pose(b, frames)));
        LinkPairSurvey& p = out.pairs[n];
        p.smallest = std::min(p.smallest, d);
        if (d < options.margin) ++p.in_contact;
      }
  }
  return out;
}

}  // namespace aimpath::collision
