#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "agsp_sim/ant_env.h"
#include "agsp_sim/ant_model.h"

namespace {

using agsp::sim::AntModelSpec;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

AntModelSpec spec(int legs) {
  AntModelSpec s;
  s.legs = legs;
  return s;
}

// The env owns the loaded model; reuse its loader so the tests see exactly what it simulates.
struct Loaded {
  explicit Loaded(int legs) {
    agsp::sim::AntEnvConfig cfg;
    cfg.model.legs = legs;
    env = std::make_unique<agsp::sim::AntEnv>(cfg);
  }
  const mjModel* m() const { return env->model(); }
  std::unique_ptr<agsp::sim::AntEnv> env;
};

int jointId(const mjModel* m, const std::string& n) { return mj_name2id(m, mjOBJ_JOINT, n.c_str()); }

std::array<double, 3> unit(double x, double y, double z) {
  const double n = std::sqrt(x * x + y * y + z * z);
  return {x / n, y / n, z / n};
}

}  // namespace

TEST(AntModel, RejectsBadLegCounts) {
  for (int legs : {-2, 0, 2, 3, 5, 7}) {
    EXPECT_THROW(agsp::sim::generateMjcf(spec(legs)), std::invalid_argument) << legs;
  }
  AntModelSpec s;
  s.shin_length = -1;
  EXPECT_THROW(agsp::sim::validate(s), std::invalid_argument);
}

TEST(AntModel, CountsForAnyEvenLegCount) {
  for (int legs : {4, 6, 8, 12}) {
    Loaded l(legs);
    const mjModel* m = l.m();
    EXPECT_EQ(m->njnt, 1 + 2 * legs);
    EXPECT_EQ(m->nu, 2 * legs);
    EXPECT_EQ(m->nbody, 2 + 3 * legs);  // world, torso, leg/thigh/shin per leg
    EXPECT_EQ(m->ngeom, 2 + 3 * legs);  // floor, torso, 3 capsules per leg
    EXPECT_EQ(m->nq, 7 + 2 * legs);
    EXPECT_EQ(m->nv, 6 + 2 * legs);
    // Actuators in leg order hip_0, knee_0, hip_1, ...
    const auto names = agsp::sim::jointNames(spec(legs));
    for (int a = 0; a < m->nu; ++a) {
      EXPECT_EQ(m->actuator_trnid[2 * a], jointId(m, names[a])) << names[a];
      EXPECT_DOUBLE_EQ(m->actuator_gear[6 * a], 150.0);
      EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * a], -1.0);
      EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * a + 1], 1.0);
      EXPECT_TRUE(m->actuator_ctrllimited[a]);
    }
  }
}

