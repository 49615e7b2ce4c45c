#include "aimpath/collision/transit.hpp"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include <chrono>
#include <cmath>
#include <mutex>
#include <sstream>

#include "aimpath/core/error.hpp"
#include "checker_impl.hpp"

namespace aimpath::collision {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

constexpr std::size_t kMaxSamples = 10000000;

// Every random draw seeded by the request (OMPL's global seed can be set only once per
// process; each of these has its own generator).
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint32_t seed) : ob::RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};
class SeededRrtConnect : public og::RRTConnect {
 public:
  SeededRrtConnect(const ob::SpaceInformationPtr& si, std::uint32_t seed) : og::RRTConnect(si) {
    rng_.setLocalSeed(seed + 1);
  }
};
class SeededSimplifier : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, std::uint32_t seed) : og::PathSimplifier(si) {
    rng_.setLocalSeed(seed + 2);
  }
};

Eigen::VectorXd to_q(const ob::State* s, std::size_t n) {
  const auto* r = s->as<ob::RealVectorStateSpace::StateType>();
  Eigen::VectorXd q(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) q[static_cast<Eigen::Index>(i)] = r->values[i];
  return q;
}

// The first state along the straight line q_a → q_b (from the state after q_a) closer than
// the margin, as a fraction in (0, 1]; nullopt when every state is clear. States no point of
// a link moves more than max_step apart.
std::optional<double> first_blocked(const Checker& checker, const Eigen::VectorXd& q_a, const Eigen::VectorXd& q_b,
                                    double max_step) {
  const Checker::Impl& m = checker.impl();
  const double bound = checker.motion_bound(q_a, q_b);
  const auto k = static_cast<std::size_t>(std::max(1.0, std::ceil(bound / max_step)));
  Walker walker(m);
  walker.step(q_a, Phase::kTransit, m.clearance, m.self_clearance);
  for (std::size_t i = 1; i <= k; ++i) {
    const double f = static_cast<double>(i) / static_cast<double>(k);
    if (walker.step((1.0 - f) * q_a + f * q_b, Phase::kTransit, m.clearance, m.self_clearance).hit) return f;
  }
  return std::nullopt;
}

class Validity : public ob::StateValidityChecker {
 public:
  Validity(const ob::SpaceInformationPtr& si, const Checker& checker)
      : ob::StateValidityChecker(si), checker_(checker) {}
  bool isValid(const ob::State* s) const override {
    return checker_.impl().clear(to_q(s, checker_.model().dof()), Phase::kTransit);
  }

 private:
  const Checker& checker_;
};

class Motion : public ob::MotionValidator {
 public:
  Motion(const ob::SpaceInformationPtr& si, const Checker& checker, double max_step)
      : ob::MotionValidator(si), checker_(checker), max_step_(max_step) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const std::size_t n = checker_.model().dof();
    const bool ok = !first_blocked(checker_, to_q(s1, n), to_q(s2, n), max_step_);
    if (ok) ++valid_; else ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last_valid) const override {
    const std::size_t n = checker_.model().dof();
    const Eigen::VectorXd a = to_q(s1, n), b = to_q(s2, n);
    const std::optional<double> blocked = first_blocked(checker_, a, b, max_step_);
    if (!blocked) {
      ++valid_;
      return true;
    }
    ++invalid_;
    const double bound = checker_.motion_bound(a, b);
    const double back = bound > 0.0 ? std::min(*blocked, max_step_ / bound) : *blocked;
    last_valid.second = std::max(0.0, *blocked - back);
    if (last_valid.first) si_->getStateSpace()->interpolate(s1, s2, last_valid.second, last_valid.first);
    return false;
  }

 private:
  const Checker& checker_;
  double max_step_;
};

