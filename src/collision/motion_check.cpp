#include "aimpath/collision/motion_check.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <iomanip>
#include <sstream>
#include <vector>

#include "aimpath/core/error.hpp"
#include "aimpath/core/parallel_for.hpp"
#include "checker_impl.hpp"

namespace aimpath::collision {

namespace {
constexpr double kCapSlack = 0.1;  // m
}  // namespace

Walker::Walker(const Checker::Impl& m)
    : m_(m),
      last_d_(2 * m.shapes.size() + m.self_pairs.size(), 0.0),
      moved_(2 * m.shapes.size() + m.self_pairs.size(), 0.0),
      known_(2 * m.shapes.size() + m.self_pairs.size(), false) {}

Walker::Step Walker::step(const Eigen::VectorXd& q, Phase phase, double skip_below, double self_skip_below) {
  Step out;
  const bool have_prev = prev_q_.size() == q.size();
  bool have_frames = false;
  const auto frames = [&]() -> const std::vector<Iso3>& {
    if (!have_frames) {
      m_.body_frames(q, frames_);
      have_frames = true;
    }
    return frames_;
  };
  for (std::size_t s = 0; s < m_.shapes.size(); ++s) {
    const double moved = have_prev ? m_.shape_motion(s, prev_q_, q) : 0.0;
    for (int o = 0; o < 2; ++o) {
      const std::size_t p = 2 * s + static_cast<std::size_t>(o);
      moved_[p] += moved;
      if (!m_.checks(s, o, phase)) continue;
      if (known_[p] && last_d_[p] - moved_[p] >= skip_below) continue;
      // Beyond skip_below a distance is never the answer, only a bound for the next
      // states: the search stops kCapSlack beyond it.
      const double d = m_.distance(s, m_.shape_pose(s, frames()), o, skip_below + kCapSlack);
      ++out.queries;
      last_d_[p] = d;
      moved_[p] = 0.0;
      known_[p] = true;
      out.distance = std::min(out.distance, d);
      out.hit = out.hit || d < m_.clearance;
    }
  }
  for (std::size_t k = 0; k < m_.self_pairs.size(); ++k) {
    const auto [a, b] = m_.self_pairs[k];
    const std::size_t p = 2 * m_.shapes.size() + k;
    if (have_prev) moved_[p] += m_.relative_motion(a, b, prev_q_, q);
    if (known_[p] && last_d_[p] - moved_[p] >= self_skip_below) continue;
    const Iso3 X_VA = m_.shape_pose(a, frames()), X_VB = m_.shape_pose(b, frames());
    // The capsules' distance is a lower bound too: where it is beyond skip_below the exact
    // distance is not needed, and it bounds the next states as well.
    const double lower = m_.self_lower_bound(a, X_VA, b, X_VB);
    if (lower >= self_skip_below) {
      last_d_[p] = lower;
      moved_[p] = 0.0;
      known_[p] = true;
      continue;
    }
    const double d = m_.self_distance(a, X_VA, b, X_VB);
    ++out.queries;
    last_d_[p] = d;
    moved_[p] = 0.0;
    known_[p] = true;
    out.self_distance = std::min(out.self_distance, d);
    out.hit = out.hit || d < m_.self_clearance;
  }
  prev_q_ = q;
  return out;
}

namespace {

constexpr std::size_t kMaxStatesPerStep = 1000000;
constexpr std::size_t kChunk = 1024;  // samples per thread's walk

std::string place_text(const MotionPlace& p, std::size_t samples) {
  std::ostringstream out;
  out.precision(3);
  out << std::fixed;
  if (p.fraction > 0.0) {
    out << "between samples " << p.sample << " and " << p.sample + 1 << " of " << samples << " (t = " << p.t << " s)";
  } else {
    out << "at sample " << p.sample << " of " << samples << " (t = " << p.t << " s)";
  }
  return out.str();
}

}  // namespace

std::string obstacle_text(const Clearance& c) {
  return c.obstacle == "self" ? "link '" + c.other_link + "'" : "the " + c.obstacle;
}

std::string pair_text(const Clearance& c) {
  std::ostringstream out;
  out.precision(1);
  out << std::fixed << "link '" << c.link << "' ";
  if (c.distance <= 0.0) {
    out << "touches or enters " << obstacle_text(c);
  } else {
    out << "is " << c.distance * 1e3 << " mm from " << obstacle_text(c);
  }
  out << " (clearance " << c.margin * 1e3 << " mm)";
  return out.str();
}

std::string MotionCheck::message() const {
  if (!first_hit) return "";
  return std::string("collision in the ") + to_string(first_hit->phase) + " phase " + place_text(*first_hit, samples) +
         ": " + pair_text(first_hit->clearance);
}

std::string MotionCheck::summary() const {
  std::ostringstream out;
  out.precision(3);
  out << std::fixed << "clearance: ";
  const auto smallest = [&](const MotionPlace& p, double margin) {
    const Clearance& c = p.clearance;
    out << std::setprecision(1) << "smallest " << c.distance * 1e3 << " mm (link '" << c.link << "' to "
        << obstacle_text(c) << ", " << to_string(p.phase) << " phase " << place_text(p, samples) << "), margin "
        << std::setprecision(1) << margin * 1e3 << " mm";
  };
  if (!closest && !closest_self) {
    out << "nothing to check (no collision shapes or obstacles)";
  } else {
    if (closest) smallest(*closest, clearance_margin);
    else out << "no obstacle checked";
    if (closest_self) {
      out << "; between the links: ";
      smallest(*closest_self, self_margin);
    }
  }
  out << "; " << samples << " samples, " << states - samples << " states between them, " << queries
      << " distance queries";
  return out.str();
}

MotionCheck check_motion(const Checker& checker, std::span<const arm::JointSample> samples,
                         std::span<const Phase> phases, const MotionCheckOptions& options) {
  const Checker::Impl& m = checker.impl();
  if (!(options.max_step > 0.0) || !std::isfinite(options.max_step))
    throw InputError("collision check: max_step must be finite and > 0");
  if (phases.size() != 1 && phases.size() != samples.size())
    throw InputError("collision check: " + std::to_string(phases.size()) + " phases for " +
                     std::to_string(samples.size()) + " samples");
  const auto n = static_cast<Eigen::Index>(m.model.dof());
  // The states between each sample and the next.
  std::vector<std::uint32_t> between(samples.size(), 0);
  std::size_t states = samples.size();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& q = samples[i].q;
    if (q.size() != n || !q.allFinite())
      throw InputError("collision check: sample " + std::to_string(i) + ": q must have " + std::to_string(n) +
                       " finite values");
    if (i + 1 < samples.size() && samples[i + 1].q.size() == n) {
      const double bound = checker.motion_bound(q, samples[i + 1].q);
      const double k = std::ceil(bound / options.max_step);
      if (k > static_cast<double>(kMaxStatesPerStep))
        throw ProcessingError("collision check: the step from sample " + std::to_string(i) + " to " +
                              std::to_string(i + 1) + " moves a link up to " + std::to_string(bound) +
                              " m: too far to check between them");
      between[i] = k > 1.0 ? static_cast<std::uint32_t>(k) - 1 : 0;
      states += between[i];
    }
  }
  const auto phase_of = [&](std::size_t i) { return phases.size() == 1 ? phases[0] : phases[i]; };

