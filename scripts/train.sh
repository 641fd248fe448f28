#!/usr/bin/env bash
# The main job: installs what is missing, builds, and trains the 8-leg ant with AGSP headless on
# the suite's defaults (A-CTDE shared TD3 actor + the transformer global state predictor,
# 500k env steps, module critics that see every leg's action). A second run continues the same run from its checkpoint (or finishes at
# once when it is complete). Extra arguments go to agsp_train; a resumed run accepts only a new
# --steps, so another seed or config needs its own directory:
#   AGSP_RUN_DIR=runs/ant8_agsp_seed1 scripts/train.sh --seed 1
set -eo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "${REPO}/scripts/setup.sh"
source "${REPO}/scripts/env.sh"
RUN="${AGSP_RUN_DIR:-${REPO}/runs/ant8_agsp_seed0}"
mkdir -p "${RUN}"
echo "[train] run directory: ${RUN} (metrics.csv, eval.csv, policy.pt/json, checkpoint.bin)"
# The defaults include the joint module critic (critic: joint): with the thesis's local critic no
# ant4 run learned to walk in 300k steps, with the joint one 2 of 3 did (docs/experiments.md).
rosrun agsp_learner agsp_train --legs 8 --method agsp --steps 500000 --seed 0 --out "${RUN}" \
  --resume "$@"
rosrun agsp_learner agsp_eval --run "${RUN}" --episodes 10 --json
