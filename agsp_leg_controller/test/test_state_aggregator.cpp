// The state aggregator's rules without ROS, and the plausibility and stamp checks.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "agsp_leg_controller/plausibility.h"
#include "agsp_leg_controller/state_aggregator.h"

using agsp::leg_controller::AggregatedState;
using agsp::leg_controller::checkPlausible;
using agsp::leg_controller::checkStamp;
using agsp::leg_controller::JointInput;
using agsp::leg_controller::OdometryInput;
using agsp::leg_controller::PlausibilityLimits;
using agsp::leg_controller::RobotState;
using agsp::leg_controller::StampLimits;
using agsp::leg_controller::StampVerdict;
using agsp::leg_controller::StateAggregator;
using Result = StateAggregator::Result;
using Rejection = StateAggregator::Rejection;

namespace {

constexpr int kLegs = 4;
constexpr double kT0 = 1.7e9;  // a wall-clock time

// A JointState with its own storage; knees first and in reverse, as a driver may order them.
struct Joints {
  std::vector<std::string> name;
  std::vector<double> position, velocity;
  double stamp = kT0;
  Joints() {
    for (int i = kLegs - 1; i >= 0; --i) {
      name.push_back("knee_" + std::to_string(i));
      position.push_back(0.5 + 0.01 * i);
      velocity.push_back(1.0 + i);
    }
    for (int i = 0; i < kLegs; ++i) {
      name.push_back("hip_" + std::to_string(i));
      position.push_back(0.1 * i);
      velocity.push_back(-0.5 * i);
    }
  }
  double& at(std::vector<double>& v, const std::string& n) {
    for (std::size_t k = 0; k < name.size(); ++k) {
      if (name[k] == n) return v[k];
    }
    throw std::out_of_range(n);
  }
  JointInput view() const {
    JointInput j;
    j.stamp = stamp;
    j.name = {name.data(), name.size()};
    j.position = {position.data(), position.size()};
    j.velocity = {velocity.data(), velocity.size()};
    return j;
  }
};

OdometryInput level(double stamp = kT0) {
  OdometryInput o;
  o.stamp = stamp;
  o.position = {1.0, 2.0, 0.55};
  o.linear_velocity = {0.3, 0.0, 0.0};
  o.angular_velocity = {0.0, 0.0, 0.2};
  return o;
}

StateAggregator::Config config(double period = 0.0) {
  auto c = StateAggregator::Config::defaults(kLegs);
  c.knee_sign_flip = {1, -1, 1, -1};
  c.control_period = period;
  return c;
}

RobotState plausible() {
  RobotState s;
  s.z = 0.55;
  s.hip_angle = s.knee_angle = s.hip_velocity = s.knee_velocity = std::vector<double>(kLegs, 0.1);
  return s;
}

}  // namespace

TEST(StateAggregator, AssemblesTheStateByJointNameInTheModelsKneeSign) {
  StateAggregator a(config());
  a.setOdometry(level(), kT0);
  Joints j;
  AggregatedState out;
  ASSERT_EQ(a.update(j.view(), kT0, &out), Result::kPublish) << a.error();
  const RobotState& r = out.robot;
  ASSERT_EQ(r.hip_angle.size(), 4u);
  for (int i = 0; i < kLegs; ++i) {
    const double flip = i % 2 ? -1.0 : 1.0;
    EXPECT_DOUBLE_EQ(r.hip_angle[i], 0.1 * i);
    EXPECT_DOUBLE_EQ(r.hip_velocity[i], -0.5 * i);
    EXPECT_DOUBLE_EQ(r.knee_angle[i], flip * (0.5 + 0.01 * i));
    EXPECT_DOUBLE_EQ(r.knee_velocity[i], flip * (1.0 + i));
  }
  EXPECT_DOUBLE_EQ(r.z, 0.55);
  EXPECT_EQ(out.position, (std::array<double, 3>{1.0, 2.0, 0.55}));
  EXPECT_EQ(out.stamp, kT0);
  EXPECT_EQ(out.step, 0u);
  EXPECT_EQ(out.last_action, std::vector<double>(2 * kLegs, 0.0));
  ASSERT_EQ(a.update(j.view(), kT0, &out), Result::kPublish);
  EXPECT_EQ(out.step, 1u);
}

