#include "aimpath/sim/world.hpp"

#include <mujoco/mujoco.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <sstream>

#include "aimpath/core/error.hpp"

namespace aimpath::sim {

// An arm link as simulated: its joint (from the ArmModel), its mass properties (from the
// URDF: the child link of the joint plus every link fixed to it), its cylinder.
struct World::ArmBody {
  std::string name;  // the URDF link
  double mass = 0.0;
  Vec3 com = Vec3::Zero();         // in the link (body) frame
  Mat3 inertia = Mat3::Zero();     // about com, link frame axes
  LinkHydro hydro;                 // link frame
};

namespace {

// The massless links of a URDF (wrist_roll_link): MuJoCo refuses moving bodies without
// mass ("mass and inertia of moving bodies must be larger than mjMINVAL"); a tenth of a
// gram and 1e-8 kg·m² change no figure of the arm's dynamics visibly (0.002 % of its mass).
constexpr double kMinLinkMass = 1e-4;
constexpr double kMinLinkInertia = 1e-8;

// MuJoCo's error handler: mju_error would print and exit; we throw instead. (MuJoCo's
// own compiler installs a throwing handler in the same way while it compiles.) Warnings
// are counted in mjData::warning; the handler only keeps them from being printed.
void throw_mujoco_error(const char* msg) { throw ProcessingError(std::string("MuJoCo: ") + msg); }
void ignore_mujoco_warning(const char*) {}

void install_mujoco_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = throw_mujoco_error;
    mju_user_warning = ignore_mujoco_warning;
  });
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string vec(const Vec3& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }
std::string quat(const Mat3& R) {
  const Eigen::Quaterniond q(R);
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}
std::string frame(const Iso3& X) {
  return "pos=\"" + vec(X.translation()) + "\" quat=\"" + quat(X.linear()) + "\"";
}

Iso3 to_iso(const urdf::Pose& pose) {
  Iso3 X = Iso3::Identity();
  X.translation() = Vec3(pose.position.x, pose.position.y, pose.position.z);
  const auto& r = pose.rotation;
  X.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  return X;
}

// Mass properties of `link` and every link fixed to it, in link's frame.
void accumulate_inertial(const urdf::LinkConstSharedPtr& link, const Iso3& X_root_link, double& mass, Vec3& first,
                         Mat3& second) {
  if (link->inertial && link->inertial->mass > 0.0) {
    const auto& in = *link->inertial;
    const Iso3 X = X_root_link * to_iso(in.origin);
    Mat3 I_c;
    I_c << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const Mat3 R = X.linear();
    const Vec3 c = X.translation();
    // Second moment about the root origin: R I Rᵀ + m (|c|² 1 − c cᵀ) (parallel axes).
    second += R * I_c * R.transpose() + in.mass * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
    first += in.mass * c;
    mass += in.mass;
  }
  for (const auto& j : link->child_joints) {
    if (j->type != urdf::Joint::FIXED) continue;
    for (const auto& child : link->child_links)
      if (child->name == j->child_link_name)
        accumulate_inertial(child, X_root_link * to_iso(j->parent_to_joint_origin_transform), mass, first, second);
  }
}

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError("sim world: " + what);
}

}  // namespace

void World::ModelDeleter::operator()(mjModel_* m) const { mj_deleteModel(m); }
void World::DataDeleter::operator()(mjData_* d) const { mj_deleteData(d); }

