#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "agsp_leg_controller/module_view.h"

namespace {

using agsp::leg_controller::LegGeometry;
using agsp::leg_controller::ModuleView;
using agsp::leg_controller::RobotState;
constexpr double kPi = 3.14159265358979323846;

// Legs as agsp_sim lays them out: leg 0 at 45 degrees, clockwise, gym's knee signs.
std::vector<LegGeometry> layout(int n) {
  std::vector<LegGeometry> legs(n);
  for (int i = 0; i < n; ++i) {
    double deg = 45.0 - i * 360.0 / n;  // in (-180, 180] as agsp_sim reports it
    if (deg <= -180.0) deg += 360.0;
    legs[i].angle_rad = deg * kPi / 180.0;
    legs[i].knee_sign = std::cos(legs[i].angle_rad) < -1e-9 ? -1.0 : 1.0;
  }
  return legs;
}

RobotState randomState(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  RobotState s;
  s.z = 0.5 + 0.1 * g(rng);
  double q[4], norm = 0;
  for (double& v : q) {
    v = g(rng);
    norm += v * v;
  }
  for (int k = 0; k < 4; ++k) s.quaternion[k] = q[k] / std::sqrt(norm);
  for (int k = 0; k < 3; ++k) {
    s.linear_velocity[k] = g(rng);
    s.angular_velocity[k] = g(rng);
  }
  for (auto* v : {&s.hip_angle, &s.knee_angle, &s.hip_velocity, &s.knee_velocity}) {
    v->resize(n);
    for (auto& x : *v) x = g(rng);
  }
  return s;
}

// q (x) q_z(angle)
std::array<double, 4> yawRight(const std::array<double, 4>& q, double angle) {
  const double c = std::cos(angle / 2), s = std::sin(angle / 2);
  return {q[0] * c - q[3] * s, q[1] * c + q[2] * s, q[2] * c - q[1] * s, q[0] * s + q[3] * c};
}

}  // namespace

TEST(ModuleView, Dimensions) {
  EXPECT_EQ(ModuleView(layout(4)).obsDim(), 30);
  EXPECT_EQ(ModuleView(layout(8)).obsDim(), 46);
  EXPECT_EQ(ModuleView(layout(4)).centralizedObsDim(), 27);
  EXPECT_EQ(ModuleView(layout(8)).centralizedObsDim(), 43);
  EXPECT_EQ(ModuleView(layout(8)).envActionDim(), 16);
  EXPECT_THROW(ModuleView(layout(4)).legObservation(RobotState(), 0, nullptr, nullptr),
               std::invalid_argument);  // state without joints
  EXPECT_THROW(ModuleView(std::vector<LegGeometry>(5)), std::invalid_argument);
  auto bad = layout(4);
  bad[2].knee_sign = 0.5;
  EXPECT_THROW(ModuleView{bad}, std::invalid_argument);
}

TEST(ModuleView, LegBlocksStartWithItselfAndGoClockwise) {
  for (int n : {4, 8}) {
    const ModuleView view(layout(n));
    RobotState s;
    for (int j = 0; j < n; ++j) {
      s.hip_angle.push_back(j);
      s.knee_angle.push_back(100 + j);
      s.hip_velocity.push_back(200 + j);
      s.knee_velocity.push_back(300 + j);
    }
    std::vector<float> obs(view.obsDim());
    const double dv[3] = {0.1, -0.2, 0.3};
    for (int i = 0; i < n; ++i) {
      view.legObservation(s, i, dv, obs.data());
      for (int k = 0; k < n; ++k) {
        const int j = (i + k) % n;
        const float sign = static_cast<float>(view.geometry()[j].knee_sign);
        const float* b = obs.data() + 11 + 4 * k;
        EXPECT_EQ(b[0], j) << "leg " << i << " block " << k;
        EXPECT_EQ(b[1], sign * (100 + j));
        EXPECT_EQ(b[2], 200 + j);
        EXPECT_EQ(b[3], sign * (300 + j));
      }
      EXPECT_FLOAT_EQ(obs[view.obsDim() - 3], 0.1f);
      EXPECT_FLOAT_EQ(obs[view.obsDim() - 1], 0.3f);
    }
    view.legObservation(s, 0, nullptr, obs.data());
    for (int k = 1; k <= 3; ++k) EXPECT_EQ(obs[view.obsDim() - k], 0.0f);
    EXPECT_THROW(view.legObservation(s, n, nullptr, obs.data()), std::out_of_range);
  }
}

