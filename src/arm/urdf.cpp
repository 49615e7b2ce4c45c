#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/core/geometry.hpp"
#include "aimpath/core/file_read.hpp"
#include "aimpath/core/quote.hpp"

namespace aimpath::arm {
namespace {

// urdfdom reports its errors through console_bridge (to stderr by default); the library
// never prints, so they are captured here and put into the exception's message.
class CaptureOutput : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first_error.empty()) first_error = text;
  }
  std::string first_error;
};

std::mutex g_console_mutex;  // console_bridge's handler is process-wide

// The XML parser under urdfdom (TinyXML) descends one stack frame per element, so text
// nested deep enough overflows the stack; a URDF needs about 5 levels
// (robot/link/visual/geometry/mesh). The nesting is measured before parsing by a scan of
// the markup that skips comments, CDATA, processing instructions, declarations and quoted
// attribute values; malformed markup is left for the parser to report.
constexpr int kMaxUrdfDepth = 100;

void check_nesting(std::string_view xml, const std::string& name) {
  int depth = 0;
  std::size_t line = 1;
  std::size_t i = 0;
  auto skip_past = [&](std::string_view end) {
    const std::size_t at = xml.find(end, i);
    const std::size_t stop = at == std::string_view::npos ? xml.size() : at + end.size();
    for (; i < stop; ++i) line += xml[i] == '\n';
  };
  while (i < xml.size()) {
    const char c = xml[i];
    if (c != '<') {
      line += c == '\n';
      ++i;
      continue;
    }
    const std::string_view rest = xml.substr(i);
    if (rest.starts_with("<!--")) skip_past("-->");
    else if (rest.starts_with("<![CDATA[")) skip_past("]]>");
    else if (rest.starts_with("<?")) skip_past("?>");
    else if (rest.starts_with("<!")) skip_past(">");
    else if (rest.starts_with("</")) {
      depth = std::max(0, depth - 1);
      skip_past(">");
    } else {
      // A start tag: to its '>' outside quotes; "/>" closes it at once.
      const std::size_t tag_line = line;
      char quote = 0, previous = 0;
      for (++i; i < xml.size(); ++i) {
        const char k = xml[i];
        line += k == '\n';
        if (quote != 0) {
          if (k == quote) quote = 0;
        } else if (k == '"' || k == '\'') {
          quote = k;
        } else if (k == '>') {
          break;
        }
        previous = k;
      }
      ++i;
      if (previous != '/' && ++depth > kMaxUrdfDepth)
        throw InputError(name + ": line " + std::to_string(tag_line) + ": elements nested deeper than " +
                         std::to_string(kMaxUrdfDepth) + " levels (a URDF needs about 5)");
    }
  }
}

Iso3 to_iso(const urdf::Pose& pose) {
  Iso3 X = Iso3::Identity();
  X.translation() = Vec3(pose.position.x, pose.position.y, pose.position.z);
  const auto& r = pose.rotation;
  X.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  return X;
}

// The <collision> shapes of one link, in the frame of the body it moves with (X_FL: the
// link's frame in it).
void add_collision_shapes(const urdf::Link& link, int body, const Iso3& X_FL, bool tool, const std::string& name,
                          std::vector<CollisionShape>& out) {
  for (const auto& c : link.collision_array) {
    if (!c || !c->geometry) continue;
    const std::string where = name + ": link '" + link.name + "': <collision>";
    CollisionShape shape;
    shape.link = link.name;
    shape.body = body;
    shape.X_FS = X_FL * to_iso(c->origin);
    shape.tool = tool;
    const urdf::Geometry& g = *c->geometry;
    switch (g.type) {
      case urdf::Geometry::BOX: {
        const auto& b = static_cast<const urdf::Box&>(g);
        shape.type = CollisionShape::Type::kBox;
        shape.size = Vec3(b.dim.x, b.dim.y, b.dim.z);
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& y = static_cast<const urdf::Cylinder&>(g);
        shape.type = CollisionShape::Type::kCylinder;
        shape.size = Vec3(y.radius, y.length, 1.0);
        break;
      }
      case urdf::Geometry::SPHERE: {
        shape.type = CollisionShape::Type::kSphere;
        shape.size = Vec3(static_cast<const urdf::Sphere&>(g).radius, 1.0, 1.0);
        break;
      }
      case urdf::Geometry::MESH: {
        const auto& m = static_cast<const urdf::Mesh&>(g);
        shape.type = CollisionShape::Type::kMesh;
        shape.size = Vec3(m.scale.x, m.scale.y, m.scale.z);
        shape.mesh_file = m.filename;
        if (shape.mesh_file.rfind("file://", 0) == 0) shape.mesh_file = shape.mesh_file.substr(7);
        if (shape.mesh_file.empty() || shape.mesh_file.find("://") != std::string::npos)
          throw InputError(where + ": mesh filename '" + m.filename + "': a file name or file:// URI expected");
        break;
      }
    }
    if (!shape.size.allFinite() || !(shape.size.minCoeff() > 0.0))
      throw InputError(where + ": sizes must be finite and > 0");
    if (shape.type == CollisionShape::Type::kCylinder || shape.type == CollisionShape::Type::kSphere)
      shape.size.tail(shape.type == CollisionShape::Type::kSphere ? 2 : 1).setZero();
    out.push_back(std::move(shape));
  }
}

