#pragma once
// Conversions between the sim core's AntState and agsp_msgs/AntState (ROS shells only).
#include <agsp_msgs/AntState.h>
#include <agsp_msgs/Transition.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "agsp_msgs/validate.h"
#include "agsp_sim/ant_env.h"
#include "agsp_sim/lockstep.h"

namespace agsp::sim {

/// \brief Fills `msg` from the sim state (no allocation once the arrays have N entries).
/// `last_action` is the 2N env action that led to `s` (null: zeros).
inline void toMsg(const AntState& s, std::uint32_t episode, const double* last_action,
                  agsp_msgs::AntState* msg) {
  const std::size_t n = s.hip_angle.size();
  msg->episode = episode;
  msg->step = static_cast<std::uint32_t>(s.step);
  msg->legs = static_cast<std::uint16_t>(n);
  msg->torso_pose.position.x = s.position[0];
  msg->torso_pose.position.y = s.position[1];
  msg->torso_pose.position.z = s.position[2];
  msg->torso_pose.orientation.w = s.quaternion[0];
  msg->torso_pose.orientation.x = s.quaternion[1];
  msg->torso_pose.orientation.y = s.quaternion[2];
  msg->torso_pose.orientation.z = s.quaternion[3];
  msg->linear_velocity.x = s.linear_velocity[0];
  msg->linear_velocity.y = s.linear_velocity[1];
  msg->linear_velocity.z = s.linear_velocity[2];
  msg->angular_velocity.x = s.angular_velocity[0];
  msg->angular_velocity.y = s.angular_velocity[1];
  msg->angular_velocity.z = s.angular_velocity[2];
  msg->hip_position.assign(s.hip_angle.begin(), s.hip_angle.end());
  msg->knee_position.assign(s.knee_angle.begin(), s.knee_angle.end());
  msg->hip_velocity.assign(s.hip_velocity.begin(), s.hip_velocity.end());
  msg->knee_velocity.assign(s.knee_velocity.begin(), s.knee_velocity.end());
  msg->foot_force.assign(s.foot_force.begin(), s.foot_force.end());
  msg->last_action.resize(2 * n);
  for (std::size_t k = 0; k < 2 * n; ++k) msg->last_action[k] = last_action ? last_action[k] : 0.0;
}

/// \brief Fills `msg` from a state the sim publishes (stamp, frame, episode, last action).
inline void toMsg(const PublishedState& s, const std::string& frame_id, agsp_msgs::AntState* msg) {
  toMsg(s.state, s.episode, s.last_action.data(), msg);
  msg->header.stamp = ros::Time(s.stamp);
  msg->header.frame_id = frame_id;
}

/// \brief Fills `msg` from a completed transition of sim `env_id`.
inline void toMsg(const PendingTransition& t, std::uint16_t env_id, const std::string& frame_id,
                  agsp_msgs::Transition* msg) {
  msg->header.stamp = ros::Time(t.next_state.stamp);
  msg->env_id = env_id;
  msg->seq = t.seq;
  toMsg(t.state, frame_id, &msg->state);
  msg->action.assign(t.action.begin(), t.action.end());
  toMsg(t.next_state, frame_id, &msg->next_state);
  for (int k = 0; k < 3; ++k) {
    msg->predicted_dv[k] = t.predicted_dv[k];
    msg->next_predicted_dv[k] = t.next_predicted_dv[k];
    msg->true_dv[k] = t.true_dv[k];
  }
  msg->reward = t.result.reward;
  msg->forward = t.result.forward;
  msg->healthy = t.result.healthy;
  msg->ctrl = t.result.ctrl;
  msg->contact = t.result.contact;
  msg->terminated = t.result.terminated;
  msg->truncated = t.result.truncated;
  msg->non_finite = t.result.non_finite;
}

/// \brief The sim state of a message (agsp_msgs::validate() it first). Contact forces are not
/// carried.
inline void fromMsg(const agsp_msgs::AntState& m, AntState* s) {
  s->step = static_cast<int>(m.step);
  s->time = m.header.stamp.toSec();
  s->position = {m.torso_pose.position.x, m.torso_pose.position.y, m.torso_pose.position.z};
  s->quaternion = {m.torso_pose.orientation.w, m.torso_pose.orientation.x,
                   m.torso_pose.orientation.y, m.torso_pose.orientation.z};
  s->linear_velocity = {m.linear_velocity.x, m.linear_velocity.y, m.linear_velocity.z};
  s->angular_velocity = {m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z};
  s->hip_angle.assign(m.hip_position.begin(), m.hip_position.end());
  s->knee_angle.assign(m.knee_position.begin(), m.knee_position.end());
  s->hip_velocity.assign(m.hip_velocity.begin(), m.hip_velocity.end());
  s->knee_velocity.assign(m.knee_velocity.begin(), m.knee_velocity.end());
  s->foot_force.assign(m.foot_force.begin(), m.foot_force.end());
}

}  // namespace agsp::sim
