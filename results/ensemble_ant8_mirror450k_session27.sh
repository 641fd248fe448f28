#!/bin/bash
# ant8 mirror-run ensembles: K=3 (draw seeds 1-3) now, K=5 (1-5) once draws 4 and 5 are evaluated.
set -e
cd /work/main
export PATH=$PWD/devel/lib/agsp_learner:$PATH
source scripts/env.sh
M=results/refined/ant8/agsp-joint-pred2000-d64-ema-async-warm25k-mirror-450k-budget500k-32k-noise0-swa16k-provisional-mirror
sets() {
  for s in 5000000 7000000; do
    agsp_eval --run $1 --episodes 100 --seed $s --json > $1/eval_100_seed$s.json.tmp && mv $1/eval_100_seed$s.json.tmp $1/eval_100_seed$s.json
  done
}
scripts/refine_runs --ensemble --jobs 1 --tag budget500k-32k-noise0-swa16k-provisional-mirror-ensemble3 $M/seed0,$M-draw2/seed0,$M-draw3/seed0
sets results/refined/ant8/agsp-joint-pred2000-d64-ema-async-warm25k-mirror-450k-budget500k-32k-noise0-swa16k-provisional-mirror-ensemble3/seed0
while [ ! -f $M-draw4/seed0/eval_100.json ] || [ ! -f $M-draw5/seed0/eval_100.json ]; do sleep 30; done
scripts/refine_runs --ensemble --jobs 1 --tag budget500k-32k-noise0-swa16k-provisional-mirror-ensemble5 $M/seed0,$M-draw2/seed0,$M-draw3/seed0,$M-draw4/seed0,$M-draw5/seed0
sets results/refined/ant8/agsp-joint-pred2000-d64-ema-async-warm25k-mirror-450k-budget500k-32k-noise0-swa16k-provisional-mirror-ensemble5/seed0