// The SRDF's <disable_collisions> elements under <robot>. The text has already been parsed by
// urdfdom (so it is XML with a <robot> root) and its nesting checked.
std::vector<AllowedCollision> parse_allowed_collisions(std::string_view xml, const urdf::ModelInterface& model,
                                                       const std::string& name) {
  TiXmlDocument doc;
  doc.Parse(std::string(xml).c_str());
  const TiXmlElement* robot = doc.RootElement();
  std::vector<AllowedCollision> out;
  if (!robot) return out;
  for (const TiXmlElement* e = robot->FirstChildElement("disable_collisions"); e != nullptr;
       e = e->NextSiblingElement("disable_collisions")) {
    const std::string where = name + ": line " + std::to_string(e->Row()) + ": <disable_collisions>";
    AllowedCollision pair;
    for (const auto& [attribute, value] : {std::pair{"link1", &pair.link1}, std::pair{"link2", &pair.link2}}) {
      const char* text = e->Attribute(attribute);
      if (text == nullptr) throw InputError(where + ": no " + attribute + " attribute");
      *value = text;
      if (!valid_utf8(*value)) throw InputError(where + ": " + attribute + " is not valid UTF-8");
      if (!model.getLink(*value))
        throw InputError(where + ": " + attribute + " " + quote(*value) + " is not a link of the robot");
    }
    if (pair.link1 == pair.link2) throw InputError(where + ": link1 and link2 are the same link " + quote(pair.link1));
    if (const char* reason = e->Attribute("reason")) {
      pair.reason = reason;
      if (!valid_utf8(pair.reason)) throw InputError(where + ": reason is not valid UTF-8");
    }
    out.push_back(std::move(pair));
  }
  return out;
}

}  // namespace

bool ArmModel::collision_allowed(std::string_view a, std::string_view b) const {
  for (const AllowedCollision& p : allowed_collisions)
    if ((p.link1 == a && p.link2 == b) || (p.link1 == b && p.link2 == a)) return true;
  return false;
}

std::vector<std::string> ArmModel::joint_names() const {
  std::vector<std::string> names;
  for (const auto& j : joints) names.push_back(j.name);
  return names;
}

Eigen::VectorXd ArmModel::clamp(const Eigen::VectorXd& q) const {
  Eigen::VectorXd out = q;
  for (std::size_t i = 0; i < joints.size(); ++i) out[i] = std::clamp(q[i], joints[i].lower, joints[i].upper);
  return out;
}

