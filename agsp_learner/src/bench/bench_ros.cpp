// agsp_bench ros: env steps/s of the lock-step ROS training path (sim + N leg nodelets + learner
// node, through roslaunch) against the in-process trainer with the same config, and the
// controllers' inference latency as they report it.
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "agsp_learner/trainer.h"
#include "bench_common.h"

namespace agsp::learner::bench {
namespace {

// Env steps per wall second between the first and the last finished episode of a run.
double rateFromMetrics(const std::string& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::pair<double, double>> rows;  // env_steps, wall_s
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream s(line);
    for (std::string x; std::getline(s, x, ',');) f.push_back(x);
    if (f.size() >= 10) rows.emplace_back(std::stod(f[1]), std::stod(f[9]));
  }
  if (rows.size() < 2) throw std::runtime_error(csv + ": fewer than two finished episodes");
  return (rows.back().first - rows.front().first) / std::max(1e-9, rows.back().second - rows.front().second);
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
}

}  // namespace

int runRosBench(const Options& opt) {
  const int legs = static_cast<int>(opt.getLong("legs", 4));
  const long steps = opt.getLong("steps", 8000);
  const long warmup = opt.getLong("warmup", 1000);
  const long port = opt.getLong("port", 11611);
  const std::string critic = opt.getString("critic", "joint");
  const std::string tmp = "/tmp/agsp_bench_ros_" + std::to_string(::getpid());
  std::filesystem::remove_all(tmp);
  std::filesystem::create_directories(tmp);
  const std::string cfg = tmp + "/config.yaml";
  std::ofstream(cfg) << "warmup_steps: " << warmup << "\neval_interval: 100000000\ncheckpoint_interval: 100000000\n"
                     << "critic: " << critic << "\n";

  TrainConfig c;
  applyYamlFile(cfg, &c);
  c.legs = legs;
  c.method = "baseline";
  c.steps = steps;
  useSingleThread();
  const std::clock_t c0 = std::clock();
  {
    Trainer t(c, tmp + "/inproc", false, nullptr);
    t.run();
  }
  const double cpu_inproc = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  const double inproc = rateFromMetrics(tmp + "/inproc/metrics.csv");

  // The ROS path, on its own master so that it cannot meet another session's nodes.
  const std::string master = "http://localhost:" + std::to_string(port);
  ::setenv("ROS_MASTER_URI", master.c_str(), 1);
  std::atomic<bool> done{false};
  int rc = 0;
  const std::string cmd = "roslaunch -p " + std::to_string(port) + " agsp_sim ant" + std::to_string(legs) +
                          "_train.launch method:=baseline seed:=0 steps:=" + std::to_string(steps) + " run_dir:=" + tmp +
                          "/ros config:=" + cfg + " > " + tmp + "/roslaunch.log 2>&1";
  std::thread launcher([&] {
    rc = std::system(cmd.c_str());
    done = true;
  });
  int argc = 0;
  ros::init(argc, nullptr, "agsp_bench_ros", ros::init_options::NoSigintHandler | ros::init_options::AnonymousName);
  while (!ros::master::check() && !done) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::mutex m;
  std::vector<double> p50, p99;
  std::vector<ros::Subscriber> subs;
  {
    ros::NodeHandle nh;
    for (int i = 0; i < legs; ++i) {
      subs.push_back(nh.subscribe<std_msgs::Float64MultiArray>(
          "/env0/leg_" + std::to_string(i) + "/latency", 10, [&](const std_msgs::Float64MultiArray::ConstPtr& r) {
            if (r->data.size() < 2) return;
            std::lock_guard<std::mutex> lock(m);
            p50.push_back(r->data[0]);
            p99.push_back(r->data[1]);
          }));
    }
    while (!done) {
      ros::spinOnce();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  launcher.join();
  if (rc != 0) throw std::runtime_error("roslaunch failed (exit " + std::to_string(rc) + "), see " + tmp + "/roslaunch.log");
  const double ros_rate = rateFromMetrics(tmp + "/ros/metrics.csv");
  // CPU seconds of everything roslaunch started (master, sim, nodelets, learner): waited-for
  // descendants. On a loaded machine CPU per step is the fair comparison; wall rates are not.
  rusage ru{};
  ::getrusage(RUSAGE_CHILDREN, &ru);
  const double cpu_ros = ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  double load[3] = {0, 0, 0};
  ::getloadavg(load, 3);
  std::printf(
      "{\"bench\": \"ros\", \"legs\": %d, \"steps\": %ld, \"warmup\": %ld, \"critic\": \"%s\", "
      "\"inproc_steps_per_s\": %.1f, \"ros_steps_per_s\": %.1f, \"ros_over_inproc\": %.3f, "
      "\"controller_latency_p50_us\": %.1f, \"controller_latency_p99_us\": %.1f, \"latency_reports\": %zu, "
      "\"inproc_cpu_ms_per_step\": %.3f, \"ros_cpu_ms_per_step\": %.3f, \"inproc_over_ros_cpu\": %.3f, "
      "\"loadavg_1min_at_end\": %.2f, \"dir\": \"%s\"}\n",
      legs, steps, warmup, critic.c_str(), inproc, ros_rate, ros_rate / inproc, percentile(p50, 0.5),
      percentile(p99, 0.99), p50.size(), 1e3 * cpu_inproc / steps, 1e3 * cpu_ros / steps, cpu_inproc / cpu_ros, load[0],
      tmp.c_str());
  return 0;
}

}  // namespace agsp::learner::bench