TEST(StateAggregator, RotatesTheBodyFrameVelocityIntoTheWorldAndNormalizesTheQuaternion) {
  StateAggregator a(config());
  OdometryInput o = level();
  // Yawed by +90 degrees, 0.5 % off the unit sphere (an estimator's drift).
  const double h = std::sqrt(0.5) * 1.005;
  o.orientation = {h, 0.0, 0.0, h};
  o.linear_velocity = {1.0, 0.0, 0.5};
  o.angular_velocity = {0.1, 0.2, 0.3};
  a.setOdometry(o, kT0);
  AggregatedState out;
  ASSERT_EQ(a.update(Joints().view(), kT0, &out), Result::kPublish) << a.error();
  const auto& q = out.robot.quaternion;
  EXPECT_NEAR(q[0] * q[0] + q[3] * q[3], 1.0, 1e-12);
  EXPECT_NEAR(q[0], std::sqrt(0.5), 1e-12);
  // Forward in the body is +y in the world; up stays up.
  EXPECT_NEAR(out.robot.linear_velocity[0], 0.0, 1e-12);
  EXPECT_NEAR(out.robot.linear_velocity[1], 1.0, 1e-12);
  EXPECT_NEAR(out.robot.linear_velocity[2], 0.5, 1e-12);
  // The angular velocity stays in the torso frame (the module view expects it there).
  EXPECT_EQ(out.robot.angular_velocity, (std::array<double, 3>{0.1, 0.2, 0.3}));
  // A pitch of +90 degrees about y turns body +x into world -z.
  const auto v = agsp::leg_controller::rotate({std::sqrt(0.5), 0, std::sqrt(0.5), 0}, {1, 0, 0});
  EXPECT_NEAR(v[0], 0.0, 1e-12);
  EXPECT_NEAR(v[2], -1.0, 1e-12);
}

TEST(StateAggregator, RejectsAMissingJointOrANonFiniteValueNamingTheJoint) {
  StateAggregator a(config());
  a.setOdometry(level(), kT0);
  AggregatedState out;
  Joints missing;
  missing.name[2] = "knee_1_typo";
  EXPECT_EQ(a.update(missing.view(), kT0, &out), Result::kRejected);
  EXPECT_NE(a.error().find("lacks joint 'knee_1'"), std::string::npos) << a.error();
  EXPECT_EQ(a.rejection(), Rejection::kMissingJoint);
  Joints nan;
  nan.at(nan.velocity, "hip_2") = std::nan("");
  EXPECT_EQ(a.update(nan.view(), kT0, &out), Result::kRejected);
  EXPECT_NE(a.error().find("joint 'hip_2' is not finite"), std::string::npos) << a.error();
  EXPECT_EQ(a.rejection(), Rejection::kNonFinite);
  Joints inf;
  inf.at(inf.position, "knee_3") = INFINITY;
  EXPECT_EQ(a.update(inf.view(), kT0, &out), Result::kRejected);
  EXPECT_NE(a.error().find("'knee_3'"), std::string::npos) << a.error();
  Joints short_positions;
  short_positions.position.pop_back();
  EXPECT_EQ(a.update(short_positions.view(), kT0, &out), Result::kRejected);
  EXPECT_NE(a.error().find("8 names, 7 positions"), std::string::npos) << a.error();
  // Nothing above was published: the next good one is step 0.
  ASSERT_EQ(a.update(Joints().view(), kT0, &out), Result::kPublish) << a.error();
  EXPECT_EQ(out.step, 0u);
}

