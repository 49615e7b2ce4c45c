// The solve step's collisions: transits planned to and from the path (collision::plan_transit)
// and every sample of the whole motion checked against the hull and the surface.
#include <sstream>

#include "aimpath/arm/validation.hpp"
#include "collision_step.hpp"

namespace aimpath::operation {

collision::Obstacles default_obstacles() {
  collision::Obstacles o;
  o.hull_box = collision::paper_hull();
  return o;
}

}  // namespace aimpath::operation

namespace aimpath::operation::detail {
namespace {

std::optional<arm::ValidationIssue> as_issue(const collision::MotionCheck& check) {
  if (check.collision_free()) return std::nullopt;
  const collision::MotionPlace& p = *check.first_hit;
  std::ostringstream reason;
  reason.precision(3);
  reason << std::fixed << "collision in the " << collision::to_string(p.phase) << " phase";
  if (p.fraction > 0.0) reason << ", on the way to sample " << p.sample + 1;
  reason << ": " << collision::pair_text(p.clearance);
  return arm::ValidationIssue{arm::ValidationIssue::Kind::kCollision, p.sample, p.t, reason.str()};
}

std::string transit_line(const char* which, const collision::Transit& t) {
  std::ostringstream out;
  out.precision(3);
  out << std::fixed << "transit: " << which << " " << t.duration << " s, " << t.samples.size() << " samples, "
      << t.waypoints.size() << " waypoints (" << (t.direct ? "straight in joint space" : "RRT-Connect, shortcut")
      << ")";
  return out.str();
}

}  // namespace

collision::Obstacles obstacles_with_surface(const collision::Obstacles& obstacles,
                                            const std::shared_ptr<const SurfaceModel>& surface) {
  collision::Obstacles out = obstacles;
  if (!out.surface && surface && surface->mesh)
    out.surface = std::shared_ptr<const TriangleMesh>(surface->mesh, &surface->mesh->mesh);
  return out;
}

std::string obstacles_text(bool hull, bool surface) {
  return hull && surface ? "the hull and the surface" : hull ? "the hull" : "the surface";
}

std::vector<std::string> add_transits_and_check(Joints& joints, const ArmSetup& setup,
                                                const collision::Checker& checker,
                                                std::optional<arm::ValidationIssue>& collision_issue) {
  joints.collision_hull = checker.has_hull();
  joints.collision_surface = checker.has_surface();
  std::vector<arm::JointSample>& samples = joints.joints.samples;
  std::vector<collision::Phase> phases;
  phases.reserve(samples.size());
  for (const arm::JointSample& s : samples) phases.push_back(s.phase);
  std::vector<std::string> lines;

  // Transits only to and from a path the arm can follow and that is clear itself.
  arm::ValidationOptions path_only = setup.validation;
  if (setup.transit_from) path_only.q_current.reset();
  const bool want_transit = setup.transit_from || setup.transit_back;
  if (want_transit && !samples.empty() && !arm::find_violation(*joints.model, joints.joints, path_only) &&
      collision::check_motion(checker, samples, phases).collision_free()) {
    if (setup.transit_from) {
      collision::Transit in = collision::plan_transit(checker, *setup.transit_from, samples.front().q, setup.transit);
      for (arm::JointSample& s : samples) s.t += in.duration;
      std::vector<arm::JointSample> merged(in.samples.begin(), in.samples.end() - 1);  // its last is the path's first
      for (arm::JointSample& s : merged) s.phase = arm::Phase::kTransit;
      phases.insert(phases.begin(), merged.size(), collision::Phase::kTransit);
      merged.insert(merged.end(), samples.begin(), samples.end());
      samples = std::move(merged);
      lines.push_back(transit_line("in", in));
      joints.transit_in = std::move(in);
    }
    if (setup.transit_back) {
      collision::Transit out = collision::plan_transit(checker, samples.back().q, *setup.transit_back, setup.transit);
      const double shift = samples.back().t;
      for (std::size_t i = 1; i < out.samples.size(); ++i) {
        arm::JointSample s = out.samples[i];
        s.t += shift;
        s.phase = arm::Phase::kTransit;
        samples.push_back(std::move(s));
        phases.push_back(collision::Phase::kTransit);
      }
      lines.push_back(transit_line("back", out));
      joints.transit_out = std::move(out);
    }
  }
  joints.collision = collision::check_motion(checker, samples, phases);
  joints.phases = std::move(phases);
  lines.push_back(joints.collision->summary());
  collision_issue = as_issue(*joints.collision);
  return lines;
}

}  // namespace aimpath::operation::detail
