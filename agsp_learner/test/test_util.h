#pragma once
// Helpers the agsp_learner tests share (a small, fast training config and file utilities).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "agsp_learner/env_adapter.h"
#include "agsp_learner/trainer.h"
#include "agsp_leg_controller/module_view.h"
#include "agsp_sim/ant_env.h"

namespace agsp_test {

namespace fs = std::filesystem;
using agsp::learner::TrainConfig;
using agsp::learner::Trainer;

inline std::string freshDir(const std::string& name) {
  const std::string d = testing::TempDir() + "agsp_trainer_" + name;
  fs::remove_all(d);
  return d;
}

inline TrainConfig small() {
  TrainConfig c;
  c.legs = 4;
  c.steps = 1200;
  c.warmup_steps = 200;
  c.hidden = {32, 32};
  c.batch = 32;
  c.max_episode_steps = 150;
  c.eval_interval = 400;
  c.eval_episodes = 1;
  c.checkpoint_interval = 300;
  c.replay_capacity = 5000;
  c.seed = 3;
  // A small predictor so that agsp runs stay fast in tests.
  c.agsp_layers = 1;
  c.agsp_d_model = 8;
  c.agsp_heads = 2;
  c.agsp_batch = 16;
  c.predictor_interval = 200;
  c.predictor_updates = 5;
  return c;
}

inline std::vector<std::string> lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

inline std::string fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The plain files of a run directory (not best/) copied into `to`, which must exist.
inline void copyRunFiles(const std::string& from, const std::string& to) {
  for (const auto& f : fs::directory_iterator(from))
    if (f.is_regular_file()) fs::copy_file(f.path(), to + "/" + f.path().filename().string());
}

// Drops the wall-clock columns (wall_s, updates_per_s / wall_s), which legitimately differ.
inline std::string withoutTimes(std::string line, int drop_from_end) {
  for (int i = 0; i < drop_from_end; ++i) line = line.substr(0, line.find_last_of(','));
  return line;
}

// An eval.csv row without its wall_s column (the 15th), which legitimately differs.
inline std::string evalWithoutTime(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream in(line);
  for (std::string v; std::getline(in, v, ',');) f.push_back(v);
  std::string out;
  for (std::size_t i = 0; i < f.size(); ++i)
    if (i != 14) out += (out.empty() ? "" : ",") + f[i];
  return out;
}

inline agsp::leg_controller::RobotState robotOf(const agsp::sim::AntState& s) {
  agsp::leg_controller::RobotState r;
  agsp::learner::toRobotState(s, &r);
  return r;
}

}  // namespace agsp_test