World::World(const WorldOptions& options)
    : options_(options),
      allocator_(options.thrusters),
      failed_(options.thrusters.size(), false),
      current_(options.current) {
  install_mujoco_handlers();
  const auto& veh = options_.vehicle;
  require(std::isfinite(veh.mass) && veh.mass > 0.0, "vehicle mass must be finite and > 0");
  require(std::isfinite(veh.cg_below_cb) && veh.cg_below_cb >= 0.0, "cg_below_cb must be finite and >= 0");
  require(std::isfinite(options_.timestep) && options_.timestep > 0.0 && options_.timestep <= 0.05,
          "timestep must be in (0, 0.05] s");
  require(std::isfinite(options_.water_density) && options_.water_density > 0.0, "water density must be > 0");
  require(std::isfinite(options_.joint_armature) && options_.joint_armature >= 0.0, "joint armature must be >= 0");
  require(options_.arm_hydro.diameter > 0.0 && options_.arm_hydro.drag_coefficient >= 0.0 &&
              options_.arm_hydro.strips >= 1,
          "arm hydro: diameter > 0, drag coefficient >= 0, strips >= 1");
  const double rho = options_.water_density;

  // The arm: the IK's model for the kinematics, the same text for the mass properties.
  Eigen::VectorXd q_trim;
  std::vector<Iso3> X_VL;  // link frames in V at q_trim
  if (options_.with_arm) {
    arm_ = arm::parse_urdf(options_.arm_urdf, "arm URDF");
    const urdf::ModelInterfaceSharedPtr urdf_model = urdf::parseURDF(options_.arm_urdf);
    require(urdf_model != nullptr, "arm URDF: cannot be parsed for inertials");
    const std::size_t n = arm_.dof();
    q_trim = options_.q_trim.size() == 0 ? Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n)) : options_.q_trim;
    require(static_cast<std::size_t>(q_trim.size()) == n && q_trim.allFinite(),
            "q_trim must have " + std::to_string(n) + " finite values");
    options_.q_trim = q_trim;
    Iso3 X = options_.X_VB;
    for (std::size_t i = 0; i < n; ++i) {
      const auto& j = arm_.joints[i];
      const urdf::JointConstSharedPtr uj = urdf_model->getJoint(j.name);
      require(uj != nullptr, "arm URDF: joint '" + j.name + "' not found");
      const urdf::LinkConstSharedPtr link = urdf_model->getLink(uj->child_link_name);
      ArmBody body;
      body.name = link->name;
      Vec3 first = Vec3::Zero();
      Mat3 second = Mat3::Zero();
      accumulate_inertial(link, Iso3::Identity(), body.mass, first, second);
      if (body.mass < kMinLinkMass) {
        body.mass = kMinLinkMass;
        body.com = Vec3::Zero();
        body.inertia = Mat3::Identity() * kMinLinkInertia;
      } else {
        body.com = first / body.mass;
        const Vec3 c = body.com;
        body.inertia = second - body.mass * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
        body.inertia = 0.5 * (body.inertia + body.inertia.transpose()).eval();
        for (int k = 0; k < 3; ++k) body.inertia(k, k) = std::max(body.inertia(k, k), kMinLinkInertia);
      }
      // The cylinder: from the joint to the next joint (the last link: to the tool point).
      body.hydro.p0 = Vec3::Zero();
      body.hydro.p1 = i + 1 < n ? arm_.joints[i + 1].X_PJ.translation() : arm_.X_LT.translation();
      body.hydro.diameter = options_.arm_hydro.diameter;
      body.hydro.drag_coefficient = options_.arm_hydro.drag_coefficient;
      body.hydro.strips = options_.arm_hydro.strips;
      bodies_.push_back(body);
      X = X * j.X_PJ;
      if (j.type == arm::ArmJoint::Type::kRevolute)
        X.rotate(Eigen::AngleAxisd(q_trim[static_cast<Eigen::Index>(i)], j.axis_J));
      else
        X.translate(j.axis_J * q_trim[static_cast<Eigen::Index>(i)]);
      X_VL.push_back(X);
    }
  }

  // Ballast: the whole system neutral; the vehicle's centre of gravity BG below its centre
  // of buoyancy (the origin of V) and shifted in x, y so that with the arm at q_trim the
  // system's centre of gravity is right under its centre of buoyancy (level trim).
  double arm_mass = 0.0, arm_volume = 0.0;
  Vec3 arm_moment_G = Vec3::Zero(), arm_moment_B = Vec3::Zero();
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    arm_mass += bodies_[i].mass;
    arm_moment_G += bodies_[i].mass * (X_VL[i] * bodies_[i].com);
    const double v = bodies_[i].hydro.volume();
    arm_volume += v;
    arm_moment_B += v * (X_VL[i] * bodies_[i].hydro.centre());
  }
  ballast_.total_mass = veh.mass + arm_mass;
  ballast_.arm_volume = arm_volume;
  ballast_.vehicle_volume = ballast_.total_mass / rho - arm_volume;
  require(ballast_.vehicle_volume > 0.0, "the arm displaces more than the whole system weighs");
  // Horizontal: m_v x_Gv + Σ m_i x_i = (M/V)(V_v·0 + Σ V_i x_Bi)  (V origin is the vehicle's CB).
  // With V_total = M/ρ: m_v x_Gv = ρ Σ V_i x_Bi − Σ m_i x_i.
  Vec3 r_G = (rho * arm_moment_B - arm_moment_G) / veh.mass;
  r_G.z() = -veh.cg_below_cb;
  ballast_.r_G_V = r_G;

  hydro_ = vehicle_coefficients(veh.shape, ballast_.vehicle_volume, rho);

  // MJCF.
  const VehicleShape& s = veh.shape;
  const Vec3 I_box(veh.mass / 12.0 * (s.width * s.width + s.height * s.height),
                   veh.mass / 12.0 * (s.length * s.length + s.height * s.height),
                   veh.mass / 12.0 * (s.length * s.length + s.width * s.width));
  std::ostringstream x;
  x << "<mujoco model=\"aimpath_sim\">\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
    << "  <option timestep=\"" << num(options_.timestep)
    << "\" integrator=\"implicit\" gravity=\"0 0 " << num(-kGravity) << "\" density=\"0\" viscosity=\"0\">\n"
    << "    <flag contact=\"disable\"/>\n"
    << "  </option>\n"
    << "  <worldbody>\n"
    << "    <body name=\"vehicle\" " << frame(options_.X_WV) << ">\n"
    << "      <freejoint name=\"vehicle\"/>\n"
    << "      <inertial pos=\"" << vec(r_G) << "\" mass=\"" << num(veh.mass) << "\" diaginertia=\"" << vec(I_box)
    << "\"/>\n"
    << "      <geom name=\"hull\" type=\"box\" size=\"" << vec(Vec3(s.length, s.width, s.height) / 2)
    << "\" contype=\"0\" conaffinity=\"0\"/>\n";
  for (const auto& t : options_.thrusters)
    x << "      <site name=\"" << t.name << "\" pos=\"" << vec(t.p_V) << "\" zaxis=\"" << vec(t.d_V)
      << "\" size=\"0.03\"/>\n";
  std::string indent = "      ";
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    const auto& j = arm_.joints[i];
    const auto& b = bodies_[i];
    const Iso3 X_parent = i == 0 ? options_.X_VB * j.X_PJ : j.X_PJ;
    x << indent << "<body name=\"" << b.name << "\" " << frame(X_parent) << ">\n";
    indent += "  ";
    x << indent << "<joint name=\"" << j.name << "\" type=\""
      << (j.type == arm::ArmJoint::Type::kRevolute ? "hinge" : "slide") << "\" axis=\"" << vec(j.axis_J)
      << "\" armature=\"" << num(options_.joint_armature) << "\"";
    if (j.lower > -1e8 && j.upper < 1e8)
      x << " limited=\"true\" range=\"" << num(j.lower) << " " << num(j.upper) << "\"";
    x << "/>\n";
    const Mat3& I = b.inertia;
    x << indent << "<inertial pos=\"" << vec(b.com) << "\" mass=\"" << num(b.mass) << "\" fullinertia=\""
      << num(I(0, 0)) << " " << num(I(1, 1)) << " " << num(I(2, 2)) << " " << num(I(0, 1)) << " " << num(I(0, 2))
      << " " << num(I(1, 2)) << "\"/>\n";
    if (b.hydro.length() > 0.0)
      x << indent << "<geom type=\"capsule\" fromto=\"" << vec(b.hydro.p0) << " " << vec(b.hydro.p1)
        << "\" size=\"" << num(b.hydro.diameter / 2) << "\" contype=\"0\" conaffinity=\"0\"/>\n";
    if (i + 1 == bodies_.size()) x << indent << "<site name=\"tool\" " << frame(arm_.X_LT) << " size=\"0.01\"/>\n";
  }
  for (std::size_t i = bodies_.size(); i-- > 0;) {
    indent.resize(indent.size() - 2);
    x << indent << "</body>\n";
  }
  x << "    </body>\n";
  for (const SceneryGeom& g : options_.scenery) {
    static constexpr const char* kType[] = {"plane", "box", "sphere", "cylinder", "ellipsoid"};
    require(g.X_WG.matrix().allFinite() && g.size.allFinite() && (g.size.array() >= 0.0).all(),
            "scenery geom '" + g.name + "': pose and size must be finite, size >= 0");
    x << "    <geom name=\"" << g.name << "\" type=\"" << kType[static_cast<int>(g.type)] << "\" "
      << frame(g.X_WG) << " size=\"" << vec(g.size) << "\" rgba=\"" << num(g.rgba[0]) << " " << num(g.rgba[1])
      << " " << num(g.rgba[2]) << " " << num(g.rgba[3]) << "\" contype=\"0\" conaffinity=\"0\" group=\"1\"/>\n";
  }
  x << "  </worldbody>\n  <actuator>\n";
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    const auto& j = arm_.joints[i];
    x << "    <motor name=\"" << j.name << "\" joint=\"" << j.name << "\"";
    if (j.effort > 0.0) x << " ctrllimited=\"true\" ctrlrange=\"" << num(-j.effort) << " " << num(j.effort) << "\"";
    x << "/>\n";
  }
  for (const auto& t : options_.thrusters)
    x << "    <general name=\"" << t.name << "\" site=\"" << t.name
      << "\" gear=\"0 0 1 0 0 0\" dyntype=\"filter\" dynprm=\"" << num(t.time_constant)
      << "\" ctrllimited=\"true\" ctrlrange=\"" << num(-t.max_thrust) << " " << num(t.max_thrust) << "\"/>\n";
  x << "  </actuator>\n</mujoco>\n";
  mjcf_ = x.str();

  // Compile from memory.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* kFile = "aimpath_sim.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), kFile, static_cast<int>(mjcf_.size())) != 0)
    throw ProcessingError("sim world: MuJoCo's virtual file system refused the model");
  const int index = mj_findFileVFS(vfs.get(), kFile);
  std::memcpy(vfs->filedata[index], mjcf_.data(), mjcf_.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(kFile, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!m) {
    std::string what = error;
    for (char& c : what)
      if (c == '\n') c = ' ';
    throw InputError("sim world: MuJoCo refuses the model: " + what);
  }
  model_.reset(m);
  data_.reset(mj_makeData(m));
  if (!data_) throw ProcessingError("sim world: MuJoCo cannot allocate its data");
  vehicle_body_ = mj_name2id(m, mjOBJ_BODY, "vehicle");
  tool_site_ = options_.with_arm ? mj_name2id(m, mjOBJ_SITE, "tool") : -1;
  for (const auto& b : bodies_) arm_body_ids_.push_back(mj_name2id(m, mjOBJ_BODY, b.name.c_str()));
  xfrc_scratch_.assign(static_cast<std::size_t>(6 * m->nbody), 0.0);
  for (std::size_t i = 0; i < bodies_.size(); ++i) data_->qpos[7 + i] = q_trim[static_cast<Eigen::Index>(i)];
  mj_forward(m, data_.get());
}

