#!/bin/bash
# ant8 seed 0's 450k run without mirror training: the session-26 refinement recipe plus the
# provisional action's second pass, evaluated on the three sets.
cd /work/main
export PATH=$PWD/devel/lib/agsp_learner:$PATH
source scripts/env.sh
scripts/refine_runs --episodes 1000 --updates 32000 --seed 0 --max-steps 50000 --noise 0 \
    --swa-from 16000 --swa-every 1000 --provisional-action --provisional-passes 2 --mirror \
    --jobs 1 --tag budget500k-32k-noise0-swa16k-provisional-passes2-mirror \
    results/ant8/agsp-joint-pred2000-d64-ema-async-warm25k-450k/seed0
D=results/refined/ant8/agsp-joint-pred2000-d64-ema-async-warm25k-450k-budget500k-32k-noise0-swa16k-provisional-passes2-mirror/seed0
for s in 5000000 7000000; do
  agsp_eval --run $D --episodes 100 --seed $s --json > $D/eval_100_seed$s.json.tmp &&
    mv $D/eval_100_seed$s.json.tmp $D/eval_100_seed$s.json &
done
wait
