#include "agsp_sim/ant_model.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace agsp::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// 12 significant digits: gym's 0.2 stays "0.2" instead of 0.19999999999999998.
std::string num(double v) {
  if (std::fabs(v) < 1e-12) v = 0.0;
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.12g", v);
  return buf;
}

std::string vec3(double x, double y, double z) { return num(x) + " " + num(y) + " " + num(z); }

void requirePositive(double v, const char* name) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(std::string("AntModelSpec.") + name + " must be a positive number, got " +
                                num(v));
  }
}

struct LegGeometry {
  double c, s;        // mount direction
  double kx, ky;      // knee axis (already signed)
  double knee_lo, knee_hi;  // knee range in MuJoCo sign [deg]
};

LegGeometry legGeometry(const AntModelSpec& spec, const LegInfo& leg) {
  LegGeometry g;
  const double th = leg.angle_deg * kPi / 180.0;
  g.c = std::cos(th);
  g.s = std::sin(th);
  g.kx = -g.s * leg.knee_sign;
  g.ky = g.c * leg.knee_sign;
  if (leg.knee_sign > 0) {
    g.knee_lo = spec.knee_min_deg;
    g.knee_hi = spec.knee_max_deg;
  } else {
    g.knee_lo = -spec.knee_max_deg;
    g.knee_hi = -spec.knee_min_deg;
  }
  return g;
}

}  // namespace

void validate(const AntModelSpec& spec) {
  if (spec.legs < 4 || spec.legs % 2 != 0) {
    throw std::invalid_argument("AntModelSpec.legs must be an even number >= 4, got " +
                                std::to_string(spec.legs));
  }
  requirePositive(spec.torso_radius, "torso_radius");
  requirePositive(spec.torso_height, "torso_height");
  requirePositive(spec.limb_radius, "limb_radius");
  requirePositive(spec.aux_length, "aux_length");
  requirePositive(spec.thigh_length, "thigh_length");
  requirePositive(spec.shin_length, "shin_length");
  requirePositive(spec.hip_range_deg, "hip_range_deg");
  requirePositive(spec.density, "density");
  requirePositive(spec.gear, "gear");
  requirePositive(spec.timestep, "timestep");
  requirePositive(spec.joint_velocity_limit, "joint_velocity_limit");
  if (!(spec.knee_min_deg < spec.knee_max_deg)) {
    throw std::invalid_argument("AntModelSpec.knee_min_deg must be < knee_max_deg");
  }
  if (spec.first_leg_deg && !std::isfinite(*spec.first_leg_deg)) {
    throw std::invalid_argument("AntModelSpec.first_leg_deg must be finite");
  }
}

std::vector<LegInfo> legLayout(const AntModelSpec& spec) {
  validate(spec);
  std::vector<LegInfo> legs(spec.legs);
  const double first = spec.first_leg_deg.value_or(spec.legs % 4 == 0 ? 45.0 : 180.0 / spec.legs);
  for (int i = 0; i < spec.legs; ++i) {
    double a = first - i * 360.0 / spec.legs;
    a = std::fmod(a, 360.0);
    if (a <= -180.0) a += 360.0;
    if (a > 180.0) a -= 360.0;
    const double c = std::cos(a * kPi / 180.0);
    legs[i].index = i;
    legs[i].angle_deg = a;
    legs[i].knee_sign = (c < -1e-9) ? -1.0 : 1.0;
    legs[i].hip_joint = "hip_" + std::to_string(i);
    legs[i].knee_joint = "knee_" + std::to_string(i);
  }
  return legs;
}

std::vector<std::string> jointNames(const AntModelSpec& spec) {
  std::vector<std::string> names;
  for (const auto& leg : legLayout(spec)) {
    names.push_back(leg.hip_joint);
    names.push_back(leg.knee_joint);
  }
  return names;
}