World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

double World::time() const { return data_->time; }

Iso3 World::X_WV() const {
  Iso3 X = Iso3::Identity();
  X.translation() = Vec3(data_->qpos[0], data_->qpos[1], data_->qpos[2]);
  X.linear() = Eigen::Quaterniond(data_->qpos[3], data_->qpos[4], data_->qpos[5], data_->qpos[6])
                   .normalized()
                   .toRotationMatrix();
  return X;
}

Vec6 World::nu_V() const {
  const Mat3 R = X_WV().linear();
  Vec6 nu;
  nu.head<3>() = R.transpose() * Vec3(data_->qvel[0], data_->qvel[1], data_->qvel[2]);
  nu.tail<3>() = Vec3(data_->qvel[3], data_->qvel[4], data_->qvel[5]);
  return nu;
}

Eigen::VectorXd World::q() const {
  Eigen::VectorXd q(static_cast<Eigen::Index>(dof()));
  for (Eigen::Index i = 0; i < q.size(); ++i) q[i] = data_->qpos[7 + i];
  return q;
}

Eigen::VectorXd World::qd() const {
  Eigen::VectorXd v(static_cast<Eigen::Index>(dof()));
  for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = data_->qvel[6 + i];
  return v;
}

Eigen::VectorXd World::thrust() const {
  const auto n = static_cast<Eigen::Index>(options_.thrusters.size());
  Eigen::VectorXd f(n);
  for (Eigen::Index i = 0; i < n; ++i) f[i] = data_->act[i];  // only the thrusters have activation
  return f;
}