TEST(StateAggregator, NeedsVelocitiesUnlessAllowed) {
  Joints j;
  j.velocity.clear();
  AggregatedState out;
  StateAggregator strict(config());
  strict.setOdometry(level(), kT0);
  EXPECT_EQ(strict.update(j.view(), kT0, &out), Result::kRejected);
  EXPECT_NE(strict.error().find("no velocities"), std::string::npos);
  EXPECT_EQ(strict.rejection(), Rejection::kNoVelocity);
  auto c = config();
  c.allow_missing_velocity = true;
  StateAggregator lax(c);
  lax.setOdometry(level(), kT0);
  ASSERT_EQ(lax.update(j.view(), kT0, &out), Result::kPublish) << lax.error();
  EXPECT_EQ(out.robot.knee_velocity, std::vector<double>(kLegs, 0.0));
}

TEST(StateAggregator, RejectsMissingStaleOrUnorientedOdometry) {
  StateAggregator a(config());
  AggregatedState out;
  Joints j;
  EXPECT_EQ(a.update(j.view(), kT0, &out), Result::kNoOdometry);
  // Stamped: the Odometry must be within odom_timeout (0.2 s) of the JointState.
  a.setOdometry(level(kT0 - 0.3), kT0);
  EXPECT_EQ(a.update(j.view(), kT0, &out), Result::kRejected);
  EXPECT_NE(a.error().find("away from the JointState"), std::string::npos) << a.error();
  a.setOdometry(level(kT0 - 0.1), kT0);
  EXPECT_EQ(a.update(j.view(), kT0, &out), Result::kPublish) << a.error();
  // Unstamped: by its arrival, against the JointState's arrival.
  Joints unstamped;
  unstamped.stamp = 0.0;
  a.setOdometry(level(0.0), kT0);
  EXPECT_EQ(a.update(unstamped.view(), kT0 + 0.5, &out), Result::kRejected);
  EXPECT_NE(a.error().find("no Odometry for 0.500 s"), std::string::npos) << a.error();
  EXPECT_EQ(a.update(unstamped.view(), kT0 + 0.1, &out), Result::kPublish) << a.error();
  EXPECT_EQ(out.stamp, kT0 + 0.1) << "an unstamped JointState's state carries its arrival time";
  for (const auto& q : {std::array<double, 4>{0, 0, 0, 0}, std::array<double, 4>{10, 0, 0, 0},
                        std::array<double, 4>{std::nan(""), 0, 0, 0}}) {
    OdometryInput o = level();
    o.orientation = q;
    a.setOdometry(o, kT0);
    EXPECT_EQ(a.update(j.view(), kT0, &out), Result::kRejected);
    EXPECT_NE(a.error().find("not a unit quaternion"), std::string::npos) << a.error();
  }
  OdometryInput o = level();
  o.linear_velocity[1] = std::nan("");
  a.setOdometry(o, kT0);
  EXPECT_EQ(a.update(j.view(), kT0, &out), Result::kRejected);
  EXPECT_NE(a.error().find("not finite"), std::string::npos) << a.error();
}

TEST(StateAggregator, RejectsFiniteButImplausibleStatesNamingFieldAndValue) {
  StateAggregator a(config());
  AggregatedState out;
  OdometryInput o = level();
  o.linear_velocity = {1e30, 0, 0};
  a.setOdometry(o, kT0);
  EXPECT_EQ(a.update(Joints().view(), kT0, &out), Result::kRejected);
  EXPECT_NE(a.error().find("linear_velocity norm 1e+30"), std::string::npos) << a.error();
  a.setOdometry(level(), kT0);
  Joints fast;
  fast.at(fast.velocity, "knee_1") = 400.0;  // the robot's sign; -400 in the model's
  EXPECT_EQ(a.update(fast.view(), kT0, &out), Result::kRejected);
  EXPECT_NE(a.error().find("knee_velocity[1] -400"), std::string::npos) << a.error();
  EXPECT_NE(a.error().find("joint 'knee_1'"), std::string::npos) << a.error();
  // Limits are configuration.
  auto c = config();
  c.limits.max_joint_velocity = 500.0;
  StateAggregator wide(c);
  wide.setOdometry(level(), kT0);
  EXPECT_EQ(wide.update(fast.view(), kT0, &out), Result::kPublish) << wide.error();
}