ArmModel parse_urdf(std::string_view xml, std::string_view name_view, const UrdfOptions& options) {
  const std::string name(name_view);
  if (!(options.accel_time > 0.0) || !std::isfinite(options.accel_time))
    throw InputError(name + ": acceleration time must be finite and > 0");
  check_nesting(xml, name);
  urdf::ModelInterfaceSharedPtr model;
  std::string parser_error;
  {
    const std::lock_guard<std::mutex> lock(g_console_mutex);
    CaptureOutput capture;
    console_bridge::useOutputHandler(&capture);
    try {
      model = urdf::parseURDF(std::string(xml));
    } catch (const std::exception& e) {
      capture.first_error = e.what();
      model.reset();
    }
    console_bridge::restorePreviousOutputHandler();
    parser_error = capture.first_error;
  }
  if (!model) {
    std::string what = parser_error.empty() ? "not a valid URDF robot" : parser_error;
    for (char& c : what)
      if (c == '\n' || c == '\r') c = ' ';
    if (what.size() > 300) what = what.substr(0, 300) + "...";
    throw InputError(name + ": " + printable(what));
  }
  const urdf::LinkConstSharedPtr root = model->getRoot();
  if (!root) throw InputError(name + ": no root link");
  // Names end up in JSON documents and messages: they must be text.
  if (!valid_utf8(model->getName()))
    throw InputError(name + ": robot name " + quote(model->getName()) + " is not valid UTF-8");
  {
    std::vector<urdf::LinkSharedPtr> links;
    model->getLinks(links);
    for (const auto& l : links)
      if (!valid_utf8(l->name)) throw InputError(name + ": link name " + quote(l->name) + " is not valid UTF-8");
    for (const auto& [joint_name, joint] : model->joints_)
      if (!valid_utf8(joint_name))
        throw InputError(name + ": joint name " + quote(joint_name) + " is not valid UTF-8");
  }

  // The tip: the requested link, or the only leaf.
  std::string tip = options.tool_link;
  if (tip.empty()) {
    std::vector<urdf::LinkSharedPtr> links;
    model->getLinks(links);
    std::vector<std::string> leaves;
    for (const auto& l : links)
      if (l->child_joints.empty()) leaves.push_back(l->name);
    if (leaves.size() != 1) {
      std::string list;
      for (const auto& l : leaves) list += (list.empty() ? "" : ", ") + quote(l);
      throw InputError(name + ": not a serial chain: " + std::to_string(leaves.size()) +
                       " leaf links (" + list + "); name the tool link");
    }
    tip = leaves[0];
  }
  urdf::LinkConstSharedPtr link = model->getLink(tip);
  if (!link) throw InputError(name + ": tool link " + quote(tip) + " not found");

  // Walk from the tip to the root, then build the chain base → tip.
  std::vector<urdf::JointConstSharedPtr> chain;
  for (int guard = 0; link && link->parent_joint; ++guard) {
    if (guard > 10000) throw InputError(name + ": link tree too deep");
    chain.push_back(link->parent_joint);
    link = model->getLink(link->parent_joint->parent_link_name);
  }
  std::reverse(chain.begin(), chain.end());

  ArmModel arm;
  arm.name = model->getName();
  arm.base_link = root->name;
  arm.tool_link = tip;
  Iso3 pending = Iso3::Identity();  // fixed transforms since the last movable joint
  add_collision_shapes(*root, -1, pending, root->name == tip, name, arm.collision);
  for (const auto& j : chain) {
    const std::string where = name + ": joint " + quote(j->name);
    const Iso3 X = to_iso(j->parent_to_joint_origin_transform);
    const urdf::LinkConstSharedPtr child = model->getLink(j->child_link_name);
    const int body = static_cast<int>(arm.joints.size()) - 1;
    if (j->type == urdf::Joint::FIXED) {
      pending = pending * X;
      if (child) add_collision_shapes(*child, body, pending, child->name == tip, name, arm.collision);
      continue;
    }
    if (j->type != urdf::Joint::REVOLUTE && j->type != urdf::Joint::CONTINUOUS &&
        j->type != urdf::Joint::PRISMATIC)
      throw InputError(where + ": type not supported in a serial arm (revolute, continuous, prismatic, fixed)");
    if (j->mimic) throw InputError(where + ": mimic joints are not supported");
    ArmJoint aj;
    aj.name = j->name;
    aj.type = j->type == urdf::Joint::PRISMATIC ? ArmJoint::Type::kPrismatic : ArmJoint::Type::kRevolute;
    aj.X_PJ = pending * X;
    pending = Iso3::Identity();
    const Vec3 axis(j->axis.x, j->axis.y, j->axis.z);
    if (!axis.allFinite() || axis.norm() < 1e-9) throw InputError(where + ": axis is zero");
    aj.axis_J = axis.normalized();
    if (!j->limits) throw InputError(where + ": no <limit> (velocity limit needed)");
    if (!(j->limits->velocity > 0.0) || !std::isfinite(j->limits->velocity))
      throw InputError(where + ": <limit velocity> must be > 0");
    aj.velocity = j->limits->velocity;
    aj.acceleration = aj.velocity / options.accel_time;
    aj.effort = j->limits->effort;
    if (j->type != urdf::Joint::CONTINUOUS) {
      aj.lower = j->limits->lower;
      aj.upper = j->limits->upper;
      if (!std::isfinite(aj.lower) || !std::isfinite(aj.upper) || aj.lower > aj.upper)
        throw InputError(where + ": <limit lower upper> must be finite with lower <= upper");
    }
    arm.joints.push_back(aj);
    if (child) add_collision_shapes(*child, body + 1, Iso3::Identity(), child->name == tip, name, arm.collision);
  }
  arm.X_LT = pending;
  arm.allowed_collisions = parse_allowed_collisions(xml, *model, name);
  if (arm.joints.size() > 16) throw InputError(name + ": more than 16 movable joints in the chain");
  if (arm.joints.empty()) throw InputError(name + ": no movable joint between " + quote(root->name) + " and " + quote(tip));
  return arm;
}

ArmModel load_urdf(const std::filesystem::path& path, const UrdfOptions& options) {
  ArmModel arm = parse_urdf(read_file_bytes(path), shown_path(path), options);
  for (CollisionShape& shape : arm.collision)
    if (shape.type == CollisionShape::Type::kMesh && std::filesystem::path(shape.mesh_file).is_relative())
      shape.mesh_file = (path.parent_path() / shape.mesh_file).string();
  return arm;
}

Iso3 mount_pose(double x, double y, double z, double roll_deg, double pitch_deg, double yaw_deg) {
  return pose_from_xyz_rpy_deg(x, y, z, roll_deg, pitch_deg, yaw_deg);
}

Iso3 default_mount() { return mount_pose(0.3, 0.0, -0.8, 180.0, 0.0, 0.0); }

}  // namespace aimpath::arm
