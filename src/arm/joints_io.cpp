#include "aimpath/arm/joints_io.hpp"

#include <cmath>
#include <sstream>

#include "aimpath/core/error.hpp"
#include "aimpath/core/formats.hpp"
#include "common/json_reader.hpp"

namespace aimpath::arm {
namespace {

constexpr double kDeg = 180.0 / M_PI;

nlohmann::json vec(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

nlohmann::json mount_json(const Iso3& X_VB) {
  const MountRecord m = mount_record(X_VB);
  return {{"frame", "vehicle"}, {"xyz", jsonio::to_json(m.xyz)}, {"rpy_deg", jsonio::to_json(m.rpy_deg)}};
}

nlohmann::json joints_json(const ArmModel& model) {
  nlohmann::json joints = nlohmann::json::array();
  for (const ArmJoint& j : model.joints) {
    joints.push_back({{"name", j.name},
                      {"type", j.type == ArmJoint::Type::kRevolute ? "revolute" : "prismatic"},
                      {"lower", j.lower},
                      {"upper", j.upper},
                      {"velocity", j.velocity},
                      {"acceleration", j.acceleration},
                      {"effort", j.effort}});
  }
  return joints;
}

// A document whose "samples"/"per_point" array is written one element per line.
std::string with_lines(nlohmann::json doc, const std::string& key, const nlohmann::json& rows) {
  doc[key] = nlohmann::json::array();
  std::string text = doc.dump(1);
  const std::string empty = "\"" + key + "\": []";
  std::string lines = "\"" + key + "\": [\n";
  for (std::size_t i = 0; i < rows.size(); ++i) lines += "  " + rows[i].dump() + (i + 1 < rows.size() ? ",\n" : "\n");
  lines += " ]";
  text.replace(text.find(empty), empty.size(), lines);
  return text + "\n";
}

void check_finite(const JointTrajectory& tr) {
  for (std::size_t i = 0; i < tr.samples.size(); ++i) {
    const JointSample& s = tr.samples[i];
    if (!std::isfinite(s.t) || !s.q.allFinite() || !s.qd.allFinite() || !s.qdd.allFinite())
      throw ProcessingError("joint trajectory: sample " + std::to_string(i) + ": value not finite");
  }
}

}  // namespace

MountRecord mount_record(const Iso3& X_VB) {
  MountRecord m;
  m.xyz = X_VB.translation();
  const Mat3 R = X_VB.linear();
  // URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll).
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  double roll, yaw;
  if (std::abs(R(2, 0)) < 1.0 - 1e-12) {
    roll = std::atan2(R(2, 1), R(2, 2));
    yaw = std::atan2(R(1, 0), R(0, 0));
  } else {
    roll = 0.0;
    yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  m.rpy_deg = Vec3(roll, pitch, yaw) * kDeg;
  return m;
}

std::string joints_to_json(const ArmModel& model, const Iso3& X_VB, const JointTrajectory& tr,
                           double slow_down_factor, double speed) {
  check_finite(tr);
  nlohmann::json rows = nlohmann::json::array();
  double max_p = 0, max_a = 0, max_r = 0;
  nlohmann::json phases = nlohmann::json::array();
  for (std::size_t i = 0; i < tr.samples.size(); ++i) {
    if (i > 0 && tr.samples[i].phase == tr.samples[i - 1].phase) continue;
    std::size_t last = i;
    while (last + 1 < tr.samples.size() && tr.samples[last + 1].phase == tr.samples[i].phase) ++last;
    phases.push_back({{"phase", motion::to_string(tr.samples[i].phase)},
                      {"first_sample", i},
                      {"last_sample", last},
                      {"t_begin_s", tr.samples[i].t},
                      {"t_end_s", tr.samples[last].t}});
  }
  for (const JointSample& s : tr.samples) {
    rows.push_back({{"t", s.t},
                    {"q", vec(s.q)},
                    {"qd", vec(s.qd)},
                    {"qdd", vec(s.qdd)},
                    {"position_error_m", s.position_error},
                    {"approach_error_deg", s.approach_error * kDeg},
                    {"roll_residual_deg", s.roll_residual * kDeg},
                    {"phase", motion::to_string(s.phase)}});
    if (s.target) {  // the planned tool pose, for the receiving side's forward kinematics
      rows.back()["p"] = jsonio::to_json(s.target->p_VT);
      rows.back()["a"] = jsonio::to_json(s.target->a);
      rows.back()["n"] = jsonio::to_json(s.target->n);
    }
    max_p = std::max(max_p, s.position_error);
    max_a = std::max(max_a, s.approach_error);
    max_r = std::max(max_r, s.roll_residual);
  }
  nlohmann::json doc = {{"format", std::string(kJointsFormat)},
                        {"arm", model.name},
                        {"mount", mount_json(X_VB)},
                        {"joints", joints_json(model)},
                        {"task", model.dof() >= 6 ? "pose" : "position+approach"},
                        {"slow_down_factor", slow_down_factor},
                        {"speed", speed},
                        {"duration_s", tr.samples.empty() ? 0.0 : tr.samples.back().t},
                        {"max_position_error_m", max_p},
                        {"max_approach_error_deg", max_a * kDeg},
                        {"max_roll_residual_deg", max_r * kDeg},
                        {"phases", phases}};
  return with_lines(doc, "samples", rows);
}

std::string joints_to_csv(const JointTrajectory& tr) {
  check_finite(tr);
  std::ostringstream out;
  out.precision(17);
  out << "t";
  for (const char* prefix : {"q_", "qd_", "qdd_"})
    for (const auto& name : tr.joint_names) out << ',' << prefix << name;
  out << ",position_error_m,approach_error_deg,roll_residual_deg,phase\n";
  for (const JointSample& s : tr.samples) {
    out << s.t;
    for (const Eigen::VectorXd* v : {&s.q, &s.qd, &s.qdd})
      for (Eigen::Index i = 0; i < v->size(); ++i) out << ',' << (*v)[i];
    out << ',' << s.position_error << ',' << s.approach_error * kDeg << ',' << s.roll_residual * kDeg << ','
        << motion::to_string(s.phase) << '\n';
  }
  return out.str();
}

std::string reach_to_json(const ArmModel& model, const Iso3& X_VB, const ReachReport& report,
                          const PlaceResult* place) {
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = 0; i < report.points.size(); ++i) {
    const ReachPoint& p = report.points[i];
    rows.push_back({{"index", i},
                    {"reachable", p.reachable},
                    {"status", to_string(p.status)},
                    {"miss_m", p.reachable ? 0.0 : p.miss_distance},
                    {"approach_error_deg", p.approach_error * kDeg},
                    {"q", p.q.allFinite() ? vec(p.q) : nlohmann::json()}});
  }
  nlohmann::json doc = {{"format", "aimpath.reach/1"},
                        {"arm", model.name},
                        {"mount", mount_json(X_VB)},
                        {"joints", model.joint_names()},
                        {"points", report.points.size()},
                        {"reachable", report.reachable},
                        {"max_miss_m", report.max_miss},
                        {"first_unreachable", report.first_unreachable < report.points.size()
                                                  ? nlohmann::json(report.first_unreachable)
                                                  : nlohmann::json()}};
  if (place) {
    doc["place"] = {{"found", place->found},
                    {"move",
                     {{"frame", "vehicle"}, {"xyz", jsonio::to_json(place->move_xyz)}, {"yaw_deg", place->move_yaw * kDeg}}},
                    {"reachable", place->reach.reachable},
                    {"standoff_reached", place->standoff_reached},
                    {"min_manipulability", place->min_manipulability},
                    {"min_limit_margin_deg", place->min_limit_margin * kDeg},
                    {"worst_point", place->worst_point},
                    {"collisions_checked", place->collisions_checked},
                    {"evaluations", place->evaluations},
                    {"motion_verified", place->verified},
                    {"verified_candidates", place->verified_candidates}};
    if (!place->verification.empty()) doc["place"]["verification"] = place->verification;
  }
  return with_lines(doc, "per_point", rows);
}

std::string reach_to_csv(const ReachReport& report) {
  std::ostringstream out;
  out.precision(17);
  out << "index,reachable,status,miss_m,approach_error_deg\n";
  for (std::size_t i = 0; i < report.points.size(); ++i) {
    const ReachPoint& p = report.points[i];
    out << i << ',' << (p.reachable ? 1 : 0) << ',' << to_string(p.status) << ','
        << (p.reachable ? 0.0 : p.miss_distance) << ',' << p.approach_error * kDeg << '\n';
  }
  return out.str();
}

}  // namespace aimpath::arm