// A rest-to-rest trapezoid over s in [0, 1] with |ṡ| <= v, |s̈| <= a.
struct Trapezoid {
  double v = 0, a = 0, t_acc = 0, duration = 0;
  Trapezoid(double v_max, double a_max) : v(v_max), a(a_max) {
    if (v * v / a >= 1.0) {  // never reaches v: a triangle
      t_acc = std::sqrt(1.0 / a);
      v = a * t_acc;
      duration = 2.0 * t_acc;
    } else {
      t_acc = v / a;
      duration = 1.0 / v + t_acc;
    }
  }
  double s(double t) const {
    t = std::clamp(t, 0.0, duration);
    if (t < t_acc) return 0.5 * a * t * t;
    if (t > duration - t_acc) {
      const double r = duration - t;
      return 1.0 - 0.5 * a * r * r;
    }
    return 0.5 * a * t_acc * t_acc + v * (t - t_acc);
  }
};

void check_q(const arm::ArmModel& model, const Eigen::VectorXd& q, const char* what) {
  if (q.size() != static_cast<Eigen::Index>(model.dof()) || !q.allFinite())
    throw InputError(std::string("transit: ") + what + ": expected " + std::to_string(model.dof()) +
                     " finite joint values");
  for (std::size_t i = 0; i < model.dof(); ++i) {
    const double v = q[static_cast<Eigen::Index>(i)];
    if (v < model.joints[i].lower || v > model.joints[i].upper) {
      std::ostringstream out;
      out << "transit: " << what << ": joint '" << model.joints[i].name << "' at " << v << " is outside ["
          << model.joints[i].lower << ", " << model.joints[i].upper << "]";
      throw InputError(out.str());
    }
  }
}

}  // namespace

Eigen::VectorXd paper_arm_stow() {
  Eigen::VectorXd q(5);
  q << 0.0, -150.0 * M_PI / 180.0, 150.0 * M_PI / 180.0, 0.0, 0.0;
  return q;
}

