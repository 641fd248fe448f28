// agsp_env: inspect the N-leg ant and roll it out without ROS.
//   agsp_env --legs N --info
//   agsp_env --legs N --urdf          (URDF on stdout, for robot_description)
//   agsp_env --legs N --rollout --steps K --seed S --policy zero|random|constant:V|sine
//            [--no-reset-noise] [--ctrl-cost thesis|sum|per_leg] [--mjcf-out F] [--urdf-out F]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "agsp_sim/ant_env.h"

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Args {
  int legs = 4;
  bool info = false;
  bool rollout = false;
  bool urdf = false;  // print the URDF to stdout (robot_description in launch files)
  long steps = 1000;
  unsigned long long seed = 0;
  std::string policy = "zero";
  bool reset_noise = true;
  std::string ctrl_cost = "thesis";
  std::string mjcf_out, urdf_out;
};

const char* kUsage =
    "usage: agsp_env --legs N (--info | --urdf | --rollout --steps K --seed S --policy "
    "zero|random|constant:V|sine) [--no-reset-noise] [--ctrl-cost thesis|sum|per_leg] "
    "[--mjcf-out FILE] [--urdf-out FILE]";

[[noreturn]] void fail(const std::string& msg) {
  std::cerr << "agsp_env: error: " << msg << "\n" << kUsage << "\n";
  std::exit(2);
}

long parseLong(const std::string& flag, const std::string& v) {
  try {
    std::size_t pos = 0;
    const long x = std::stol(v, &pos);
    if (pos != v.size()) throw std::invalid_argument(v);
    return x;
  } catch (const std::exception&) {
    fail(flag + " expects an integer, got '" + v + "'");
  }
}

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail(f + " needs a value");
      return argv[++i];
    };
    if (f == "--legs") a.legs = static_cast<int>(parseLong(f, value()));
    else if (f == "--info") a.info = true;
    else if (f == "--rollout") a.rollout = true;
    else if (f == "--urdf") a.urdf = true;
    else if (f == "--steps") a.steps = parseLong(f, value());
    else if (f == "--seed") {
      const long s = parseLong(f, value());
      if (s < 0) fail("--seed must be >= 0");
      a.seed = static_cast<unsigned long long>(s);
    } else if (f == "--policy") a.policy = value();
    else if (f == "--no-reset-noise") a.reset_noise = false;
    else if (f == "--ctrl-cost") a.ctrl_cost = value();
    else if (f == "--mjcf-out") a.mjcf_out = value();
    else if (f == "--urdf-out") a.urdf_out = value();
    else if (f == "-h" || f == "--help") {
      std::cout << kUsage << "\n";
      std::exit(0);
    } else fail("unknown argument '" + f + "'");
  }
  if (a.legs < 4 || a.legs % 2 != 0) fail("--legs must be an even number >= 4, got " + std::to_string(a.legs));
  if (int(a.info) + int(a.rollout) + int(a.urdf) != 1) fail("give exactly one of --info, --urdf or --rollout");
  if (a.rollout && a.steps <= 0) fail("--steps must be > 0, got " + std::to_string(a.steps));
  return a;
}

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!(out << text)) fail("cannot write '" + path + "'");
}

// Open-loop policies for smoke runs: zero, uniform random, constant, or a trotting sine.
class Policy {
 public:
  Policy(const std::string& spec, unsigned long long seed, const std::vector<agsp::sim::LegInfo>& legs)
      : legs_(legs), rng_(seed) {
    if (spec == "zero" || spec == "random" || spec == "sine") {
      kind_ = spec;
    } else if (spec.rfind("constant:", 0) == 0) {
      kind_ = "constant";
      const std::string v = spec.substr(9);
      char* end = nullptr;
      value_ = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !std::isfinite(value_)) fail("constant:V needs a finite number, got '" + v + "'");
    } else {
      fail("unknown policy '" + spec + "' (zero|random|constant:V|sine)");
    }
  }
  void act(double t, std::vector<double>* a) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (std::size_t i = 0; i < legs_.size(); ++i) {
      double hip = 0.0, knee = 0.0;
      if (kind_ == "random") {
        hip = u(rng_);
        knee = u(rng_);
      } else if (kind_ == "constant") {
        hip = knee = value_;
      } else if (kind_ == "sine") {
        // Alternate legs half a period apart (a trot for 4 legs), 1 Hz.
        const double phase = 2.0 * kPi * t + (i % 2 ? kPi : 0.0);
        hip = 0.5 * std::sin(phase);
        knee = 0.5 * legs_[i].knee_sign * std::cos(phase);
      }
      (*a)[2 * i] = hip;
      (*a)[2 * i + 1] = knee;
    }
  }

 private:
  std::vector<agsp::sim::LegInfo> legs_;
  std::mt19937_64 rng_;
  std::string kind_;
  double value_ = 0.0;
};

