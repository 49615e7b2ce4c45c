#include "aimpath/arm/place.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "aimpath/arm/kinematics.hpp"
#include "aimpath/core/error.hpp"

namespace aimpath::arm {
namespace {

// The coarse grid: this many values per searched coordinate, from −bound to +bound.
constexpr int kGridLevels = 5;
// The grid judges on at most this many of the planned points (every k-th, and the last).
constexpr std::size_t kCoarsePoints = 24;
// Pattern search: from this many of the best grid nodes, steps starting at a quarter of
// the bounds, halved when no neighbour improves, until under kMinStep / kMinYawStep or
// after kMaxPatternSteps moves.
constexpr int kStarts = 3;
// With the whole motion verified: after the pattern searches' answers, up to this many of
// the best grid nodes are candidates too, while no pose found so far passes.
constexpr std::size_t kGridFallbacks = 64;
constexpr double kMinStep = 2e-3;                      // m
constexpr double kMinYawStep = 0.2 * M_PI / 180.0;     // rad
constexpr int kMaxPatternSteps = 60;
// Weights of the cost, lexicographic in effect: a point missed (or in collision) outweighs
// any miss distance, a metre of misses any margin shortfall, and the margin any move.
constexpr double kPerMissedPoint = 1e3;
constexpr double kPerMetreMissed = 1e2;
constexpr double kPerMarginShortfall = 10.0;
constexpr double kPerMove = 0.1;

void check_non_negative(double v, const char* what) {
  if (!std::isfinite(v) || v < 0.0)
    throw InputError(std::string("place: ") + what + " must be finite and >= 0, got " + std::to_string(v));
}

struct Move {
  std::array<double, 4> c{0, 0, 0, 0};  // x, y, z (m), yaw (rad)
  Iso3 X_VVm() const {
    Iso3 X = Iso3::Identity();
    X.translation() = Vec3(c[0], c[1], c[2]);
    X.linear() = Eigen::AngleAxisd(c[3], Vec3::UnitZ()).toRotationMatrix();
    return X;
  }
};

// One target of the search: a planned point, or a standoff point (index −1 or N).
struct Target {
  IkTarget ik;
  long index = 0;
};

struct Score {
  double cost = std::numeric_limits<double>::infinity();
  std::size_t missed = 0, collisions = 0;
  double miss = 0.0;     // m, summed over missed points
  double margin = 0.0;   // the smallest normalised margin (1 = just meets both)
  double manip = 0.0, limit = 0.0;
  std::size_t worst = 0;
};

double limit_margin(const ArmModel& model, const Eigen::VectorXd& q, double revolute_margin, double& normalised) {
  double least = std::numeric_limits<double>::infinity();
  normalised = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < model.dof(); ++j) {
    const ArmJoint& J = model.joints[j];
    if (J.upper - J.lower > 1e8) continue;  // continuous
    const double m = std::min(q[static_cast<Eigen::Index>(j)] - J.lower, J.upper - q[static_cast<Eigen::Index>(j)]);
    const double need = J.type == ArmJoint::Type::kRevolute ? revolute_margin : 0.05 * (J.upper - J.lower);
    least = std::min(least, m);
    normalised = std::min(normalised, need > 0.0 ? m / need : std::numeric_limits<double>::infinity());
  }
  return least;
}

double move_size(const Move& m, const PlaceBounds& b) {
  const std::array<double, 4> bound{b.x, b.y, b.z, b.yaw};
  double s = 0.0;
  for (int k = 0; k < 4; ++k)
    if (bound[k] > 0.0) s += std::abs(m.c[k]) / bound[k];
  return s;
}

// Follows the targets from the first (the global solve, nearest home) by local solves
// seeded by the previous one, as the joint trajectory is solved, and scores the pose.
// With first_seed (the first target's joints at a neighbouring pose), the first target is
// solved locally from it, globally only when that fails; first_out receives its joints.
Score evaluate(const ArmModel& model, const Iso3& X_VB, const std::vector<Target>& targets, const Move& move,
               const PlaceOptions& o, const Eigen::VectorXd* first_seed = nullptr,
               Eigen::VectorXd* first_out = nullptr) {
  const Iso3 X_VVm = move.X_VVm();
  const Iso3 X_VBm = X_VVm * X_VB;
  Score sc;
  sc.margin = std::numeric_limits<double>::infinity();
  sc.manip = sc.limit = std::numeric_limits<double>::infinity();
  Eigen::VectorXd q;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    IkSolution sol;
    if (i > 0) {
      sol = solve_ik(model, X_VBm, targets[i].ik, q, o.ik);
    } else {
      if (first_seed) sol = solve_ik(model, X_VBm, targets[i].ik, *first_seed, o.ik);
      if (!first_seed || sol.status != IkStatus::kSolved)
        sol = solve_ik_global(model, X_VBm, targets[i].ik, home(model), o.ik);
      if (first_out) *first_out = sol.q;
    }
    q = sol.q;
    if (sol.status != IkStatus::kSolved) {
      ++sc.missed;
      sc.miss += sol.position_error + 0.1 * sol.approach_error;
      sc.margin = 0.0;
      continue;
    }
    const double w = manipulability(model, X_VBm, q);
    double lim_norm = 0.0;
    const double lim = limit_margin(model, q, o.limit_margin, lim_norm);
    const double m = std::min(o.min_manipulability > 0.0 ? w / o.min_manipulability : std::numeric_limits<double>::infinity(),
                              lim_norm);
    if (m < sc.margin) {
      sc.margin = m;
      sc.worst = i;
    }
    sc.manip = std::min(sc.manip, w);
    sc.limit = std::min(sc.limit, lim);
    if (o.collision_free && !o.collision_free(X_VVm, q, targets[i].index)) ++sc.collisions;
  }
  const double shortfall = std::clamp(1.0 - std::min(sc.margin, 1.0), 0.0, 1.0);
  sc.cost = kPerMissedPoint * double(sc.missed + sc.collisions) + kPerMetreMissed * sc.miss +
            kPerMarginShortfall * shortfall + kPerMove * move_size(move, o.bounds);
  return sc;
}

}  // namespace