std::string generateMjcf(const AntModelSpec& spec) {
  const auto legs = legLayout(spec);
  const std::string r = num(spec.limb_radius);
  std::ostringstream x;
  x << "<mujoco model=\"ant" << spec.legs << "\">\n"
    << "  <compiler angle=\"degree\" inertiafromgeom=\"true\"/>\n"
    << "  <option integrator=\"RK4\" timestep=\"" << num(spec.timestep) << "\"/>\n"
    << "  <default>\n"
    << "    <joint armature=\"" << num(spec.armature) << "\" damping=\"" << num(spec.damping)
    << "\" limited=\"true\"/>\n"
    << "    <geom conaffinity=\"0\" condim=\"3\" density=\"" << num(spec.density) << "\" friction=\""
    << vec3(spec.friction[0], spec.friction[1], spec.friction[2]) << "\" margin=\""
    << num(spec.geom_margin) << "\" rgba=\"0.8 0.6 0.4 1\"/>\n"
    << "  </default>\n"
    << "  <worldbody>\n"
    << "    <light cutoff=\"100\" diffuse=\"1 1 1\" dir=\"0 0 -1.3\" directional=\"true\" "
       "exponent=\"1\" pos=\"0 0 1.3\" specular=\".1 .1 .1\"/>\n"
    << "    <geom name=\"floor\" type=\"plane\" conaffinity=\"1\" condim=\"3\" pos=\"0 0 0\" "
       "size=\"40 40 40\" rgba=\"0.8 0.9 0.8 1\"/>\n"
    << "    <body name=\"torso\" pos=\"0 0 " << num(spec.torso_height) << "\">\n"
    << "      <geom name=\"torso_geom\" type=\"sphere\" pos=\"0 0 0\" size=\""
    << num(spec.torso_radius) << "\"/>\n"
    << "      <joint name=\"root\" type=\"free\" pos=\"0 0 0\" armature=\"0\" damping=\"0\" "
       "limited=\"false\" margin=\"0.01\"/>\n";
  for (const auto& leg : legs) {
    const auto g = legGeometry(spec, leg);
    const std::string i = std::to_string(leg.index);
    const double ax = spec.aux_length * g.c, ay = spec.aux_length * g.s;
    const double tx = spec.thigh_length * g.c, ty = spec.thigh_length * g.s;
    const double sx = spec.shin_length * g.c, sy = spec.shin_length * g.s;
    x << "      <body name=\"leg_" << i << "\" pos=\"0 0 0\">\n"
      << "        <geom name=\"aux_geom_" << i << "\" type=\"capsule\" size=\"" << r
      << "\" fromto=\"0 0 0 " << vec3(ax, ay, 0) << "\"/>\n"
      << "        <body name=\"thigh_" << i << "\" pos=\"" << vec3(ax, ay, 0) << "\">\n"
      << "          <joint name=\"" << leg.hip_joint
      << "\" type=\"hinge\" pos=\"0 0 0\" axis=\"0 0 1\" range=\"" << num(-spec.hip_range_deg)
      << " " << num(spec.hip_range_deg) << "\"/>\n"
      << "          <geom name=\"thigh_geom_" << i << "\" type=\"capsule\" size=\"" << r
      << "\" fromto=\"0 0 0 " << vec3(tx, ty, 0) << "\"/>\n"
      << "          <body name=\"shin_" << i << "\" pos=\"" << vec3(tx, ty, 0) << "\">\n"
      << "            <joint name=\"" << leg.knee_joint
      << "\" type=\"hinge\" pos=\"0 0 0\" axis=\"" << vec3(g.kx, g.ky, 0) << "\" range=\""
      << num(g.knee_lo) << " " << num(g.knee_hi) << "\"/>\n"
      << "            <geom name=\"shin_geom_" << i << "\" type=\"capsule\" size=\"" << r
      << "\" fromto=\"0 0 0 " << vec3(sx, sy, 0) << "\"/>\n"
      << "          </body>\n"
      << "        </body>\n"
      << "      </body>\n";
  }
  x << "    </body>\n  </worldbody>\n  <actuator>\n";
  for (const auto& leg : legs) {
    for (const auto* j : {&leg.hip_joint, &leg.knee_joint}) {
      x << "    <motor name=\"" << *j << "_motor\" joint=\"" << *j
        << "\" ctrllimited=\"true\" ctrlrange=\"-1 1\" gear=\"" << num(spec.gear) << "\"/>\n";
    }
  }
  x << "  </actuator>\n";
  if (spec.lockable_joints) {
    // joint1 = qpos0 + polycoef[0] when active; AntEnv sets the angle and activates it.
    x << "  <equality>\n";
    for (const auto& leg : legs)
      for (const auto* j : {&leg.hip_joint, &leg.knee_joint})
        x << "    <joint name=\"" << *j << "_lock\" joint1=\"" << *j << "\" active=\"false\"/>\n";
    x << "  </equality>\n";
  }
  x << "</mujoco>\n";
  return x.str();
}

