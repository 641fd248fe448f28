#!/usr/bin/env bash
# The main job: installs what is missing, builds, and trains the 8-leg ant headless on the
# suite's defaults. A second run continues the same run from its checkpoint (or reports it
# finished). Extra arguments are passed to agsp_train (e.g. --steps 100000 --seed 1).
#
# The AGSP predictor (issue 4) has not landed yet, so the job trains the decentralized A-CTDE
# baseline; it switches to --method agsp when the predictor lands.
set -eo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "${REPO}/scripts/setup.sh"
source "${REPO}/scripts/env.sh"
RUN="${AGSP_RUN_DIR:-${REPO}/runs/ant8_baseline_seed0}"
mkdir -p "${RUN}"
echo "[train] run directory: ${RUN} (metrics.csv, eval.csv, policy.pt/json, checkpoint.bin)"
rosrun agsp_learner agsp_train --legs 8 --method baseline --steps 500000 --seed 0 --out "${RUN}" --resume "$@"
rosrun agsp_learner agsp_eval --run "${RUN}" --episodes 10 --json