TEST(StateAggregator, KeepsTheControlPeriodByStamp) {
  StateAggregator a(config(0.05));
  a.setOdometry(level(), kT0);
  AggregatedState out;
  Joints j;
  std::vector<int> published;
  for (int k = 0; k < 20; ++k) {  // 100 Hz: every fifth
    j.stamp = kT0 + 0.01 * k;
    if (a.update(j.view(), kT0, &out) == Result::kPublish) published.push_back(k);
  }
  EXPECT_EQ(published, (std::vector<int>{0, 5, 10, 15}));
  // A tenth of a period early is on time; due times do not drift with jitter.
  a.setOdometry(level(kT0 + 0.2), kT0);
  j.stamp = kT0 + 0.196;
  EXPECT_EQ(a.update(j.view(), kT0, &out), Result::kPublish);
  j.stamp = kT0 + 0.244;
  EXPECT_EQ(a.update(j.view(), kT0, &out), Result::kNotDue);
  j.stamp = kT0 + 0.246;
  EXPECT_EQ(a.update(j.view(), kT0, &out), Result::kPublish);
  // A clock that jumps back (a looped bag) starts a new schedule at once.
  j.stamp = kT0 - 5.0;
  a.setOdometry(level(kT0 - 5.0), kT0);
  EXPECT_EQ(a.update(j.view(), kT0, &out), Result::kPublish);
  j.stamp = kT0 - 4.99;
  EXPECT_EQ(a.update(j.view(), kT0, &out), Result::kNotDue);
  // A rejected state does not move the schedule on.
  Joints nan;
  nan.stamp = kT0 - 4.95;
  nan.position[0] = std::nan("");
  EXPECT_EQ(a.update(nan.view(), kT0, &out), Result::kRejected);
  j.stamp = kT0 - 4.95;
  EXPECT_EQ(a.update(j.view(), kT0, &out), Result::kPublish);
}

TEST(StateAggregator, RelaysCommandsInTheRobotsKneeSignAndRemembersThem) {
  StateAggregator a(config());
  double hip = 0, knee = 0;
  ASSERT_TRUE(a.recordCommand(1, 0.25, 2.0, &hip, &knee));
  EXPECT_EQ(hip, 0.25);
  EXPECT_EQ(knee, -1.0);  // clamped, then leg 1's flip
  EXPECT_FALSE(a.recordCommand(4, 0.1, 0.1, &hip, &knee));
  EXPECT_FALSE(a.recordCommand(0, std::nan(""), 0.1, &hip, &knee));
  a.setOdometry(level(), kT0);
  AggregatedState out;
  ASSERT_EQ(a.update(Joints().view(), kT0, &out), Result::kPublish);
  EXPECT_EQ(out.last_action, (std::vector<double>{0, 0, 0.25, 2.0, 0, 0, 0, 0}));
}

TEST(StateAggregator, RefusesABadConfigurationNamingTheField) {
  const auto refused = [](StateAggregator::Config c, const std::string& field) {
    try {
      StateAggregator a(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what()).find(field) != std::string::npos;
    }
    return false;
  };
  auto c = config();
  c.legs = 5;
  EXPECT_TRUE(refused(c, "legs"));
  c = config();
  c.knee_joints.pop_back();
  EXPECT_TRUE(refused(c, "knee_joints"));
  c = config();
  c.knee_sign_flip[0] = 0.5;
  EXPECT_TRUE(refused(c, "knee_sign_flip"));
  c = config();
  c.odom_timeout = 0;
  EXPECT_TRUE(refused(c, "odom_timeout"));
  c = config();
  c.limits.max_linear_velocity = INFINITY;
  EXPECT_TRUE(refused(c, "max_linear_velocity"));
}

