#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "agsp_sim/ant_env.h"

namespace agsp::leg_controller {
class PolicyRuntime;
}

namespace agsp::learner {

class GlobalPredictor;

/// \brief Causal (window, dV) pairs from rollouts of an exported policy, one per env step.
struct PairSet {
  std::vector<float> windows;  ///< rows x (seq_len x token_dim)
  std::vector<float> targets;  ///< rows x 3, in the heading frame of the window's last step
  std::vector<float> world;    ///< the same dV in the world frame
  std::vector<float> run_pred;  ///< the run predictor's world-frame prediction (if one fed the policy)
  std::vector<float> yaw_cs;    ///< rows x 2: cos, sin of the step's yaw (heading -> world)
  std::vector<int> episode_start;  ///< row of each episode's first pair
  long env_steps = 0;              ///< steps simulated (a diverged step makes no pair)
  /// With provisional_action: mean |provisional - applied action| over the pairs' newest tokens
  /// (normalized units; the applied action includes the exploration noise).
  double provisional_gap = 0;
  int rows() const { return static_cast<int>(targets.size() / 3); }
};

/// \brief How collectPairs rolls a policy out.
struct PairRollout {
  sim::AntEnvConfig env;  ///< episode length etc.; its legs are set to the policy's
  int episodes = 20;
  /// 0: no limit; otherwise the rollouts stop after this many env steps (the episode in
  /// progress is cut there), so a refinement can be held to a step budget.
  long max_env_steps = 0;
  std::uint64_t seed = 0;  ///< episode e starts from env seed `seed + e`
  double noise = 0.1;      ///< Gaussian exploration on every action (0: the deterministic policy)
  int seq_len = 5;         ///< steps per window
  bool foot_force = false;  ///< tokens carry the legs' contact forces (agsp_foot_force)
  /// Diagnostic only: token j carries the action of its own step (the window holds a_t).
  bool oracle_action = false;
  /// The pairs' tokens carry their step's provisional action (PredictorFeed with provisional,
  /// ProvisionalAction with the driving predictor's previous prediction): the windows of a
  /// predictor with agsp_provisional_action. Exclusive with oracle_action.
  bool provisional_action = false;
  /// Passes of that provisional action (agsp_provisional_passes, ProvisionalAction::compute):
  /// more than 1 needs the run predictor, which predicts between the passes.
  int provisional_passes = 1;
};

/// \brief Rolls out `policy` in the environment of its legs and collects the causal pairs.
/// `run_predictor` (may be null) fills the policy's dV slots from its own feed, as agsp_eval
/// does (an agsp policy sees zeros there without it, off its training distribution).
PairSet collectPairs(leg_controller::PolicyRuntime& policy, const PairRollout& rollout,
                     const GlobalPredictor* run_predictor);

/// \brief What refinePredictor does.
struct RefineOptions {
  int episodes = 50;  ///< rollouts of the run's final policy (with its own predictor); may be 0
                      ///< when buffer_pairs > 0
  long max_env_steps = 0;  ///< 0: no limit; else the rollouts stop after this many env steps
  int updates = 8000;      ///< predictor updates on their pairs (the run's averaging)
  double noise = 0.1;      ///< exploration noise of those rollouts (the training's default)
  std::uint64_t seed = 0;  ///< rollouts start from env seeds 1000000 + 10000 * seed + e
  /// Seeds the updates' batch draws; -1: seed + 1. Refinements on the same rollouts (same seed)
  /// with other draw seeds are the members of an ensemble (ensembleRefinements).
  long draw_seed = -1;
  /// Also train on the newest this many pairs of the training itself (the pair buffer in the
  /// run's checkpoint.bin, which must be at the exported policy's env steps): no env steps.
  long buffer_pairs = 0;
  double lr = 0;  ///< the refinement's Adam step size; 0: the run's agsp_lr
  int batch = 0;  ///< windows per refinement update; 0: the run's agsp_batch
  /// Stochastic weight averaging: > 0 makes the refined predictor the mean of its weights after
  /// update swa_from and every swa_every updates from there to the last (0: the last weights).
  int swa_from = 0;
  int swa_every = 1000;
  /// Widen the predictor to tokens with the provisional action first
  /// (GlobalPredictor::widenToProvisionalAction); the output's config.yaml then has
  /// agsp_provisional_action: true. Needs rollouts (the training's pairs have no such slots).
  bool provisional_action = false;
  /// Passes of the provisional action (agsp_provisional_passes) in the rollouts' tokens and in
  /// the output's config (so agsp_eval runs as many); the rollouts' driving predictor predicts
  /// between them. 0: the run's own (1 unless it was refined with more). More than 1 needs
  /// provisional_action or a run whose predictor has it.
  int provisional_passes = 0;
  /// Also train on the left-right mirror image of every pair (TokenMirror): twice the pairs,
  /// no env step more. The mean squared errors of the report stay those of the unmirrored pairs.
  bool mirror = false;
};

/// \brief What refinePredictor did (also written to the output's policy.json, "refined").
struct RefineReport {
  int episodes = 0;
  int updates = 0;  ///< this refinement's (the output's predictor.updates counts only these)
  long pairs = 0, env_steps = 0;  ///< pairs: the rollouts' and the buffer's together
  long buffer_pairs = 0;          ///< of them from the run's checkpoint
  long mirrored_pairs = 0;        ///< mirror images trained on besides the pairs (mirror)
  std::int64_t run_updates = 0;  ///< the run's predictor updates (its policy.json; -1 if absent)
  double lr = 0;                 ///< the step size the refinement used (the run's unless set)
  int batch = 0;                 ///< the batch the refinement used (the run's unless set)
  int swa_snapshots = 0;         ///< weight snapshots averaged (0: no weight averaging)
  int provisional_passes = 1;    ///< of the output's provisional action (its config's)
  double loss_before = 0, loss_after = 0;  ///< mean squared error on the pairs, (m/s)^2
};

/// \brief The refinement record's fields as JSON members ("episodes": ..., no braces), written
/// to the refined run's policy.json ("refined") and in refineSummaryJson.
std::string refineRecordFields(const RefineReport& report, const RefineOptions& options);

/// \brief What agsp_refine_predictor prints: one JSON object with the run, the output and the
/// record's fields (scripts/refine_runs keeps it as refine.json).
std::string refineSummaryJson(const std::string& run_dir, const std::string& out_dir,
                              const RefineReport& report, const RefineOptions& options);

/// \brief Trains an agsp run's exported transformer further on its final policy's own gait
/// (agsp_refine_predictor). Rolls out the run's policy with the run's predictor in the dV slots,
/// continues training a copy of that predictor (its weights and normalization, its config's
/// averaging, and its batch and learning rate unless options set them) on the rollouts' pairs, and
/// writes a complete run to `out_dir` (policy, config, refined predictor; policy.json records what
/// was done) that agsp_eval evaluates in closed loop. The run directory is not modified. The
/// rollouts' env seeds (>= 1000000) never overlap agsp_eval's or the trainings' evaluation seeds.
/// With buffer_pairs the newest pairs of the training's own buffer join the rollouts' (or replace
/// them, episodes 0), so the predictor can be refined without an env step beyond the training.
/// Throws std::invalid_argument for a run that is not agsp with a transformer predictor, or an
/// out_dir that exists and is not empty; std::runtime_error for unreadable files.
RefineReport refinePredictor(const std::string& run_dir, const std::string& out_dir,
                             const RefineOptions& options);

/// \brief What averageRefinements did (also written to the output's policy.json, "refined").
struct AverageReport {
  std::string from;  ///< the run the members refined
  std::vector<std::string> members;
  /// The members' shared refinement record (the same rollouts and buffer pairs).
  int episodes = 0;
  long env_steps = 0, max_env_steps = 0, pairs = 0, buffer_pairs = 0;
  double noise = 0;
  std::uint64_t seed = 0;
  bool mirror = false;  ///< the members trained on the pairs' mirror images too
  std::int64_t run_updates = 0;
  std::int64_t updates = 0;  ///< the members' refinement updates together
  bool ensemble = false;     ///< an output ensemble (ensembleRefinements), not a weight average
};

/// \brief The average's record as JSON members (no braces): the shared refinement fields,
/// "updates" (all members') and "average_of" (an ensemble: "ensemble_of"; the member directories).
std::string averageRecordFields(const AverageReport& report);

/// \brief What agsp_average_predictors prints (scripts/average_refinements keeps it as
/// refine.json): {"run": from, "out": out_dir, <averageRecordFields>}.
std::string averageSummaryJson(const std::string& out_dir, const AverageReport& report);

/// \brief Averages the predictor weights of refinements of one run that trained on the same
/// pairs (agsp_average_predictors): the members must be refined runs (policy.json's "refined"
/// record) of the same source with the same rollouts (episodes, env steps, step cap, noise, seed)
/// and buffer pairs, the same policy weights and config; they may differ in updates, step size and
/// batch. The average needs no env step beyond the members' shared rollouts. Writes a complete
/// run to `out_dir` as refinePredictor does (member 0's policy and config, the averaged
/// predictor). Throws std::invalid_argument for fewer than two members, members that differ, or
/// an out_dir that exists and is not empty; std::runtime_error for unreadable files.
AverageReport averageRefinements(const std::vector<std::string>& member_dirs,
                                 const std::string& out_dir);

/// \brief The members' output ensemble (agsp_refine_predictor --ensemble): the same members as
/// averageRefinements takes (refinements of one run on the same pairs, e.g. with other
/// RefineOptions::draw_seed), but the output's predictor averages the members' predictions
/// (GlobalPredictor::ensembleOf; one predictor file per member) instead of their weights, so they
/// need not share a basin. No env step beyond the members' shared rollouts. Throws as
/// averageRefinements does.
AverageReport ensembleRefinements(const std::vector<std::string>& member_dirs,
                                  const std::string& out_dir);

}  // namespace agsp::learner