Transit plan_transit(const Checker& checker, const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to,
                     const TransitOptions& options) {
  const auto started = std::chrono::steady_clock::now();
  const arm::ArmModel& model = checker.model();
  const std::size_t n = model.dof();
  const auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(options.max_plan_time) || options.simplify_rounds < 0 || options.simplify_rounds > 1000 ||
      !positive(options.max_step) || !positive(options.rate) ||
      !(options.limit_fraction > 0.0 && options.limit_fraction <= 1.0))
    throw InputError("transit: max_plan_time, max_step and rate must be finite and > 0, simplify_rounds in "
                     "[0, 1000], limit_fraction in (0, 1]");
  check_q(model, q_from, "start");
  check_q(model, q_to, "goal");
  for (const auto& [q, what] : {std::pair{&q_from, "the start"}, std::pair{&q_to, "the goal"}}) {
    const Clearance c = checker.query(*q, Phase::kTransit);
    if (c.collision)
      throw ProcessingError("transit: " + std::string(what) + " is not clear: " +
                            pair_text(c));
  }

  Transit out;
  if (!first_blocked(checker, q_from, q_to, options.max_step)) {
    out.direct = true;
    out.waypoints = {q_from, q_to};
  } else {
    static std::once_flag quiet;
    std::call_once(quiet, [] { ompl::msg::setLogLevel(ompl::msg::LOG_NONE); });
    auto space = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned>(n));
    ob::RealVectorBounds bounds(static_cast<unsigned>(n));
    for (std::size_t i = 0; i < n; ++i) {
      bounds.setLow(static_cast<unsigned>(i), std::max(model.joints[i].lower, -2.0 * M_PI));
      bounds.setHigh(static_cast<unsigned>(i), std::min(model.joints[i].upper, 2.0 * M_PI));
    }
    space->setBounds(bounds);
    const std::uint32_t seed = options.seed;
    space->setStateSamplerAllocator(
        [seed](const ob::StateSpace* s) { return std::make_shared<SeededSampler>(s, seed); });
    auto si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker(std::make_shared<Validity>(si, checker));
    si->setMotionValidator(std::make_shared<Motion>(si, checker, options.max_step));
    si->setup();
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    ob::ScopedState<> start(space), goal(space);
    for (std::size_t i = 0; i < n; ++i) {
      start[static_cast<unsigned>(i)] = q_from[static_cast<Eigen::Index>(i)];
      goal[static_cast<unsigned>(i)] = q_to[static_cast<Eigen::Index>(i)];
    }
    pdef->setStartAndGoalStates(start, goal);
    auto planner = std::make_shared<SeededRrtConnect>(si, seed);
    planner->setNearestNeighbors<ompl::NearestNeighborsLinear>();
    planner->setProblemDefinition(pdef);
    planner->setup();
    const ob::PlannerStatus status = planner->solve(ob::timedPlannerTerminationCondition(options.max_plan_time));
    if (status != ob::PlannerStatus::EXACT_SOLUTION) {
      std::ostringstream msg;
      msg.precision(3);
      msg << "transit: no collision-free joint path found in " << options.max_plan_time << " s (RRT-Connect, seed "
          << seed << ")";
      throw ProcessingError(msg.str());
    }
    og::PathGeometric path = *pdef->getSolutionPath()->as<og::PathGeometric>();
    SeededSimplifier simplifier(si, seed);
    for (int round = 0; round < options.simplify_rounds; ++round) {
      const bool reduced = simplifier.reduceVertices(path);
      const bool shortened = simplifier.shortcutPath(path);
      if (!reduced && !shortened) break;
    }
    for (std::size_t i = 0; i < path.getStateCount(); ++i) out.waypoints.push_back(to_q(path.getState(i), n));
    out.waypoints.front() = q_from;
    out.waypoints.back() = q_to;
  }

  // Timing: each segment a synchronised rest-to-rest trapezoid.
  std::vector<Trapezoid> segments;
  double total = 0.0;
  std::vector<double> begins;
  for (std::size_t k = 0; k + 1 < out.waypoints.size(); ++k) {
    const Eigen::VectorXd d = out.waypoints[k + 1] - out.waypoints[k];
    double v = 1e300, a = 1e300;
    for (std::size_t i = 0; i < n; ++i) {
      const double di = std::abs(d[static_cast<Eigen::Index>(i)]);
      if (di <= 0.0) continue;
      v = std::min(v, options.limit_fraction * model.joints[i].velocity / di);
      a = std::min(a, options.limit_fraction * model.joints[i].acceleration / di);
    }
    if (v >= 1e300) continue;  // a repeated waypoint
    begins.push_back(total);
    segments.emplace_back(v, a);
    total += segments.back().duration;
  }
  // Keep only the waypoints that begin a segment, and the last.
  std::vector<Eigen::VectorXd> kept;
  for (std::size_t k = 0; k + 1 < out.waypoints.size(); ++k)
    if (out.waypoints[k + 1] != out.waypoints[k]) kept.push_back(out.waypoints[k]);
  kept.push_back(out.waypoints.back());
  out.waypoints = std::move(kept);
  out.duration = total;
  if (total * options.rate > static_cast<double>(kMaxSamples))
    throw ProcessingError("transit: more than 10^7 samples");
  const auto count = static_cast<std::size_t>(std::floor(total * options.rate + 1e-9)) + 1;
  arm::JointTrajectory trajectory;
  trajectory.joint_names = model.joint_names();
  std::size_t seg = 0;
  const auto sample_at = [&](double t) {
    while (seg + 1 < segments.size() && t >= begins[seg + 1]) ++seg;
    arm::JointSample s;
    s.t = t;
    if (segments.empty()) {
      s.q = out.waypoints.front();
    } else {
      const double f = segments[seg].s(t - begins[seg]);
      s.q = (1.0 - f) * out.waypoints[seg] + f * out.waypoints[seg + 1];
    }
    return s;
  };
  for (std::size_t k = 0; k < count; ++k) trajectory.samples.push_back(sample_at(static_cast<double>(k) / options.rate));
  if (total - trajectory.samples.back().t > 1e-9) trajectory.samples.push_back(sample_at(total));
  trajectory.samples.back().q = out.waypoints.back();
  arm::differentiate(trajectory);
  out.samples = std::move(trajectory.samples);

  MotionCheckOptions check;
  check.max_step = options.max_step;
  const Phase phase = Phase::kTransit;
  out.check = check_motion(checker, out.samples, std::span<const Phase>(&phase, 1), check);
  if (!out.check.collision_free()) throw ProcessingError("transit: the timed samples: " + out.check.message());
  out.planning_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return out;
}

}  // namespace aimpath::collision
