#include "agsp_leg_controller/leg_controller.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>

namespace agsp::leg_controller {

std::shared_ptr<const LoadedPolicy> LoadedPolicy::load(const std::string& path, int leg,
                                                       const std::vector<LegGeometry>& robot) {
  auto p = std::make_shared<LoadedPolicy>();
  p->runtime = std::make_unique<PolicyRuntime>(path);
  const PolicyInfo& info = p->runtime->info();
  if (info.centralized()) {
    throw std::runtime_error(path + ": a centralized policy cannot run in a leg module (method " + info.method + ")");
  }
  std::vector<LegGeometry> g = legGeometry(info.leg_angles_deg, info.knee_sign);
  if (!robot.empty()) {
    bool same = robot.size() == g.size();
    for (std::size_t i = 0; same && i < g.size(); ++i)
      same = std::abs(robot[i].angle_rad - g[i].angle_rad) < 1e-6 &&
             robot[i].knee_sign == g[i].knee_sign;
    const bool body_tokens = info.method == "agsp" && info.predictor_tokens != "pooled";
    if (!same && (info.neighbours == 0 || body_tokens))
      throw std::runtime_error(
          path + ": a " + std::to_string(info.legs) + "-leg " + info.method + " policy (" +
          info.module_view + " module view" + (body_tokens ? ", whole-body predictor tokens" : "") +
          ") runs only on the body it was trained on; this robot has " +
          std::to_string(robot.size()) +
          " legs of another geometry (a local-view policy, with pooled predictor tokens for agsp, "
          "runs on any body)");
    g = robot;
  }
  if (leg < 0 || leg >= static_cast<int>(g.size())) {
    throw std::runtime_error(path + ": leg_index " + std::to_string(leg) + " but the " +
                             (robot.empty() ? "policy" : "robot") + " has " +
                             std::to_string(g.size()) + " legs");
  }
  p->view = std::make_unique<ModuleView>(g, info.neighbours);
  if (info.obs_dim != p->view->obsDim() || info.act_dim != ModuleView::kActionDimPerLeg) {
    throw std::runtime_error(path + ": obs_dim " + std::to_string(info.obs_dim) + " / act_dim " +
                             std::to_string(info.act_dim) + " do not fit a " +
                             std::to_string(g.size()) + "-leg module with the " + info.module_view +
                             " module view (" + std::to_string(p->view->obsDim()) + " / 2)");
  }
  return p;
}

void LoadedPolicy::requirePredictionInput(const PolicyInfo& info, bool use_prediction,
                                          const std::string& path) {
  const bool agsp = info.method == "agsp";
  if (agsp && !use_prediction) {
    throw std::runtime_error(
        path +
        ": an agsp policy (trained on the AGSP prediction in its observation) but this controller "
        "does not use the prediction (~use_prediction false): start the predictor (method:=agsp)");
  }
  if (!agsp && use_prediction) {
    throw std::runtime_error(
        path + ": a '" + info.method +
        "' policy (trained with zeros in the prediction slots) but this "
        "controller feeds it the AGSP prediction (~use_prediction true): use method:=" +
        info.method);
  }
}

LegController::LegController(const Options& o)
    : options_(o), exploration_noise_(o.exploration_noise), rng_(o.seed) {
  if (o.leg < 0) throw std::invalid_argument("LegController: leg index must be >= 0");
  if (!(std::isfinite(o.exploration_noise) && o.exploration_noise >= 0.0))
    throw std::invalid_argument("LegController: exploration noise must be finite and >= 0");
  const std::string bad = o.limits.invalidField();
  if (!bad.empty()) throw std::invalid_argument("LegController: limits." + bad + " is out of range");
}

void LegController::startEpisode(std::uint32_t episode) {
  // splitmix64 of the two: neighbouring episodes get unrelated streams.
  std::uint64_t z = options_.seed * 0x9E3779B97F4A7C15ULL + episode + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  rng_.seed(z ^ (z >> 31));
}

void LegController::setPolicy(std::shared_ptr<const LoadedPolicy> p) { std::atomic_store(&policy_, std::move(p)); }

std::shared_ptr<const LoadedPolicy> LegController::policy() const { return std::atomic_load(&policy_); }

void LegController::setExplorationNoise(double stddev) {
  if (!(std::isfinite(stddev) && stddev >= 0.0))
    throw std::invalid_argument("exploration noise " + std::to_string(stddev) +
                                ": expected a finite standard deviation >= 0");
  exploration_noise_.store(stddev);
}

LegController::Command LegController::compute(const RobotState& s, const double* dv) {
  Command c;
  // Before anything else: a broken sensor must not pass as a state even in the warm-up.
  c.implausible = checkPlausible(s, options_.limits);
  if (c.implausible) {
    c.error = "implausible state: " + c.implausible.describe(options_.limits);
    return c;
  }
  const auto p = std::atomic_load(&policy_);
  if (!p) {
    if (options_.training) {
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      c.hip = u(rng_);
      c.knee = u(rng_);
    }
    c.accepted = true;
    return c;
  }
  if (dv && !(std::isfinite(dv[0]) && std::isfinite(dv[1]) && std::isfinite(dv[2]))) {
    c.error = "predicted dV is not finite";
    return c;
  }
  const ModuleView& view = *p->view;
  if (obs_.size() != static_cast<std::size_t>(view.obsDim())) obs_.resize(view.obsDim());  // once per policy shape
  try {
    view.legObservation(s, options_.leg, dv, obs_.data());
    p->runtime->act(obs_.data(), 1, out_);
  } catch (const std::exception& e) {
    c.error = e.what();
    return c;
  }
  double a[2] = {out_[0], out_[1]};
  const double noise = exploration_noise_.load();
  if (options_.training && noise > 0.0) {
    std::normal_distribution<double> n(0.0, noise);
    for (double& v : a) v = std::clamp(v + n(rng_), -1.0, 1.0);
  }
  // Normalized knee sign -> MuJoCo's (ModuleView::legActionToEnv for one leg).
  c.hip = a[0];
  c.knee = view.geometry()[options_.leg].knee_sign * a[1];
  c.accepted = true;
  c.from_policy = true;
  return c;
}

}  // namespace agsp::leg_controller