double manipulability(const ArmModel& model, const Iso3& X_VB, const Eigen::VectorXd& q) {
  Jacobian J;
  const Iso3 X = forward_kinematics(model, X_VB, q, J);
  const auto n = static_cast<Eigen::Index>(model.dof());
  Eigen::MatrixXd T;
  if (model.dof() >= 6) {
    T = J;
  } else {
    // Position rows, and the angular rows on two axes ⟂ a (turning about a is free).
    const Vec3 a = X.linear().col(2), e1 = X.linear().col(0), e2 = X.linear().col(1);
    (void)a;
    T.resize(5, n);
    T.topRows(3) = J.topRows(3);
    T.row(3) = e1.transpose() * J.bottomRows(3);
    T.row(4) = e2.transpose() * J.bottomRows(3);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(T);
  const Eigen::VectorXd& s = svd.singularValues();
  const Eigen::Index task = std::min<Eigen::Index>(T.rows(), n);
  // Fewer joints than task rows: the arm cannot follow every direction (σ = 0).
  return T.rows() > n ? 0.0 : s[task - 1];
}

PlaceResult find_place(const ArmModel& model, const Iso3& X_VB, const path::Trajectory& trajectory,
                       const PlaceOptions& options) {
  const auto& pts = trajectory.points;
  if (pts.empty()) throw InputError("place: the trajectory has no points");
  check_non_negative(options.bounds.x, "bound x");
  check_non_negative(options.bounds.y, "bound y");
  check_non_negative(options.bounds.z, "bound z");
  check_non_negative(options.bounds.yaw, "bound yaw");
  check_non_negative(options.min_manipulability, "manipulability margin");
  check_non_negative(options.limit_margin, "joint-limit margin");
  check_non_negative(options.standoff, "standoff");

  // Every target in the order the arm meets it: standoff, the points, standoff.
  std::vector<Target> all;
  const long N = static_cast<long>(pts.size());
  if (options.standoff > 0.0) all.push_back({IkTarget{pts.front().p - options.standoff * pts.front().a, pts.front().a, pts.front().n}, -1});
  for (long i = 0; i < N; ++i) all.push_back({IkTarget{pts[i].p, pts[i].a, pts[i].n}, i});
  if (options.standoff > 0.0) all.push_back({IkTarget{pts.back().p - options.standoff * pts.back().a, pts.back().a, pts.back().n}, N});
  std::vector<Target> coarse;
  const std::size_t stride = std::max<std::size_t>(1, (all.size() + kCoarsePoints - 1) / kCoarsePoints);
  for (std::size_t i = 0; i < all.size(); i += stride) coarse.push_back(all[i]);
  if (coarse.back().index != all.back().index) coarse.push_back(all.back());

  PlaceResult result;
  result.collisions_checked = static_cast<bool>(options.collision_free);
  result.reachable_before = check_reach(model, X_VB, trajectory, options.ik).reachable;

  // The coarse grid.
  const std::array<double, 4> bound{options.bounds.x, options.bounds.y, options.bounds.z, options.bounds.yaw};
  std::array<int, 4> levels{};
  for (int k = 0; k < 4; ++k) levels[k] = bound[k] > 0.0 ? kGridLevels : 1;
  struct Node {
    Move move;
    double cost;
  };
  std::vector<Node> nodes;
  for (int i0 = 0; i0 < levels[0]; ++i0)
    for (int i1 = 0; i1 < levels[1]; ++i1)
      for (int i2 = 0; i2 < levels[2]; ++i2)
        for (int i3 = 0; i3 < levels[3]; ++i3) {
          Move m;
          const std::array<int, 4> idx{i0, i1, i2, i3};
          for (int k = 0; k < 4; ++k)
            m.c[k] = levels[k] == 1 ? 0.0 : bound[k] * (-1.0 + 2.0 * idx[k] / (levels[k] - 1));
          nodes.push_back({m, evaluate(model, X_VB, coarse, m, options).cost});
          ++result.evaluations;
        }
  std::stable_sort(nodes.begin(), nodes.end(), [](const Node& a, const Node& b) { return a.cost < b.cost; });

  // Pattern search on every target from a grid node.
  struct Candidate {
    Move move;
    Score pattern;  // as the search judged it (the first target from its neighbour's joints)
  };
  const auto pattern_search = [&](const Move& from) {
    Move cur = from;
    Eigen::VectorXd cur_first;
    Score cur_score = evaluate(model, X_VB, all, cur, options, nullptr, &cur_first);
    ++result.evaluations;
    std::array<double, 4> step{};
    for (int k = 0; k < 4; ++k) step[k] = 0.25 * bound[k];
    for (int it = 0; it < kMaxPatternSteps; ++it) {
      if (step[0] < kMinStep && step[1] < kMinStep && step[2] < kMinStep && step[3] < kMinYawStep) break;
      Move next = cur;
      Score next_score = cur_score;
      Eigen::VectorXd next_first = cur_first;
      for (int k = 0; k < 4; ++k) {
        if (bound[k] == 0.0) continue;
        for (const double sign : {-1.0, 1.0}) {
          Move m = cur;
          m.c[k] = std::clamp(cur.c[k] + sign * step[k], -bound[k], bound[k]);
          if (m.c[k] == cur.c[k]) continue;
          Eigen::VectorXd first;
          const Score s = evaluate(model, X_VB, all, m, options, &cur_first, &first);
          ++result.evaluations;
          if (s.cost < next_score.cost - 1e-12) {
            next = m;
            next_score = s;
            next_first = first;
          }
        }
      }
      if (next_score.cost < cur_score.cost - 1e-12) {
        cur = next;
        cur_score = next_score;
        cur_first = next_first;
      } else {
        for (double& s : step) s *= 0.5;
      }
    }
    return Candidate{cur, cur_score};
  };
  std::vector<Candidate> candidates;
  const auto add = [&](const Candidate& c) {
    for (const Candidate& o : candidates)
      if (o.move.c == c.move.c) return;
    candidates.push_back(c);
  };
  for (std::size_t i = 0; i < static_cast<std::size_t>(kStarts) && i < nodes.size(); ++i)
    add(pattern_search(nodes[i].move));
  // The search's pick: the lowest cost (the first on ties); then the others by cost.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.pattern.cost < b.pattern.cost; });

  // Each answer is judged as the coarse grid judges: the first point's branch nearest home.
  const auto judge = [&](const Move& m) {
    ++result.evaluations;
    return evaluate(model, X_VB, all, m, options);
  };
  const auto meets = [](const Score& s) { return s.missed == 0 && s.collisions == 0 && s.margin >= 1.0; };
  Move best_move = candidates.front().move;
  Score best = judge(best_move);
  if (options.verify) {
    // The whole motion from each pose meeting every point-wise margin, best first, until
    // one passes: the pattern searches' answers, then the grid nodes in the order of their
    // cost (spread over the bounds, where the searches' answers may lie close together).
    bool have_failure = false;
    std::size_t next_node = 0;
    for (std::size_t k = 0; result.verified_candidates < kPlaceMaxVerified; ++k) {
      while (k == candidates.size() && next_node < nodes.size() && next_node < kGridFallbacks)
        add(Candidate{nodes[next_node++].move, Score{}});  // a pose already there adds none
      if (k == candidates.size()) break;
      const Move m = candidates[k].move;
      const Score s = k == 0 ? best : judge(m);
      if (!meets(s)) continue;
      ++result.verified_candidates;
      const std::string verdict = options.verify(m.X_VVm());
      if (verdict.empty()) {
        result.verified = true;
        best_move = m;
        best = s;
        break;
      }
      if (!have_failure) {
        // Reported when none passes: the first (best) pose's failure, and that pose.
        result.verification = verdict;
        have_failure = true;
        best_move = m;
        best = s;
      }
    }
    if (result.verified) result.verification.clear();
  }
  result.move_xyz = Vec3(best_move.c[0], best_move.c[1], best_move.c[2]);
  result.move_yaw = best_move.c[3];
  result.X_VVm = best_move.X_VVm();
  result.reach = check_reach(model, result.X_VVm * X_VB, trajectory, options.ik);
  result.standoff_reached = options.standoff == 0.0 || best.missed == 0;
  result.min_manipulability = best.manip;
  result.min_limit_margin = best.limit;
  const long worst = all[best.worst].index;
  result.worst_point = static_cast<std::size_t>(std::clamp<long>(worst, 0, N - 1));
  result.found = meets(best) && result.reach.reachable == pts.size() && (!options.verify || result.verified);
  return result;
}

path::Trajectory moved_trajectory(const path::Trajectory& trajectory, const Iso3& X_VVm) {
  const Iso3 X_VmV = X_VVm.inverse();
  const Mat3 R = X_VmV.linear();
  path::Trajectory out = trajectory;
  for (path::TrajectoryPoint& p : out.points) {
    p.p = X_VmV * p.p;
    p.a = R * p.a;
    p.n = R * p.n;
    p.o = R * p.o;
  }
  for (Vec3& t : out.targets) t = X_VmV * t;
  return out;
}

}  // namespace aimpath::arm
