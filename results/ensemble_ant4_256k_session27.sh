#!/bin/bash
# ant4 within-budget provisional cell (256k + 44000 rollout steps): two more members per seed
# (draw seeds 2 and 3, the same rollouts), then each seed's ensemble of three on three sets.
cd /work/main
export PATH=$PWD/devel/lib/agsp_learner:$PATH
source scripts/env.sh
A8=results/refined/ant8/agsp-joint-pred2000-d64-ema-async-warm25k-mirror-450k-budget500k-32k-noise0-swa16k-provisional-mirror
while [ ! -f $A8-draw6/seed0/eval_100.json ] || [ ! -f $A8-draw7/seed0/eval_100.json ]; do sleep 30; done
R=results/ant4/agsp-joint-pred2000-d64-ema-async-warm25k-256k
T=budget300k-32k-noise0-swa16k-provisional
for d in 2 3; do
  scripts/refine_runs --episodes 1000 --updates 32000 --seed 0 --max-steps 44000 --noise 0 \
      --swa-from 16000 --swa-every 1000 --provisional-action --draw-seed $d --jobs 1 \
      --tag $T-draw$d $R/seed1 $R/seed0 $R/seed2 $R/seed3 > results/refine_runs_ant4_256k_draw$d.log 2>&1 &
done
wait
M=results/refined/ant4/agsp-joint-pred2000-d64-ema-async-warm25k-256k-$T
L=()
for s in 1 0 2 3; do L+=("$M/seed$s,$M-draw2/seed$s,$M-draw3/seed$s"); done
scripts/refine_runs --ensemble --jobs 2 --tag $T-ensemble3 "${L[@]}"
E=$M-ensemble3
for s in 1 0 2 3; do
  for set in 5000000 7000000; do
    agsp_eval --run $E/seed$s --episodes 100 --seed $set --json > $E/seed$s/eval_100_seed$set.json.tmp &&
      mv $E/seed$s/eval_100_seed$set.json.tmp $E/seed$s/eval_100_seed$set.json &
  done
  wait
done
