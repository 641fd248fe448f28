#!/usr/bin/env python3
"""Re-runs a finished run's 100-episode evaluation with the current agsp_eval, to add fields that
older evaluations lack (within_30_l2, normalized_error_l2, scored_steps since session 14).

   scripts/rescore_predictions.py RUN_DIR [RUN_DIR ...]

The command is run_experiments' own (agsp_eval --run DIR --episodes 100 --seed 0 --json), so the
evaluation is the same deterministic one. Every field the old eval_100.json has must come out
identical (numbers as printed); then eval_100.json is replaced by the new one, which has them all
plus the new fields. If any field differs, nothing is replaced: the new result goes to
eval_100_rescored.json and the differences are printed (exit status 1).
"""
import json
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parent.parent
EVAL = REPO / "devel" / "lib" / "agsp_learner" / "agsp_eval"


def differences(old, new, prefix=""):
    out = []
    for k, v in old.items():
        if k not in new:
            out.append(f"{prefix}{k}: missing")
        elif isinstance(v, dict):
            out += differences(v, new[k], prefix + k + ".")
        elif k != "run" and v != new[k]:
            out.append(f"{prefix}{k}: {v} -> {new[k]}")
    return out


def rescore(run):
    old_path = run / "eval_100.json"
    old = json.loads(old_path.read_text())
    # The path the evaluation was run with, where it still exists (the output names it).
    arg = old["run"] if pathlib.Path(old["run"]).is_dir() else str(run)
    res = subprocess.run([str(EVAL), "--run", arg, "--episodes", "100", "--seed", "0", "--json"],
                         check=True, capture_output=True, text=True)
    new = json.loads(res.stdout)
    diff = differences(old, new)
    text = res.stdout
    if diff:
        (run / "eval_100_rescored.json").write_text(text)
        print(f"{run}: DIFFERS, kept eval_100.json, wrote eval_100_rescored.json:\n  " + "\n  ".join(diff))
        return False
    tmp = run / "eval_100.json.tmp"
    tmp.write_text(text)
    tmp.replace(old_path)
    p = new.get("prediction", {})
    print(f"{run}: identical, eval_100.json now has within_30 {p.get('within_30')} "
          f"within_30_l2 {p.get('within_30_l2')} scored_steps {p.get('scored_steps')} of {p.get('steps')}")
    return True


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    if not EVAL.exists():
        print(f"rescore_predictions: {EVAL} not built (scripts/setup.sh)", file=sys.stderr)
        return 1
    ok = True
    for d in argv[1:]:
        run = pathlib.Path(d)
        if not (run / "eval_100.json").exists():
            print(f"{run}: no eval_100.json, skipped")
            continue
        ok = rescore(run) and ok
        sys.stdout.flush()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
