// learner_node: TD3 (+ AGSP) from live Transitions or from a rosbag, with agsp_train's run directory.
#include <agsp_msgs/PolicyUpdate.h>
#include <agsp_msgs/TrainingStatus.h>
#include <agsp_msgs/Transition.h>
#include <agsp_msgs/TransitionAck.h>
#include <agsp_msgs/params.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "agsp_predictor/dv_predictor.h"
#include "agsp_learner/recent_rate.h"
#include "agsp_learner/ros_step.h"
#include "agsp_learner/td3.h"
#include "agsp_learner/trainer.h"

namespace agsp::learner {
namespace {

// rosconsole as the trainer's log: one ROS_INFO per line.
class RosLogBuf : public std::stringbuf {
  int sync() override {
    std::string s = str();
    std::size_t start = 0, nl;
    while ((nl = s.find('\n', start)) != std::string::npos) {
      ROS_INFO_STREAM(s.substr(start, nl - start));
      start = nl + 1;
    }
    str(s.substr(start));
    return 0;
  }
};

class LearnerNode {
 public:
  LearnerNode() : pnh_("~"), log_(&buf_) {
    namespace P = agsp::params;
    run_dir_ = P::require<std::string>(pnh_, "run_dir", "a directory path");
    TrainConfig cfg;
    const bool resume = P::get<bool>(pnh_, "resume", true, "true | false");
    if (resume && std::ifstream(run_dir_ + "/config.yaml").good()) cfg = loadRunConfig(run_dir_);
    const std::string config = P::get<std::string>(pnh_, "config", "", "a YAML file of agsp_train keys");
    if (!config.empty()) applyYamlFile(config, &cfg);
    cfg.legs = P::get<int>(pnh_, "legs", cfg.legs, "an even integer >= 4", [](const int& v) { return v >= 4 && v % 2 == 0; });
    cfg.method = P::get<std::string>(pnh_, "method", cfg.method, "baseline | agsp (leg modules; centralized runs only in agsp_train)",
                                     [](const std::string& m) { return m == "baseline" || m == "agsp"; });
    // ~config or a resumed run's config.yaml may hold any agsp_train method: the leg nodelets run
    // only these.
    if (cfg.method != "baseline" && cfg.method != "agsp") {
      throw P::ParamError("method '" + cfg.method + "' (from ~config or " + run_dir_ +
                          "/config.yaml) cannot be learned here: expected baseline | agsp");
    }
    // Only when set: the config's 64-bit values must not pass through the parameter server's int.
    if (pnh_.hasParam("seed")) {
      cfg.seed = static_cast<std::uint64_t>(
          P::require<int>(pnh_, "seed", "an integer >= 0", [](const int& v) { return v >= 0; }));
    }
    if (pnh_.hasParam("steps"))
      cfg.steps =
          P::require<int>(pnh_, "steps", "an integer >= 1", [](const int& v) { return v >= 1; });
    policy_every_ = P::get<int>(pnh_, "policy_every", 1000, "an integer >= 1 (env steps between PolicyUpdates)", [](const int& v) { return v >= 1; });
    status_every_ = P::get<int>(pnh_, "status_every", 1000, "an integer >= 1 (env steps between TrainingStatus)", [](const int& v) { return v >= 1; });
    bag_ = P::get<std::string>(pnh_, "bag", "", "a rosbag file with agsp_msgs/Transition messages");
    wait_subscribers_ = P::get<double>(pnh_, "wait_for_subscribers", 0.0,
                                       "seconds >= 0 (bag mode: wait this long for a learner/status subscriber)",
                                       [](const double& v) { return v >= 0; });
    validate(cfg);
    // The sims decide the body: a mix cannot be asked of them from here (refused by name, not
    // run silently as another recipe).
    if (trainingBodies(cfg).size() > 1)
      throw std::invalid_argument(
          "config key 'train_legs': the ROS training path trains on its sims' one body (~legs); "
          "train a mix of bodies with agsp_train --legs 4,6");
    useSingleThread();
    trainer_ = std::make_unique<Trainer>(cfg, run_dir_, resume, &log_);
    legs_ = cfg.legs;
    warmup_ = cfg.warmup_steps;
    status_pub_ = nh_.advertise<agsp_msgs::TrainingStatus>("learner/status", 10, true);
    policy_pub_ = nh_.advertise<agsp_msgs::PolicyUpdate>("learner/policy_update", 2, true);
    ack_pub_ = nh_.advertise<agsp_msgs::TransitionAck>("learner/ack", 64);
    start_ = std::chrono::steady_clock::now();
    steps_at_start_ = trainer_->envSteps();
    ROS_INFO("learner: %s, %d legs, seed %lu, %ld/%ld env steps in %s (%s)", cfg.method.c_str(), cfg.legs,
             static_cast<unsigned long>(cfg.seed), trainer_->envSteps(), cfg.steps, run_dir_.c_str(),
             bag_.empty() ? "live transitions" : ("bag " + bag_).c_str());
    // A resumed learner past warm-up hands its policy to the controllers at once.
    if (trainer_->envSteps() >= warmup_) publishPolicy();
    // Latched: the sims start once they see it (the checkpoint is loaded) and continue the
    // episode count from it.
    publishStatus();
  }