// The property that makes modules interchangeable: yaw the torso by one leg spacing and move
// every leg's joint values to the next leg clockwise. The robot is then physically the same
// with its labels shifted, and leg i+1 must see exactly what leg i saw.
TEST(ModuleView, RotatingByOneLegHandsLegIsObservationToLegIPlus1) {
  std::mt19937_64 rng(11);
  for (int n : {4, 6, 8}) {
    const ModuleView view(layout(n));
    const double spacing = 2 * kPi / n;  // leg i+1 sits `spacing` clockwise of leg i
    for (int trial = 0; trial < 10; ++trial) {
      const RobotState s = randomState(n, rng);
      RobotState r = s;
      r.quaternion = yawRight(s.quaternion, spacing);
      const double c = std::cos(spacing), sn = std::sin(spacing);
      r.angular_velocity[0] = c * s.angular_velocity[0] + sn * s.angular_velocity[1];
      r.angular_velocity[1] = -sn * s.angular_velocity[0] + c * s.angular_velocity[1];
      for (int j = 0; j < n; ++j) {
        const int to = (j + 1) % n;
        const double flip = view.geometry()[j].knee_sign * view.geometry()[to].knee_sign;
        r.hip_angle[to] = s.hip_angle[j];
        r.knee_angle[to] = flip * s.knee_angle[j];
        r.hip_velocity[to] = s.hip_velocity[j];
        r.knee_velocity[to] = flip * s.knee_velocity[j];
      }
      std::vector<float> a(view.obsDim()), b(view.obsDim());
      for (int i = 0; i < n; ++i) {
        view.legObservation(s, i, nullptr, a.data());
        view.legObservation(r, (i + 1) % n, nullptr, b.data());
        // q and -q are the same rotation: where the next leg's mount angle wraps past 180
        // degrees it differs by 360 from theta_i - spacing, which flips the quaternion's sign.
        const double wrap = view.geometry()[(i + 1) % n].angle_rad - (view.geometry()[i].angle_rad - spacing);
        const float qsign = static_cast<float>(std::cos(wrap / 2));
        ASSERT_NEAR(std::fabs(qsign), 1.0f, 1e-9);
        const float dot = a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4];
        EXPECT_NEAR(dot, qsign, 1e-5) << "n " << n << " leg " << i;
        for (int k = 0; k < view.obsDim(); ++k) {
          const float expected = (k >= 1 && k <= 4) ? qsign * a[k] : a[k];
          EXPECT_NEAR(b[k], expected, 1e-5) << "n " << n << " leg " << i << " k " << k;
        }
      }
    }
  }
}

TEST(ModuleView, CentralizedObservationIsTorsoFrameWithAllLegs) {
  std::mt19937_64 rng(5);
  const ModuleView view(layout(8));
  const RobotState s = randomState(8, rng);
  std::vector<float> c(view.centralizedObsDim());
  view.centralizedObservation(s, c.data());
  for (int k = 0; k < 4; ++k) EXPECT_FLOAT_EQ(c[1 + k], static_cast<float>(s.quaternion[k]));
  for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(c[8 + k], static_cast<float>(s.angular_velocity[k]));
  std::vector<float> leg0(view.obsDim());
  view.legObservation(s, 0, nullptr, leg0.data());
  for (int k = 11; k < view.centralizedObsDim(); ++k) EXPECT_EQ(c[k], leg0[k]);  // legs 0..N-1
}

TEST(ModuleView, LegActionsMapToEnvActionsWithKneeSign) {
  const ModuleView view(layout(4));
  const float legs[8] = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f, 0.7f, 0.8f};
  double env[8];
  view.legActionsToEnv(legs, env);
  const double sign[4] = {1, 1, -1, -1};
  for (int i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(env[2 * i], legs[2 * i]);
    EXPECT_DOUBLE_EQ(env[2 * i + 1], sign[i] * legs[2 * i + 1]);
  }
  float back[8];
  view.envToLegActions(env, back);
  for (int k = 0; k < 8; ++k) EXPECT_FLOAT_EQ(back[k], legs[k]);
}

// The local view: the body block, the own leg, K neighbours clockwise then K counter-clockwise,
// the prediction; the same size on every body, each value the full view's of that leg.
TEST(ModuleView, TheLocalViewObservesTheOwnLegAndItsNeighboursOnAnyBody) {
  EXPECT_EQ(ModuleView(layout(4), 1).obsDim(), 11 + 12 + 3);
  EXPECT_EQ(ModuleView(layout(8), 1).obsDim(), 11 + 12 + 3);
  EXPECT_EQ(ModuleView(layout(8), 2).obsDim(), 11 + 20 + 3);
  EXPECT_EQ(ModuleView(layout(8), 2).observedOffsets(), (std::vector<int>{0, 1, 2, -1, -2}));
  EXPECT_EQ(ModuleView(layout(4)).observedOffsets(), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(ModuleView(layout(8), 2).centralizedObsDim(), 43);    // the centralized view is whole
  EXPECT_THROW(ModuleView(layout(4), 2), std::invalid_argument);  // 2K+1 > N
  EXPECT_THROW(ModuleView(layout(4), -1), std::invalid_argument);
  std::mt19937_64 rng(5);
  for (int n : {4, 8}) {
    const ModuleView full(layout(n)), local(layout(n), 1);
    const RobotState s = randomState(n, rng);
    const double dv[3] = {0.1, -0.2, 0.3};
    for (int leg = 0; leg < n; ++leg) {
      std::vector<float> f(full.obsDim()), l(local.obsDim());
      full.legObservation(s, leg, dv, f.data());
      local.legObservation(s, leg, dv, l.data());
      for (int k = 0; k < 11 + 8; ++k) EXPECT_EQ(l[k], f[k]) << n << " " << leg << " " << k;
      // Leg i-1 is the full view's last leg block (offset N-1).
      for (int k = 0; k < 4; ++k) EXPECT_EQ(l[19 + k], f[11 + 4 * (n - 1) + k]) << n << " " << leg;
      for (int k = 0; k < 3; ++k) EXPECT_EQ(l[23 + k], f[11 + 4 * n + k]);
    }
  }
}