TEST(Plausibility, BoundsEachFieldAndNamesTheFirstOffender) {
  const PlausibilityLimits l;
  EXPECT_FALSE(checkPlausible(plausible(), l));
  EXPECT_TRUE(l.invalidField().empty());
  RobotState s = plausible();
  s.linear_velocity = {12.0, 12.0, 12.0};  // each below 20, the norm above
  auto bad = checkPlausible(s, l);
  ASSERT_TRUE(bad);
  EXPECT_STREQ(bad.field, "linear_velocity");
  EXPECT_NEAR(bad.value, std::sqrt(3.0) * 12.0, 1e-12);
  EXPECT_EQ(bad.describe(l), "linear_velocity norm 20.7846 (limit 20)");
  s = plausible();
  s.quaternion = {0.0, 0.0, 0.0, 0.0};
  bad = checkPlausible(s, l);
  EXPECT_STREQ(bad.field, "quaternion");
  EXPECT_EQ(bad.value, 0.0);
  s = plausible();
  s.hip_velocity[3] = std::nan("");
  bad = checkPlausible(s, l);
  EXPECT_STREQ(bad.field, "hip_velocity");
  EXPECT_EQ(bad.index, 3);
  EXPECT_EQ(bad.describe(l).rfind("hip_velocity[3]", 0), 0u) << bad.describe(l);
  s = plausible();
  s.z = -2.0;
  EXPECT_STREQ(checkPlausible(s, l).field, "z");
  s.z = std::nan("");
  EXPECT_STREQ(checkPlausible(s, l).field, "z");
  // The sim's healthy envelope passes with room to spare.
  s = plausible();
  for (double z : {0.2, 1.0}) {
    s.z = z;
    EXPECT_FALSE(checkPlausible(s, l));
  }
}

TEST(StampCheck, HoldsTheStampAgainstTheNodesClock) {
  const StampLimits l{0.5, 0.1};
  // Wall time (hardware): age and lead.
  EXPECT_EQ(checkStamp(kT0, kT0 + 0.4, false, l), StampVerdict::kOk);
  EXPECT_EQ(checkStamp(kT0, kT0 + 0.6, false, l), StampVerdict::kTooOld);
  EXPECT_EQ(checkStamp(kT0 + 0.05, kT0, false, l), StampVerdict::kOk);
  EXPECT_EQ(checkStamp(kT0 + 0.2, kT0, false, l), StampVerdict::kInFuture);
  EXPECT_EQ(checkStamp(0.0, kT0, false, l), StampVerdict::kUnstamped);
  // A sim's stamp (its clock starts at 1 s) against a wall clock: not comparable.
  EXPECT_EQ(checkStamp(1.05, kT0, false, l), StampVerdict::kNotComparable);
  // Sim time (/use_sim_time): the same rules on the /clock's time base.
  EXPECT_EQ(checkStamp(101.0, 101.0, true, l), StampVerdict::kOk);
  EXPECT_EQ(checkStamp(101.05, 101.0, true, l), StampVerdict::kOk);  // overtook its /clock
  EXPECT_EQ(checkStamp(101.3, 101.0, true, l), StampVerdict::kOk);   // a /clock lagging under load
  EXPECT_EQ(checkStamp(101.6, 101.0, true, l), StampVerdict::kInFuture);  // beyond the age window
  EXPECT_EQ(checkStamp(100.0, 101.0, true, l), StampVerdict::kTooOld);
  EXPECT_EQ(checkStamp(kT0, 101.0, true, l), StampVerdict::kInFuture);
  EXPECT_EQ(checkStamp(1.0, 0.0, true, l), StampVerdict::kNotComparable);  // no /clock yet
}