Iso3 World::simulated_X_VT() {
  if (tool_site_ < 0) throw InputError("sim world: no arm");
  mj_kinematics(model_.get(), data_.get());
  Iso3 X_WT = Iso3::Identity();
  const double* p = data_->site_xpos + 3 * tool_site_;
  const double* R = data_->site_xmat + 9 * tool_site_;
  X_WT.translation() = Vec3(p[0], p[1], p[2]);
  X_WT.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R);
  return X_WV().inverse() * X_WT;
}

void World::set_state(const Iso3& X_WV, const Vec6& nu_V, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  require(static_cast<std::size_t>(q.size()) == dof() && static_cast<std::size_t>(qd.size()) == dof(),
          "set_state: q and qd must have " + std::to_string(dof()) + " values");
  require(X_WV.matrix().allFinite() && nu_V.allFinite() && q.allFinite() && qd.allFinite(),
          "set_state: values must be finite");
  const Eigen::Quaterniond quat(X_WV.linear());
  const Vec3 p = X_WV.translation();
  const Vec3 v = X_WV.linear() * nu_V.head<3>();
  for (int i = 0; i < 3; ++i) {
    data_->qpos[i] = p[i];
    data_->qvel[i] = v[i];
    data_->qvel[3 + i] = nu_V[3 + i];
  }
  data_->qpos[3] = quat.w();
  data_->qpos[4] = quat.x();
  data_->qpos[5] = quat.y();
  data_->qpos[6] = quat.z();
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    data_->qpos[7 + i] = q[i];
    data_->qvel[6 + i] = qd[i];
  }
  mj_forward(model_.get(), data_.get());
}