  int runBag() {
    rosbag::Bag bag;
    try {
      bag.open(bag_, rosbag::bagmode::Read);
    } catch (const rosbag::BagException& e) {
      ROS_ERROR("learner: cannot read bag '%s': %s", bag_.c_str(), e.what());
      return 1;
    }
    // Offline learning is fast: give a recorder or test a chance to subscribe first.
    for (const auto until = ros::WallTime::now() + ros::WallDuration(wait_subscribers_);
         status_pub_.getNumSubscribers() == 0 && ros::WallTime::now() < until && ros::ok();) {
      ros::WallDuration(0.05).sleep();
    }
    long used = 0, skipped = 0;
    // A resumed run has read the bag up to its checkpoint's cursor (rejected messages included).
    const std::int64_t start = trainer_->inputCursor();
    if (start > 0) {
      ROS_INFO("learner: resumed at %ld env steps: skipping the bag's first %ld transitions",
               trainer_->envSteps(), static_cast<long>(start));
    }
    try {
      rosbag::View view(bag, rosbag::TypeQuery("agsp_msgs/Transition"));
      if (view.size() == 0) {
        ROS_ERROR("learner: bag '%s' has no agsp_msgs/Transition messages", bag_.c_str());
        finish();
        return 1;
      }
      std::int64_t index = 0;
      for (const rosbag::MessageInstance& m : view) {
        if (!ros::ok() || trainer_->finished()) break;
        if (index++ < start) continue;
        // A checkpoint written while learning from this message counts it as read.
        trainer_->setInputCursor(index);
        // Only reading the record is guarded: one damaged record (a bad array length, a short
        // payload) is skipped, not the rest of the bag. What the trainer throws while learning
        // from a good one (a checkpoint it cannot write, diverged weights) ends the run with
        // the error, no checkpoint of the half-updated step: --resume goes on from the last one.
        boost::shared_ptr<agsp_msgs::Transition> t;
        try {
          // The record's bytes against the layout first (bounded memory for a damaged one).
          if (m.getMD5Sum() == ros::message_traits::md5sum<agsp_msgs::Transition>()) {
            wire_.resize(m.size());
            ros::serialization::OStream out(wire_.data(), static_cast<std::uint32_t>(wire_.size()));
            m.write(out);
            const std::string bad = checkTransitionWire(wire_.data(), wire_.size(), legs_);
            if (!bad.empty()) {
              // Every one of the first damaged records is named; then at most one a second.
              if (skipped < 20) {
                ROS_ERROR("learner: bag message %ld is damaged: %s (skipped)",
                          static_cast<long>(index - 1), bad.c_str());
              } else {
                ROS_ERROR_THROTTLE(1.0, "learner: bag message %ld is damaged: %s (skipped)",
                                   static_cast<long>(index - 1), bad.c_str());
              }
              ++skipped;
              continue;
            }
          }
          t = m.instantiate<agsp_msgs::Transition>();
        } catch (const rosbag::BagException&) {
          throw;
        } catch (const std::exception& e) {
          ROS_ERROR_THROTTLE(1.0, "learner: bag message %ld cannot be read: %s (skipped)",
                             static_cast<long>(index - 1), e.what());
          ++skipped;
          continue;
        }
        if (!t) {
          // Recorded with another definition of the message (an older agsp_msgs).
          ROS_ERROR_THROTTLE(1.0,
                             "learner: bag message %ld is an agsp_msgs/Transition of another "
                             "definition (MD5 %s, this build %s): skipped",
                             static_cast<long>(index - 1), m.getMD5Sum().c_str(),
                             ros::message_traits::md5sum<agsp_msgs::Transition>());
          ++skipped;
          continue;
        }
        if (!consume(*t)) {
          ++skipped;
          continue;
        }
        ++used;
      }
    } catch (const rosbag::BagException& e) {
      ROS_ERROR("learner: bag '%s' is corrupt after %ld transitions: %s (learned from those, checkpoint written)", bag_.c_str(), used, e.what());
      finish();
      return 1;
    }
    ROS_INFO("learner: bag done: %ld transitions learned from, %ld skipped", used, skipped);
    finish();
    if (used == 0 && skipped > 0) {
      ROS_ERROR("learner: nothing in bag '%s' could be learned from (%ld transitions skipped)",
                bag_.c_str(), skipped);
      return 1;
    }
    return 0;
  }