// Our leg k against gym's ant.xml (our legs go clockwise from gym's leg 1):
// leg 0 = gym leg 1, leg 1 = gym leg 4, leg 2 = gym leg 3, leg 3 = gym leg 2.
TEST(AntModel, FourLegsReproduceGymAntV2) {
  Loaded l(4);
  const mjModel* m = l.m();
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.01);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  struct GymLeg {
    double hx, hy;        // hip position in the torso frame (body "aux_i" pos)
    double ax, ay;        // gym's ankle axis
    double lo, hi;        // gym's ankle range [deg]
  };
  const GymLeg gym[4] = {{0.2, 0.2, -1, 1, 30, 70},
                         {0.2, -0.2, 1, 1, 30, 70},
                         {-0.2, -0.2, -1, 1, -70, -30},
                         {-0.2, 0.2, 1, 1, -70, -30}};
  const int torso = mj_name2id(m, mjOBJ_BODY, "torso");
  EXPECT_DOUBLE_EQ(m->body_pos[3 * torso + 2], 0.75);
  const int torso_geom = mj_name2id(m, mjOBJ_GEOM, "torso_geom");
  EXPECT_EQ(m->geom_type[torso_geom], mjGEOM_SPHERE);
  EXPECT_DOUBLE_EQ(m->geom_size[3 * torso_geom], 0.25);
  // density 5 on a sphere of radius 0.25
  EXPECT_NEAR(m->body_mass[torso], 5.0 * 4.0 / 3.0 * M_PI * std::pow(0.25, 3), 1e-12);
  for (int i = 0; i < 4; ++i) {
    const std::string k = std::to_string(i);
    const int hip = jointId(m, "hip_" + k), knee = jointId(m, "knee_" + k);
    const int thigh = m->jnt_bodyid[hip];
    EXPECT_NEAR(m->body_pos[3 * thigh], gym[i].hx, 1e-12) << i;
    EXPECT_NEAR(m->body_pos[3 * thigh + 1], gym[i].hy, 1e-12) << i;
    EXPECT_NEAR(m->jnt_range[2 * hip], -30 * kDeg, 1e-12);
    EXPECT_NEAR(m->jnt_range[2 * hip + 1], 30 * kDeg, 1e-12);
    EXPECT_DOUBLE_EQ(m->jnt_axis[3 * hip + 2], 1.0);
    const auto axis = unit(gym[i].ax, gym[i].ay, 0);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(m->jnt_axis[3 * knee + c], axis[c], 1e-9) << i;
    EXPECT_NEAR(m->jnt_range[2 * knee], gym[i].lo * kDeg, 1e-12) << i;
    EXPECT_NEAR(m->jnt_range[2 * knee + 1], gym[i].hi * kDeg, 1e-12) << i;
    for (int j : {hip, knee}) {
      EXPECT_TRUE(m->jnt_limited[j]);
      EXPECT_DOUBLE_EQ(m->dof_armature[m->jnt_dofadr[j]], 1.0);
      EXPECT_DOUBLE_EQ(m->dof_damping[m->jnt_dofadr[j]], 1.0);
    }
    // Shin capsule: radius 0.08, from the knee to (0.4, 0.4) * sign.
    const int shin_geom = mj_name2id(m, mjOBJ_GEOM, ("shin_geom_" + k).c_str());
    EXPECT_EQ(m->geom_type[shin_geom], mjGEOM_CAPSULE);
    EXPECT_NEAR(m->geom_size[3 * shin_geom], 0.08, 1e-12);
    EXPECT_NEAR(2 * m->geom_size[3 * shin_geom + 1], 0.4 * std::sqrt(2.0), 1e-12);
    EXPECT_NEAR(m->geom_friction[3 * shin_geom], 1.0, 1e-12);
    EXPECT_NEAR(m->geom_friction[3 * shin_geom + 1], 0.5, 1e-12);
    EXPECT_NEAR(m->geom_friction[3 * shin_geom + 2], 0.5, 1e-12);
    EXPECT_EQ(m->geom_conaffinity[shin_geom], 0);
    EXPECT_EQ(m->geom_condim[shin_geom], 3);
  }
  const int root = jointId(m, "root");
  EXPECT_EQ(m->jnt_type[root], mjJNT_FREE);
  EXPECT_DOUBLE_EQ(m->dof_armature[m->jnt_dofadr[root]], 0.0);
}

TEST(AntModel, EightLegsAddCardinalLegsInTheGaps) {
  const auto legs = agsp::sim::legLayout(spec(8));
  const double expected[8] = {45, 0, -45, -90, -135, 180, 135, 90};  // clockwise from front-left
  ASSERT_EQ(legs.size(), 8u);
  for (int i = 0; i < 8; ++i) {
    EXPECT_NEAR(legs[i].angle_deg, expected[i], 1e-9) << i;
    EXPECT_EQ(legs[i].hip_joint, "hip_" + std::to_string(i));
    EXPECT_EQ(legs[i].knee_joint, "knee_" + std::to_string(i));
  }
  // gym's sign convention: forward legs +1, rearward -1, lateral +1.
  const double signs[8] = {1, 1, 1, 1, -1, -1, -1, 1};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(legs[i].knee_sign, signs[i]) << i;
}

// Every default body is mirror-symmetric about the walking axis: a leg at theta has a twin at
// -theta with the same knee sign (the forward reward must not favour a side).
TEST(AntModel, EveryLegCountIsMirrorSymmetricAboutTheWalkingAxis) {
  for (int n : {4, 6, 8, 10, 12}) {
    const auto legs = agsp::sim::legLayout(spec(n));
    for (const auto& leg : legs) {
      const auto twin = std::find_if(legs.begin(), legs.end(), [&leg](const agsp::sim::LegInfo& o) {
        const double d = std::fmod(std::fabs(o.angle_deg + leg.angle_deg), 360.0);
        return d < 1e-9 || std::fabs(d - 360.0) < 1e-9;
      });
      ASSERT_NE(twin, legs.end()) << n << " legs: no mirror of the leg at " << leg.angle_deg;
      EXPECT_EQ(twin->knee_sign, leg.knee_sign) << n << " legs, leg at " << leg.angle_deg;
    }
  }
  const auto hexapod = agsp::sim::legLayout(spec(6));
  const double expected[6] = {30, -30, -90, -150, 150, 90};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(hexapod[i].angle_deg, expected[i], 1e-9) << i;
  agsp::sim::AntModelSpec turned = spec(6);
  turned.first_leg_deg = 0.0;  // an explicit angle is kept
  EXPECT_NEAR(agsp::sim::legLayout(turned)[1].angle_deg, -60.0, 1e-9);
}