void World::set_current(const CurrentParams& params) { current_ = Current(params); }

Vec6 World::vehicle_effective_inertia() const {
  const auto& veh = options_.vehicle;
  const VehicleShape& s = veh.shape;
  Vec6 m;
  m << ballast_.total_mass, ballast_.total_mass, ballast_.total_mass,
      veh.mass / 12.0 * (s.width * s.width + s.height * s.height),
      veh.mass / 12.0 * (s.length * s.length + s.height * s.height),
      veh.mass / 12.0 * (s.length * s.length + s.width * s.width);
  return m + hydro_.added_mass;
}

void World::hydrodynamic_forces(const mjData_* d, const Vec3& water_W, const Vec3& water_acc_W, bool with_vehicle,
                                double* xfrc) const {
  const mjModel* m = model_.get();
  const double rho = options_.water_density;
  std::fill(xfrc, xfrc + 6 * m->nbody, 0.0);
  // A body-frame wrench about the point p_W (world) onto xfrc of body b (world, at its CoM).
  auto add = [&](int b, const Mat3& R_WB, const Vec6& wrench_B, const Vec3& p_W) {
    const Vec3 f = R_WB * wrench_B.head<3>();
    const Vec3 com(d->xipos[3 * b], d->xipos[3 * b + 1], d->xipos[3 * b + 2]);
    const Vec3 t = R_WB * wrench_B.tail<3>() + (p_W - com).cross(f);
    for (int k = 0; k < 3; ++k) {
      xfrc[6 * b + k] += f[k];
      xfrc[6 * b + 3 + k] += t[k];
    }
  };
  auto body_frame = [&](int b, Mat3& R, Vec3& p) {
    R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * b);
    p = Vec3(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
  };

  // The vehicle: buoyancy at V's origin; damping and added-mass terms in ν_r.
  Mat3 R;
  Vec3 p;
  const int vb = vehicle_body_;
  body_frame(vb, R, p);
  add(vb, R, (Vec6() << R.transpose() * Vec3(0, 0, rho * ballast_.vehicle_volume * kGravity), Vec3::Zero()).finished(),
      p);
  if (with_vehicle) {
    Vec6 nu_r;
    nu_r.head<3>() = R.transpose() * (Vec3(d->qvel[0], d->qvel[1], d->qvel[2]) - water_W);
    nu_r.tail<3>() = Vec3(d->qvel[3], d->qvel[4], d->qvel[5]);
    Vec6 w = damping_wrench(hydro_, nu_r) + added_mass_coriolis_wrench(hydro_, nu_r);
    // M_A ν̇_r with ν̇_r the rate of the body-frame components: the part M_A·(body components
    // of the world-frame acceleration) is in the mass matrix (World::step); what remains is
    // M_A [R_WBᵀ a_c + ω × v_r; 0].
    const Vec3 transport = R.transpose() * water_acc_W + nu_r.tail<3>().cross(nu_r.head<3>());
    w.head<3>() += hydro_.added_mass.head<3>().cwiseProduct(transport);
    add(vb, R, w, p);
  }
  // The arm's links: buoyancy at the cylinder's centre, cross-flow drag.
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    const int b = arm_body_ids_[i];
    body_frame(b, R, p);
    const LinkHydro& h = bodies_[i].hydro;
    const Vec3 buoyancy_W(0, 0, rho * h.volume() * kGravity);
    add(b, R, (Vec6() << R.transpose() * buoyancy_W, Vec3::Zero()).finished(), p + R * h.centre());
    if (h.length() > 0.0 && h.drag_coefficient > 0.0) {
      double v6[6];  // [ω; v] at the body origin, body frame
      mj_objectVelocity(m, d, mjOBJ_XBODY, b, v6, 1);  // XBODY: the body frame (BODY is the inertial frame)
      Vec6 nu_r;
      nu_r.head<3>() = Vec3(v6[3], v6[4], v6[5]) - R.transpose() * water_W;
      nu_r.tail<3>() = Vec3(v6[0], v6[1], v6[2]);
      add(b, R, link_drag_wrench(h, nu_r, rho), p);
    }
  }
}

