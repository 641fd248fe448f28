#include "agsp_sim/ant_env.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstddef>
#include <cstring>
#include <stdexcept>

namespace agsp::sim {
namespace {

// MuJoCo's default warning handler appends to MUJOCO_LOG.TXT in the working directory;
// print to stderr instead (a few times only: warnings can repeat every step).
void quietWarning(const char* msg) {
  static int printed = 0;
  if (printed < 5) {
    std::fprintf(stderr, "[agsp_sim] MuJoCo warning: %s\n", msg);
    if (++printed == 5) std::fprintf(stderr, "[agsp_sim] further MuJoCo warnings suppressed\n");
  }
}

mjModel* loadFromString(const std::string& xml) {
  // 2.2 has no mj_loadXMLString: go through a virtual file system.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "agsp_ant.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
    throw std::runtime_error("MuJoCo VFS: cannot create the model file");
  }
  const int idx = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char error[1024] = {0};
  mjModel* m = mj_loadXML(name, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error(std::string("MuJoCo rejected the generated model: ") + error);
  return m;
}

int requireId(const mjModel* m, int type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw std::runtime_error("generated model lacks " + name);
  return id;
}

bool allFinite(const double* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

}  // namespace

CtrlCostMode parseCtrlCostMode(const std::string& name) {
  if (name == "thesis") return CtrlCostMode::kThesis;
  if (name == "sum") return CtrlCostMode::kSum;
  if (name == "per_leg") return CtrlCostMode::kPerLeg;
  throw std::invalid_argument("ctrl_cost_mode must be one of thesis|sum|per_leg, got '" + name + "'");
}

std::string toString(CtrlCostMode mode) {
  switch (mode) {
    case CtrlCostMode::kThesis: return "thesis";
    case CtrlCostMode::kSum: return "sum";
    case CtrlCostMode::kPerLeg: return "per_leg";
  }
  return "thesis";
}

AntEnv::AntEnv(const AntEnvConfig& config) : config_(config) {
  if (config_.frame_skip < 1) throw std::invalid_argument("AntEnvConfig.frame_skip must be >= 1");
  if (config_.max_steps < 1) throw std::invalid_argument("AntEnvConfig.max_steps must be >= 1");
  if (!(config_.healthy_z_min < config_.healthy_z_max)) {
    throw std::invalid_argument("AntEnvConfig.healthy_z_min must be < healthy_z_max");
  }
  legs_ = legLayout(config_.model);  // validates the model spec
  if (!mju_user_warning) mju_user_warning = quietWarning;
  model_ = loadFromString(generateMjcf(config_.model));
  data_ = mj_makeData(model_);

  const int n = numLegs();
  torso_body_ = requireId(model_, mjOBJ_BODY, "torso");
  for (const auto& leg : legs_) {
    const int hip = requireId(model_, mjOBJ_JOINT, leg.hip_joint);
    const int knee = requireId(model_, mjOBJ_JOINT, leg.knee_joint);
    hip_qpos_.push_back(model_->jnt_qposadr[hip]);
    knee_qpos_.push_back(model_->jnt_qposadr[knee]);
    hip_qvel_.push_back(model_->jnt_dofadr[hip]);
    knee_qvel_.push_back(model_->jnt_dofadr[knee]);
    shin_body_.push_back(requireId(model_, mjOBJ_BODY, "shin_" + std::to_string(leg.index)));
    if (config_.model.lockable_joints)
      lock_eq_.push_back({requireId(model_, mjOBJ_EQUALITY, leg.hip_joint + "_lock"),
                          requireId(model_, mjOBJ_EQUALITY, leg.knee_joint + "_lock")});
    else
      lock_eq_.push_back({-1, -1});
  }
  faults_.assign(n, LegFault::kNone);
  if (model_->nu != 2 * n) throw std::runtime_error("generated model has the wrong actuator count");
  state_.hip_angle.assign(n, 0.0);
  state_.knee_angle.assign(n, 0.0);
  state_.hip_velocity.assign(n, 0.0);
  state_.knee_velocity.assign(n, 0.0);
  state_.foot_force.assign(n, 0.0);
  state_.contact_forces.assign(6 * model_->nbody, 0.0);
  last_action_.assign(2 * n, 0.0);
}

AntEnv::~AntEnv() {
  if (data_) mj_deleteData(data_);
  if (model_) mj_deleteModel(model_);
}

double AntEnv::torsoX() const { return data_->xpos[3 * torso_body_]; }

const AntState& AntEnv::reset(std::uint64_t seed) {
  mj_resetData(model_, data_);
  rng_.seed(seed);
  if (config_.reset_noise) {
    // gym Ant-v2: qpos0 + U(-s, s) on every qpos entry, then s * N(0, 1) on every qvel entry.
    const double s = config_.reset_noise_scale;
    std::uniform_real_distribution<double> uniform(-s, s);
    for (int i = 0; i < model_->nq; ++i) data_->qpos[i] = model_->qpos0[i] + uniform(rng_);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int i = 0; i < model_->nv; ++i) data_->qvel[i] = s * normal(rng_);
    // MuJoCo uses the normalized quaternion anyway; normalize so the state says what it simulates.
    mju_normalize4(data_->qpos + 3);
  }
  return startEpisode();
}

const AntState& AntEnv::resetTo(const std::vector<double>& qpos, const std::vector<double>& qvel) {
  const auto check = [](const std::vector<double>& v, int want, const char* name) {
    if (v.size() != static_cast<std::size_t>(want))
      throw std::invalid_argument(std::string("AntEnv::resetTo: ") + name + " has " +
                                  std::to_string(v.size()) + " values, the model needs " +
                                  std::to_string(want));
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        throw std::invalid_argument(std::string("AntEnv::resetTo: ") + name + "[" +
                                    std::to_string(i) + "] is not finite");
  };
  check(qpos, model_->nq, "qpos");
  check(qvel, model_->nv, "qvel");
  mj_resetData(model_, data_);
  std::copy(qpos.begin(), qpos.end(), data_->qpos);
  std::copy(qvel.begin(), qvel.end(), data_->qvel);
  mju_normalize4(data_->qpos + 3);
  return startEpisode();
}

void AntEnv::repairAllLegs() {
  for (int leg = 0; leg < numLegs(); ++leg) setLegFault(leg, LegFault::kNone);
}

void AntEnv::setLegFault(int leg, LegFault fault) {
  if (leg < 0 || leg >= numLegs())
    throw std::invalid_argument("AntEnv::setLegFault: leg " + std::to_string(leg) +
                                " is not in [0, " + std::to_string(numLegs()) + ")");
  const std::array<int, 2>& eq = lock_eq_[leg];
  if (fault == LegFault::kLocked && eq[0] < 0)
    throw std::logic_error(
        "AntEnv::setLegFault: locking a leg needs a model with AntModelSpec::lockable_joints");
  if (eq[0] >= 0) {
    const bool lock = fault == LegFault::kLocked;
    const int adr[2] = {hip_qpos_[leg], knee_qpos_[leg]};
    for (int k = 0; k < 2; ++k) {
      if (lock && faults_[leg] != LegFault::kLocked) {
        // Held where the joint is now: the equality's offset from its reference angle.
        mjtNum* coef = model_->eq_data + eq[k] * mjNEQDATA;
        std::fill(coef, coef + mjNEQDATA, 0.0);
        coef[0] = data_->qpos[adr[k]] - model_->qpos0[adr[k]];
      }
      model_->eq_active[eq[k]] = lock ? 1 : 0;
    }
  }
  faults_[leg] = fault;
}

const AntState& AntEnv::startEpisode() {
  repairAllLegs();
  mj_forward(model_, data_);
  mj_rnePostConstraint(model_, data_);
  bad_warnings_ = data_->warning[mjWARN_BADQACC].number + data_->warning[mjWARN_BADQPOS].number +
                  data_->warning[mjWARN_BADQVEL].number;
  std::fill(last_action_.begin(), last_action_.end(), 0.0);
  state_.step = 0;
  done_ = false;
  readState();
  return state_;
}

double AntEnv::ctrlCost(const double* a) const {
  double sq = 0.0;
  for (int i = 0; i < actionDim(); ++i) sq += a[i] * a[i];
  const bool per_leg = config_.ctrl_cost_mode == CtrlCostMode::kPerLeg ||
                       (config_.ctrl_cost_mode == CtrlCostMode::kThesis && numLegs() > 4);
  return config_.ctrl_cost_weight * sq / (per_leg ? numLegs() : 1.0);
}

StepResult AntEnv::step(const double* action, std::size_t size) {
  if (done_) throw std::logic_error("AntEnv::step called after the episode ended; call reset()");
  if (size != static_cast<std::size_t>(actionDim())) {
    throw std::invalid_argument("AntEnv::step expects " + std::to_string(actionDim()) +
                                " actions (2 per leg), got " + std::to_string(size));
  }
  for (std::size_t i = 0; i < size; ++i) {
    if (!std::isfinite(action[i])) {
      throw std::invalid_argument("AntEnv::step: action[" + std::to_string(i) +
                                  "] is not finite; nothing was applied");
    }
  }
  for (std::size_t i = 0; i < size; ++i) {
    // Actuators 2i and 2i+1 are leg i's hip and knee; a failed leg's motors give no torque.
    last_action_[i] = faults_[i / 2] == LegFault::kNone ? std::clamp(action[i], -1.0, 1.0) : 0.0;
    data_->ctrl[i] = last_action_[i];
  }

  StepResult r;
  const double x_before = torsoX();
  for (int k = 0; k < config_.frame_skip; ++k) mj_step(model_, data_);
  // MuJoCo >= 2.0 fills cfrc_ext only here; gym Ant-v2's contact cost needs it.
  mj_rnePostConstraint(model_, data_);

  const int bad = data_->warning[mjWARN_BADQACC].number + data_->warning[mjWARN_BADQPOS].number +
                  data_->warning[mjWARN_BADQVEL].number;
  // MuJoCo resets the data when it diverges, so a warning is the only trace of a non-finite state.
  r.non_finite = bad != bad_warnings_ || !allFinite(data_->qpos, model_->nq) ||
                 !allFinite(data_->qvel, model_->nv);
  bad_warnings_ = bad;

  r.ctrl = ctrlCost(last_action_.data());
  r.healthy = config_.healthy_reward;
  if (!r.non_finite) {
    r.forward = (torsoX() - x_before) / dt();
    double c = 0.0;
    const double clip = config_.contact_force_clip;
    for (int i = 0; i < 6 * model_->nbody; ++i) {
      const double f = std::clamp(data_->cfrc_ext[i], -clip, clip);
      c += f * f;
    }
    r.contact = config_.contact_cost_weight * c;
  }
  r.reward = r.forward + r.healthy - r.ctrl - r.contact;

  state_.step += 1;
  readState();
  const double z = data_->qpos[2];
  r.terminated = r.non_finite || z < config_.healthy_z_min || z > config_.healthy_z_max;
  r.truncated = !r.terminated && state_.step >= config_.max_steps;
  r.cause = r.non_finite                    ? EndCause::kNonFinite
            : z < config_.healthy_z_min     ? EndCause::kBelowRange
            : z > config_.healthy_z_max     ? EndCause::kAboveRange
            : r.truncated                   ? EndCause::kTruncated
                                            : EndCause::kNone;
  done_ = r.terminated || r.truncated;
  return r;
}

namespace {
constexpr std::uint32_t kSnapshotMagic = 0x41475331;  // "AGS1"
// mjData's fixed-size info header (sizes, warnings, time, ...) ends where its pointers begin.
constexpr std::size_t kInfoBytes = offsetof(mjData, buffer);

template <typename T>
void put(std::vector<char>* out, const T& v) {
  const char* p = reinterpret_cast<const char*>(&v);
  out->insert(out->end(), p, p + sizeof(T));
}
}  // namespace

std::vector<char> AntEnv::snapshot() const {
  std::vector<char> out;
  out.reserve(64 + kInfoBytes + data_->nbuffer + 8 * last_action_.size());
  put(&out, kSnapshotMagic);
  put(&out, static_cast<std::int32_t>(numLegs()));
  put(&out, static_cast<std::int32_t>(data_->nbuffer));
  put(&out, static_cast<std::int32_t>(state_.step));
  put(&out, static_cast<std::int32_t>(done_ ? 1 : 0));
  put(&out, static_cast<std::int32_t>(bad_warnings_));
  const char* info = reinterpret_cast<const char*>(data_);
  out.insert(out.end(), info, info + kInfoBytes);
  const char* buf = static_cast<const char*>(data_->buffer);
  out.insert(out.end(), buf, buf + data_->nbuffer);
  for (double a : last_action_) put(&out, a);
  return out;
}

void AntEnv::restore(const std::vector<char>& snap) {
  const std::size_t want = 6 * 4 + kInfoBytes + data_->nbuffer + 8 * last_action_.size();
  std::int32_t head[6];
  if (snap.size() != want) throw std::invalid_argument("AntEnv::restore: snapshot has the wrong size");
  std::memcpy(head, snap.data(), sizeof(head));
  if (static_cast<std::uint32_t>(head[0]) != kSnapshotMagic || head[1] != numLegs() ||
      head[2] != data_->nbuffer) {
    throw std::invalid_argument("AntEnv::restore: snapshot of another model");
  }
  const char* p = snap.data() + sizeof(head);
  // Keep this mjData's own buffer pointers: copy only the plain header fields and the buffer.
  void* buffer = data_->buffer;
  mjtNum* stack = data_->stack;
  std::memcpy(reinterpret_cast<char*>(data_), p, kInfoBytes);
  data_->buffer = buffer;
  data_->stack = stack;
  p += kInfoBytes;
  std::memcpy(data_->buffer, p, data_->nbuffer);
  p += data_->nbuffer;
  std::memcpy(last_action_.data(), p, 8 * last_action_.size());
  state_.step = head[3];
  done_ = head[4] != 0;
  bad_warnings_ = head[5];
  repairAllLegs();  // a snapshot holds no failures
  readState();
}

void AntEnv::readState() {
  state_.time = data_->time;
  for (int k = 0; k < 3; ++k) {
    state_.position[k] = data_->qpos[k];
    state_.linear_velocity[k] = data_->qvel[k];
    state_.angular_velocity[k] = data_->qvel[3 + k];
  }
  for (int k = 0; k < 4; ++k) state_.quaternion[k] = data_->qpos[3 + k];
  for (int i = 0; i < numLegs(); ++i) {
    state_.hip_angle[i] = data_->qpos[hip_qpos_[i]];
    state_.knee_angle[i] = data_->qpos[knee_qpos_[i]];
    state_.hip_velocity[i] = data_->qvel[hip_qvel_[i]];
    state_.knee_velocity[i] = data_->qvel[knee_qvel_[i]];
    // cfrc_ext rows are (torque, force); the force is the last three.
    const double* f = data_->cfrc_ext + 6 * shin_body_[i] + 3;
    state_.foot_force[i] = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  }
  std::copy(data_->cfrc_ext, data_->cfrc_ext + 6 * model_->nbody, state_.contact_forces.begin());
}

const char* endCauseName(EndCause c) {
  switch (c) {
    case EndCause::kBelowRange: return "torso_below_range";
    case EndCause::kAboveRange: return "torso_above_range";
    case EndCause::kNonFinite: return "non_finite";
    case EndCause::kTruncated: return "truncated";
    case EndCause::kNone: break;
  }
  return "running";
}

}  // namespace agsp::sim