  struct Found {
    double d = 1e300;
    std::size_t sample = 0;
    std::uint32_t sub = 0;  // 0: the sample; k: the k-th state after it
  };
  struct ChunkResult {
    Found closest, closest_self;
    bool hit = false;
    Found first_hit;
    std::size_t queries = 0;
  };
  const std::size_t chunks = (samples.size() + kChunk - 1) / kChunk;
  std::vector<ChunkResult> results(chunks);
  parallel_for(chunks, options.threads, 1, [&](std::size_t c) {
    ChunkResult& r = results[c];
    Walker walker(m);
    const std::size_t end = std::min(samples.size(), (c + 1) * kChunk);
    Eigen::VectorXd q(n);
    for (std::size_t i = c * kChunk; i < end; ++i) {
      const Phase phase = phase_of(i);
      for (std::uint32_t k = 0; k <= between[i]; ++k) {
        if (k == 0) {
          q = samples[i].q;
        } else {
          const double f = static_cast<double>(k) / (between[i] + 1);
          q = (1.0 - f) * samples[i].q + f * samples[i + 1].q;
        }
        // A state between two samples is checked in the phase of the first.
        const Walker::Step s =
            walker.step(q, phase, std::max(m.clearance, r.closest.d), std::max(m.self_clearance, r.closest_self.d));
        r.queries += s.queries;
        if (s.distance < r.closest.d) r.closest = Found{s.distance, i, k};
        if (s.self_distance < r.closest_self.d) r.closest_self = Found{s.self_distance, i, k};
        if (!r.hit && s.hit) {
          r.hit = true;
          r.first_hit = Found{0.0, i, k};
        }
      }
    }
  });

  MotionCheck out;
  out.samples = samples.size();
  out.states = states;
  out.clearance_margin = m.clearance;
  out.self_margin = m.self_clearance;
  std::optional<Found> closest, closest_self, hit;
  for (const ChunkResult& r : results) {
    out.queries += r.queries;
    if (r.closest.d < 1e300 && (!closest || r.closest.d < closest->d)) closest = r.closest;
    if (r.closest_self.d < 1e300 && (!closest_self || r.closest_self.d < closest_self->d)) closest_self = r.closest_self;
    if (r.hit && !hit) hit = r.first_hit;  // chunks are in time order
  }
  const auto place = [&](const Found& f, Pairs pairs) {
    MotionPlace p;
    p.sample = f.sample;
    p.phase = phase_of(f.sample);
    p.fraction = f.sub == 0 ? 0.0 : static_cast<double>(f.sub) / (between[f.sample] + 1);
    Eigen::VectorXd q = samples[f.sample].q;
    p.t = samples[f.sample].t;
    if (f.sub > 0) {
      q = (1.0 - p.fraction) * q + p.fraction * samples[f.sample + 1].q;
      p.t += p.fraction * (samples[f.sample + 1].t - samples[f.sample].t);
    }
    p.clearance = checker.query(q, p.phase, pairs);
    return p;
  };
  if (closest) out.closest = place(*closest, Pairs::kObstacles);
  if (closest_self) out.closest_self = place(*closest_self, Pairs::kSelf);
  if (hit) out.first_hit = place(*hit, Pairs::kAll);
  return out;
}

}  // namespace aimpath::collision