void World::step(const Controls& c) {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  const auto n_thr = static_cast<Eigen::Index>(options_.thrusters.size());
  const auto n_arm = static_cast<Eigen::Index>(dof());
  if (c.arm_torque.size() != n_arm || c.thrust_command.size() != n_thr)
    throw InputError("sim world: controls need " + std::to_string(n_arm) + " arm torques and " +
                     std::to_string(n_thr) + " thrust commands, found " + std::to_string(c.arm_torque.size()) +
                     " and " + std::to_string(c.thrust_command.size()));
  if (!c.arm_torque.allFinite() || !c.thrust_command.allFinite())
    throw InputError("sim world: controls must be finite");

  mj_step1(m, d);
  hydrodynamic_forces(d, current_.velocity(d->time), current_.acceleration(d->time), true, xfrc_scratch_.data());
  std::copy(xfrc_scratch_.begin(), xfrc_scratch_.end(), d->xfrc_applied);
  for (Eigen::Index i = 0; i < n_arm; ++i) d->ctrl[i] = c.arm_torque[i];
  for (Eigen::Index i = 0; i < n_thr; ++i) {
    const bool failed = failed_[static_cast<std::size_t>(i)];
    d->ctrl[n_arm + i] = failed ? 0.0 : c.thrust_command[i];
    if (failed) d->act[i] = 0.0;  // a failed thruster stops at once
  }

  // The vehicle's added mass in the mass matrix: ½ νᵀ M_A ν with ν = T q̇, T = diag(R_WVᵀ, 1)
  // for the free joint's (world linear, body angular) velocity, adds Tᵀ M_A T to the
  // 6 × 6 block of qM: R diag(M_A,lin) Rᵀ and diag(M_A,ang). qM is MuJoCo's sparse lower
  // triangle: M(i, j), j <= i, at qM[dof_Madr[i] + (i − j)] along the free joint's chain.
  const Mat3 R = X_WV().linear();
  const Mat3 A = R * hydro_.added_mass.head<3>().asDiagonal() * R.transpose();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j <= i; ++j) d->qM[m->dof_Madr[i] + (i - j)] += A(i, j);
  for (int i = 3; i < 6; ++i) d->qM[m->dof_Madr[i]] += hydro_.added_mass[i];
  mj_factorM(m, d);
  mj_step2(m, d);

  for (int i = 0; i < m->nv; ++i)
    if (!std::isfinite(d->qvel[i]) || std::abs(d->qvel[i]) > 1e3)
      throw ProcessingError("sim world: the simulation is unstable at t = " + num(d->time) + " s (dof " +
                            std::to_string(i) + ")");
}