// The URDF that rviz draws and the MJCF that MuJoCo simulates describe the same tree.
TEST(AntModel, UrdfMatchesMjcf) {
  for (int legs : {4, 6, 8, 12}) {
    Loaded l(legs);
    const mjModel* m = l.m();
    const auto urdf = urdf::parseURDF(agsp::sim::generateUrdf(spec(legs)));
    ASSERT_TRUE(urdf) << "URDF for " << legs << " legs does not parse";
    EXPECT_EQ(urdf->getRoot()->name, "torso");
    int revolute = 0;
    for (const auto& [name, joint] : urdf->joints_) {
      if (joint->type != urdf::Joint::REVOLUTE) continue;
      ++revolute;
      const int j = jointId(m, name);
      ASSERT_GE(j, 0) << name << " missing in the MJCF";
      const int body = m->jnt_bodyid[j];
      // Same parent/child links as MuJoCo bodies, same offsets, axes and limits.
      EXPECT_EQ(joint->child_link_name, mj_id2name(m, mjOBJ_BODY, body)) << name;
      EXPECT_EQ(joint->parent_link_name, mj_id2name(m, mjOBJ_BODY, m->body_parentid[body])) << name;
      const auto& p = joint->parent_to_joint_origin_transform.position;
      EXPECT_NEAR(p.x, m->body_pos[3 * body], 1e-9) << name;
      EXPECT_NEAR(p.y, m->body_pos[3 * body + 1], 1e-9) << name;
      EXPECT_NEAR(p.z, m->body_pos[3 * body + 2], 1e-9) << name;
      const auto a = unit(joint->axis.x, joint->axis.y, joint->axis.z);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], m->jnt_axis[3 * j + c], 1e-9) << name;
      ASSERT_TRUE(joint->limits);
      EXPECT_NEAR(joint->limits->lower, m->jnt_range[2 * j], 1e-9) << name;
      EXPECT_NEAR(joint->limits->upper, m->jnt_range[2 * j + 1], 1e-9) << name;
      EXPECT_DOUBLE_EQ(joint->limits->effort, 150.0);
    }
    EXPECT_EQ(revolute, 2 * legs);
    // Link lengths: the URDF cylinders are as long as the MuJoCo capsules.
    for (int i = 0; i < legs; ++i) {
      for (const char* part : {"leg_", "thigh_", "shin_"}) {
        const std::string link = part + std::to_string(i);
        const auto ul = urdf->getLink(link);
        ASSERT_TRUE(ul) << link;
        const auto* cyl = dynamic_cast<const urdf::Cylinder*>(ul->visual->geometry.get());
        ASSERT_NE(cyl, nullptr) << link;
        const std::string geom = std::string(part == std::string("leg_") ? "aux_geom_" :
                                             part == std::string("thigh_") ? "thigh_geom_" : "shin_geom_") +
                                 std::to_string(i);
        const int g = mj_name2id(m, mjOBJ_GEOM, geom.c_str());
        ASSERT_GE(g, 0) << geom;
        EXPECT_NEAR(cyl->length, 2 * m->geom_size[3 * g + 1], 1e-9) << link;
        EXPECT_NEAR(cyl->radius, m->geom_size[3 * g], 1e-12) << link;
      }
    }
  }
}

// config/geometry_N.yaml (the leg controllers' ~leg_angles_deg and ~knee_sign for the suite's
// bodies) is the generator's layout: a change to one without the other fails here.
TEST(AntModel, TheShippedGeometryFilesAreTheGeneratorsLayout) {
  const auto list = [](const std::string& text, const std::string& key) {
    const auto at = text.find("\n" + key + ": [");
    EXPECT_NE(at, std::string::npos) << key;
    std::string items = text.substr(at + key.size() + 4);
    items = items.substr(0, items.find(']'));
    std::vector<double> out;
    std::stringstream s(items);
    std::string item;
    while (std::getline(s, item, ',')) out.push_back(std::stod(item));
    return out;
  };
  for (int legs : {4, 6, 8}) {
    std::ifstream in(std::string(AGSP_SIM_CONFIG_DIR) + "/geometry_" + std::to_string(legs) +
                     ".yaml");
    ASSERT_TRUE(in.good()) << legs;
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    agsp::sim::AntModelSpec spec;
    spec.legs = legs;
    const auto layout = agsp::sim::legLayout(spec);
    const auto angles = list(text, "leg_angles_deg"), signs = list(text, "knee_sign");
    ASSERT_EQ(angles.size(), layout.size()) << legs;
    ASSERT_EQ(signs.size(), layout.size()) << legs;
    for (std::size_t i = 0; i < layout.size(); ++i) {
      EXPECT_NEAR(angles[i], layout[i].angle_deg, 1e-9) << legs << " leg " << i;
      EXPECT_EQ(signs[i], layout[i].knee_sign) << legs << " leg " << i;
    }
  }
}
