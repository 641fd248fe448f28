#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace agsp::sim {

/// \brief Torso and leg specification of an N-leg ant. Defaults are gym's Ant-v2 (ant.xml).
///
/// Legs are mounted on the torso at angles theta_i = first_leg_deg - i * 360 / N (degrees,
/// counter-clockwise from +x seen from above), so leg indices increase clockwise. By default
/// leg 0 is at 45 degrees when 4 divides N (gym's ant at N = 4) and at 180 / N otherwise (30 for
/// a hexapod): either way the body is mirror-symmetric about the walking axis +x. Every leg is
/// a chain torso -> aux link (rigid) -> hip joint (vertical axis) -> thigh -> knee joint
/// (horizontal axis perpendicular to the leg) -> shin. Lengths are radial lengths of the
/// capsules; for 45-degree legs gym writes them as fromto offsets (0.2, 0.2), (0.4, 0.4).
struct AntModelSpec {
  int legs = 4;                          ///< even, >= 4
  std::optional<double> first_leg_deg;   ///< mount angle of leg 0 (front-left); empty: default
  double torso_radius = 0.25;            ///< torso sphere radius [m]
  double torso_height = 0.75;            ///< initial torso z [m]
  double limb_radius = 0.08;             ///< capsule radius of every link [m]
  double aux_length = 0.28284271247461906;    ///< torso -> hip, 0.2*sqrt(2) [m]
  double thigh_length = 0.28284271247461906;  ///< hip -> knee, 0.2*sqrt(2) [m]
  double shin_length = 0.56568542494923812;   ///< knee -> foot, 0.4*sqrt(2) [m]
  double hip_range_deg = 30.0;           ///< hip range is [-hip_range, +hip_range]
  double knee_min_deg = 30.0;            ///< knee range [min, max] in the leg's own sign
  double knee_max_deg = 70.0;
  double armature = 1.0;                 ///< leg joints
  double damping = 1.0;                  ///< leg joints
  double density = 5.0;                  ///< all geoms [kg/m^3]
  std::array<double, 3> friction{1.0, 0.5, 0.5};
  double geom_margin = 0.01;
  double gear = 150.0;                   ///< motor gear; ctrlrange is [-1, 1]
  double timestep = 0.01;                ///< RK4 integrator time step [s]
  double joint_velocity_limit = 20.0;    ///< URDF only (MJCF has no velocity limit) [rad/s]
  /// MJCF: one inactive joint equality per leg joint, so AntEnv can lock a leg (LegFault).
  /// Off by default: the model and its snapshots stay those of the training runs.
  bool lockable_joints = false;
};

/// \brief Where one leg sits and how its joints are named and signed.
struct LegInfo {
  int index = 0;
  double angle_deg = 0.0;  ///< mount direction, CCW from +x, in (-180, 180]
  /// +1: knee axis is the leg's left normal and its range is [knee_min, knee_max];
  /// -1: axis and range are both negated (same physical joint, opposite angle sign).
  /// gym's convention: +1 for legs pointing forward (x > 0), -1 for the others; exactly
  /// lateral legs (N = 8, +-90 degrees) use +1.
  double knee_sign = 1.0;
  std::string hip_joint;   ///< "hip_<i>"
  std::string knee_joint;  ///< "knee_<i>"
};

/// \brief Throws std::invalid_argument naming the bad field (odd or < 4 legs, non-positive sizes, ...).
void validate(const AntModelSpec& spec);

/// \brief Mount angle, knee sign and joint names of every leg, in leg order.
std::vector<LegInfo> legLayout(const AntModelSpec& spec);

/// \brief Joint names in the suite's one order: hip_0, knee_0, hip_1, knee_1, ...
std::vector<std::string> jointNames(const AntModelSpec& spec);

/// \brief MuJoCo MJCF of the ant on a plane; actuators are in joint order (hip_0, knee_0, ...).
std::string generateMjcf(const AntModelSpec& spec);

/// \brief URDF with the same kinematic tree (links torso, leg_<i>, thigh_<i>, shin_<i>).
std::string generateUrdf(const AntModelSpec& spec);

}  // namespace agsp::sim