std::string jsonString(const std::string& s) { return "\"" + s + "\""; }

}  // namespace

int main(int argc, char** argv) {
  const Args args = parse(argc, argv);
  try {
    agsp::sim::AntEnvConfig cfg;
    cfg.model.legs = args.legs;
    cfg.reset_noise = args.reset_noise;
    cfg.ctrl_cost_mode = agsp::sim::parseCtrlCostMode(args.ctrl_cost);
    if (!args.mjcf_out.empty()) writeFile(args.mjcf_out, agsp::sim::generateMjcf(cfg.model));
    if (!args.urdf_out.empty()) writeFile(args.urdf_out, agsp::sim::generateUrdf(cfg.model));

    if (args.urdf) {
      std::fputs(agsp::sim::generateUrdf(cfg.model).c_str(), stdout);
      return 0;
    }
    if (args.info) {
      using L = agsp::sim::ObservationLayout;
      const auto legs = agsp::sim::legLayout(cfg.model);
      std::string names, order, signs;
      for (const auto& n : agsp::sim::jointNames(cfg.model)) names += (names.empty() ? "" : ", ") + jsonString(n);
      char buf[64];
      for (const auto& leg : legs) {
        std::snprintf(buf, sizeof(buf), "%s%.10g", order.empty() ? "" : ", ", leg.angle_deg);
        order += buf;
        signs += std::string(signs.empty() ? "" : ", ") + (leg.knee_sign > 0 ? "1" : "-1");
      }
      std::printf(
          "{\"legs\": %d, \"obs_dim_per_leg\": %d, \"action_dim_per_leg\": %d, "
          "\"centralized_obs_dim\": %d, \"centralized_action_dim\": %d, \"dt\": %.10g, "
          "\"frame_skip\": %d, \"timestep\": %.10g, \"max_steps\": %d, \"ctrl_cost_mode\": \"%s\", "
          "\"joint_names\": [%s], \"leg_order\": [%s], \"knee_sign\": [%s], "
          "\"leg_order_note\": \"mount angles in degrees CCW from +x; leg indices increase "
          "clockwise seen from above; leg i observes legs i, i+1, ... (mod N)\"}\n",
          args.legs, L::moduleObsDim(args.legs), L::kActionDimPerLeg, L::centralizedObsDim(args.legs),
          L::kActionDimPerLeg * args.legs, cfg.model.timestep * cfg.frame_skip, cfg.frame_skip,
          cfg.model.timestep, cfg.max_steps, agsp::sim::toString(cfg.ctrl_cost_mode).c_str(),
          names.c_str(), order.c_str(), signs.c_str());
      return 0;
    }

    agsp::sim::AntEnv env(cfg);
    Policy policy(args.policy, args.seed, env.legs());
    const auto& s = env.reset(args.seed);
    std::vector<double> action(env.actionDim(), 0.0);
    std::printf("step,x,y,z,qw,qx,qy,qz,vx,vy,vz,reward,forward,healthy,ctrl,contact,terminated,truncated\n");
    for (long k = 0; k < args.steps && !env.done(); ++k) {
      policy.act(s.time, &action);
      const auto r = env.step(action);
      std::printf("%ld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%d\n",
                  k + 1, s.position[0], s.position[1], s.position[2], s.quaternion[0], s.quaternion[1],
                  s.quaternion[2], s.quaternion[3], s.linear_velocity[0], s.linear_velocity[1],
                  s.linear_velocity[2], r.reward, r.forward, r.healthy, r.ctrl, r.contact,
                  r.terminated ? 1 : 0, r.truncated ? 1 : 0);
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "agsp_env: error: " << e.what() << "\n";
    return 1;
  }
}