bool World::fail_thruster(std::size_t k) {
  if (k >= failed_.size())
    throw InputError("sim world: no thruster " + std::to_string(k) + " (there are " + std::to_string(failed_.size()) +
                     ", numbered from 0)");
  failed_[k] = true;
  std::vector<Thruster> healthy;
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < failed_.size(); ++i)
    if (!failed_[i]) {
      healthy.push_back(options_.thrusters[i]);
      index.push_back(i);
    }
  try {
    healthy_allocator_.emplace(std::move(healthy));
    healthy_index_ = std::move(index);
    return true;
  } catch (const InputError&) {  // the rest span fewer than 6 wrench directions
    healthy_allocator_.reset();
    healthy_index_.clear();
    return false;
  }
}

AllocationResult World::allocate(const Vec6& tau_V) const {
  if (!healthy_allocator_) {
    AllocationResult r = allocator_.allocate(tau_V);
    for (std::size_t i = 0; i < failed_.size(); ++i)
      if (failed_[i]) r.thrust[static_cast<Eigen::Index>(i)] = 0.0;
    r.achieved = allocator_.matrix() * r.thrust;
    return r;
  }
  const AllocationResult h = healthy_allocator_->allocate(tau_V);
  AllocationResult r;
  r.thrust = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(failed_.size()));
  for (std::size_t k = 0; k < healthy_index_.size(); ++k)
    r.thrust[static_cast<Eigen::Index>(healthy_index_[k])] = h.thrust[static_cast<Eigen::Index>(k)];
  r.achieved = h.achieved;
  r.saturated = h.saturated;
  return r;
}

void World::step() {
  Controls c;
  c.arm_torque = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof()));
  c.thrust_command = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(options_.thrusters.size()));
  step(c);
}

}  // namespace aimpath::sim
