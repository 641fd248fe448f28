#!/bin/bash
# The second and third evaluation sets (env seeds from 5000000 and 7000000) of the session-27
# two-pass refinements: ant8 seed 1 at once, the ant4 cell once its refinements are done.
cd /work/main
export PATH=$PWD/devel/lib/agsp_learner:$PATH
source scripts/env.sh
sets() {
  for s in 5000000 7000000; do
    [ -f $1/eval_100_seed$s.json ] && continue
    agsp_eval --run $1 --episodes 100 --seed $s --json > $1/eval_100_seed$s.json.tmp &&
      mv $1/eval_100_seed$s.json.tmp $1/eval_100_seed$s.json
  done
}
sets results/refined/ant8/agsp-joint-pred2000-d64-ema-async-warm25k-preact1e-3-450k-budget500k-32k-noise0-swa16k-provisional-passes2-mirror/seed1 &
A=results/refined/ant4/agsp-joint-pred2000-d64-ema-async-warm25k-256k-budget300k-32k-noise0-swa16k-provisional-passes2
for s in 1 0; do sets $A/seed$s; done
while pgrep -f 'tag budget300k-32k-noise0-swa16k-provisional-passes2' > /dev/null; do sleep 20; done
for s in 2 3; do sets $A/seed$s; done
wait