std::string generateUrdf(const AntModelSpec& spec) {
  const auto legs = legLayout(spec);
  const double d2r = kPi / 180.0;
  const std::string r = num(spec.limb_radius);
  std::ostringstream x;
  // URDF has no capsule: each link is drawn as a cylinder plus an end sphere.
  auto limb = [&](double len, double c, double s) {
    const double yaw = std::atan2(s, c);
    std::ostringstream v;
    v << "    <visual><origin xyz=\"" << vec3(0.5 * len * c, 0.5 * len * s, 0) << "\" rpy=\"0 "
      << num(kPi / 2) << " " << num(yaw) << "\"/><geometry><cylinder radius=\"" << r
      << "\" length=\"" << num(len) << "\"/></geometry><material name=\"leg\"/></visual>\n"
      << "    <visual><origin xyz=\"" << vec3(len * c, len * s, 0)
      << "\"/><geometry><sphere radius=\"" << r << "\"/></geometry><material name=\"leg\"/></visual>\n"
      << "    <collision><origin xyz=\"" << vec3(0.5 * len * c, 0.5 * len * s, 0) << "\" rpy=\"0 "
      << num(kPi / 2) << " " << num(yaw) << "\"/><geometry><cylinder radius=\"" << r
      << "\" length=\"" << num(len) << "\"/></geometry></collision>\n";
    return v.str();
  };
  auto inertial = [&](double mass) {
    std::ostringstream v;
    v << "    <inertial><mass value=\"" << num(mass)
      << "\"/><inertia ixx=\"1e-3\" ixy=\"0\" ixz=\"0\" iyy=\"1e-3\" iyz=\"0\" izz=\"1e-3\"/></inertial>\n";
    return v.str();
  };
  const double cap_vol = kPi * spec.limb_radius * spec.limb_radius;
  x << "<?xml version=\"1.0\"?>\n<robot name=\"ant" << spec.legs << "\">\n"
    << "  <material name=\"torso\"><color rgba=\"0.8 0.6 0.4 1\"/></material>\n"
    << "  <material name=\"leg\"><color rgba=\"0.7 0.5 0.3 1\"/></material>\n"
    << "  <link name=\"torso\">\n"
    << "    <visual><geometry><sphere radius=\"" << num(spec.torso_radius)
    << "\"/></geometry><material name=\"torso\"/></visual>\n"
    << "    <collision><geometry><sphere radius=\"" << num(spec.torso_radius)
    << "\"/></geometry></collision>\n"
    << inertial(spec.density * 4.0 / 3.0 * kPi * std::pow(spec.torso_radius, 3)) << "  </link>\n";
  for (const auto& leg : legs) {
    const auto g = legGeometry(spec, leg);
    const std::string i = std::to_string(leg.index);
    x << "  <link name=\"leg_" << i << "\">\n"
      << limb(spec.aux_length, g.c, g.s) << inertial(spec.density * cap_vol * spec.aux_length)
      << "  </link>\n"
      << "  <joint name=\"leg_" << i << "_mount\" type=\"fixed\"><parent link=\"torso\"/><child link=\"leg_"
      << i << "\"/><origin xyz=\"0 0 0\"/></joint>\n"
      << "  <link name=\"thigh_" << i << "\">\n"
      << limb(spec.thigh_length, g.c, g.s) << inertial(spec.density * cap_vol * spec.thigh_length)
      << "  </link>\n"
      << "  <joint name=\"" << leg.hip_joint << "\" type=\"revolute\"><parent link=\"leg_" << i
      << "\"/><child link=\"thigh_" << i << "\"/><origin xyz=\""
      << vec3(spec.aux_length * g.c, spec.aux_length * g.s, 0) << "\"/><axis xyz=\"0 0 1\"/>"
      << "<limit lower=\"" << num(-spec.hip_range_deg * d2r) << "\" upper=\""
      << num(spec.hip_range_deg * d2r) << "\" effort=\"" << num(spec.gear) << "\" velocity=\""
      << num(spec.joint_velocity_limit) << "\"/></joint>\n"
      << "  <link name=\"shin_" << i << "\">\n"
      << limb(spec.shin_length, g.c, g.s) << inertial(spec.density * cap_vol * spec.shin_length)
      << "  </link>\n"
      << "  <joint name=\"" << leg.knee_joint << "\" type=\"revolute\"><parent link=\"thigh_" << i
      << "\"/><child link=\"shin_" << i << "\"/><origin xyz=\""
      << vec3(spec.thigh_length * g.c, spec.thigh_length * g.s, 0) << "\"/><axis xyz=\""
      << vec3(g.kx, g.ky, 0) << "\"/><limit lower=\"" << num(g.knee_lo * d2r) << "\" upper=\""
      << num(g.knee_hi * d2r) << "\" effort=\"" << num(spec.gear) << "\" velocity=\""
      << num(spec.joint_velocity_limit) << "\"/></joint>\n";
  }
  x << "</robot>\n";
  return x.str();
}

}  // namespace agsp::sim