  void runLive() {
    if (trainer_->finished()) {
      ROS_INFO("learner: %s already has its %ld steps", run_dir_.c_str(), trainer_->envSteps());
      finish();
      return;
    }
    sub_ = nh_.subscribe("transitions", 256, &LearnerNode::onTransition, this, ros::TransportHints().tcpNoDelay());
    timer_ = nh_.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { publishStatus(); });
    ros::spin();
    // Shut down (Ctrl-C, roslaunch) before the last step: keep what was learned since the last
    // checkpoint.
    if (!trainer_->finished() && trainer_->envSteps() > steps_at_start_) {
      trainer_->checkpointNow();
      trainer_->exportNow();
      // stdout too: on Ctrl-C rosout may already be gone when this is logged.
      ROS_INFO(
          "learner: stopped at %ld env steps: checkpoint written to %s (resume with the same "
          "run_dir)",
          trainer_->envSteps(), run_dir_.c_str());
      std::cout << "[learner] stopped at " << trainer_->envSteps()
                << " env steps: checkpoint written to " << run_dir_
                << "/checkpoint.bin (relaunch with the same run_dir to resume)" << std::endl;
    }
  }

 private:
  void onTransition(const agsp_msgs::Transition::ConstPtr& t) {
    if (trainer_->finished()) return;
    consume(*t);
    agsp_msgs::TransitionAck a;  // acknowledged even when rejected: the sim must not stall on it
    a.env_id = t->env_id;
    a.seq = t->seq;
    ack_pub_.publish(a);
    if (trainer_->finished()) {
      finish();
      ros::shutdown();
    }
  }

  bool consume(const agsp_msgs::Transition& t) {
    const std::string err = validateTransition(t, legs_);
    if (!err.empty()) {
      ROS_ERROR_THROTTLE(1.0, "learner: transition rejected: %s", err.c_str());
      return false;
    }
    feeder_.feed(t, trainer_.get());
    const long n = trainer_->envSteps();
    if (n == warmup_ || (n > warmup_ && n % policy_every_ == 0)) publishPolicy();
    if (n % status_every_ == 0) publishStatus();
    return true;
  }

  void publishPolicy() {
    trainer_->exportNow();
    agsp_msgs::PolicyUpdate u;
    u.header.stamp = ros::Time::now();
    u.version = ++version_;
    u.env_steps = static_cast<std::uint64_t>(trainer_->envSteps());
    u.policy_dir = std::filesystem::absolute(run_dir_).string();
    u.exploration_noise = trainer_->config().exploration_noise;
    policy_pub_.publish(u);
  }

  void publishStatus() {
    agsp_msgs::TrainingStatus s;
    s.header.stamp = ros::Time::now();
    s.env_steps = static_cast<std::uint64_t>(trainer_->envSteps());
    s.episodes = static_cast<std::uint64_t>(trainer_->episodes());
    s.last_return = trainer_->lastReturn();
    s.last_eval_return = trainer_->lastEvalReturn();
    s.critic_loss = trainer_->criticLossAverage();
    s.actor_loss = trainer_->lastActorLoss();
    s.predictor_loss = trainer_->predictor() ? trainer_->predictor()->lastLoss() : std::nan("");
    // Over the last minute (not since start: the fast warm-up would inflate them), counting
    // every sim's steps and the updates they caused.
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    step_rate_.add(wall, static_cast<double>(trainer_->envSteps()));
    update_rate_.add(wall, static_cast<double>(trainer_->updates()));
    s.updates_per_s = update_rate_.rate();
    s.env_steps_per_s = step_rate_.rate();
    s.policy_version = version_;
    status_pub_.publish(s);
  }

  void finish() {
    trainer_->checkpointNow();
    trainer_->exportNow();
    publishPolicy();
    publishStatus();
    ROS_INFO("learner: done at %ld env steps; run in %s", trainer_->envSteps(), run_dir_.c_str());
  }

 public:
  bool bagMode() const { return !bag_.empty(); }

 private:
  ros::NodeHandle nh_, pnh_;
  RosLogBuf buf_;
  std::ostream log_;
  std::string run_dir_, bag_;
  std::unique_ptr<Trainer> trainer_;
  TransitionFeeder feeder_;
  std::vector<std::uint8_t> wire_;  // a bag record's bytes
  int legs_ = 4, policy_every_ = 1000, status_every_ = 1000;
  double wait_subscribers_ = 0.0;
  long warmup_ = 0, steps_at_start_ = 0;
  std::uint32_t version_ = 0;
  std::chrono::steady_clock::time_point start_;
  RecentRate step_rate_{60.0}, update_rate_{60.0};
  ros::Publisher status_pub_, policy_pub_, ack_pub_;
  ros::Subscriber sub_;
  ros::WallTimer timer_;
};

}  // namespace
}  // namespace agsp::learner

int main(int argc, char** argv) {
  ros::init(argc, argv, "agsp_learner");
  // Outlives the node object: if its constructor throws, its handles go, and with the last one
  // roscpp shuts down and the FATAL line below would never be printed.
  ros::NodeHandle keep_ros_up;
  try {
    agsp::learner::LearnerNode node;
    if (node.bagMode()) return node.runBag();
    node.runLive();
    return 0;
  } catch (const std::exception& e) {
    ROS_FATAL("learner: %s", e.what());
    return 1;
  }
}
