#!/usr/bin/env python3
"""Summarizes the canonical runs, results/ant<N>/<method>/seed<S>/ (method: centralized, baseline,
agsp), into results/summary.csv and the tables of results/README.md (between the
<!-- AUTO-TABLES --> and <!-- /AUTO-TABLES --> markers). Every number comes from the runs'
committed files (metrics.csv, eval.csv, eval_100.json); nothing is typed by hand.

usage: scripts/summarize_results.py [results_dir]
"""
import csv
import json
import pathlib
import statistics
import sys

SUCCESS = 1500.0
METHODS = ("centralized", "baseline", "agsp")
THESIS_FAILURE = {(4, "baseline"): "6%", (4, "agsp"): "3%", (8, "baseline"): "84%", (8, "agsp"): "35%"}
# Evaluations to be re-run with the current agsp_eval (scripts/reevaluate); the tables mark them.
PENDING_REEVAL = set()
# Failure causes in agsp_eval's JSON ("failures": key -> column).
CAUSES = (("torso_above_range", "above 1.0"), ("torso_below_range", "below 0.2"),
          ("non_finite", "non-finite"), ("low_return", "low return"))


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def summarize(run):
    legs, method, seed = int(run.parts[-3][3:]), run.parts[-2], int(run.parts[-1][4:])
    metrics, evals = read_csv(run / "metrics.csv"), read_csv(run / "eval.csv")
    if not metrics or not evals:
        return None
    row = {"legs": legs, "method": method, "seed": seed,
           "env_steps": int(evals[-1]["env_steps"]), "episodes": len(metrics),
           "wall_min": round(float(evals[-1]["wall_s"]) / 60.0, 1)}
    ups = [float(m["updates_per_s"]) for m in metrics if float(m["updates_per_s"]) > 0]
    row["updates_per_s"] = round(statistics.median(ups), 1) if ups else 0.0
    returns = [float(e["mean_return"]) for e in evals]
    row["best_eval_return"] = round(max(returns), 1)
    row["final_eval_return"] = round(returns[-1], 1)
    first = next((int(e["env_steps"]) for e in evals if float(e["mean_return"]) >= SUCCESS), None)
    row["first_success_steps"] = first if first is not None else ""
    row["first_success_episodes"] = (
        sum(1 for m in metrics if int(m["env_steps"]) <= first) if first is not None else "")
    ev = run / "eval_100.json"
    if ev.exists():
        e = json.loads(ev.read_text())
        for k in ("episodes", "mean_return", "std_return", "failure_rate", "early_termination_rate",
                  "mean_forward_velocity", "mean_forward", "mean_healthy", "mean_ctrl", "mean_contact"):
            row["eval100_" + k] = e[k]
        for k, _ in CAUSES:
            if k in e.get("failures", {}):
                row["eval100_" + k] = e["failures"][k]
        p = e.get("prediction")
        if p:
            row["pred_normalized_error"] = p["normalized_error"]
            row["pred_within_30"] = p["within_30"]
            row["pred_within_30_l2"] = p.get("within_30_l2", "")
            row["pred_r2_mean"] = round(sum(p["r2"]) / 3, 4)
            row["zero_r2_mean"] = p["zero"]["r2_mean"]
            row["last_r2_mean"] = p["last"]["r2_mean"]
    row["pending_reevaluation"] = "yes" if (legs, method, seed) in PENDING_REEVAL else ""
    return row


def table(rows, cols, fmt=None):
    fmt = fmt or {}
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        out.append("| " + " | ".join(fmt.get(c, str)(r.get(c, "")) if r.get(c, "") != "" else "-"
                                     for c in cols) + " |")
    return "\n".join(out)


def f1(x):
    return "%.1f" % float(x)


def f2(x):
    return "%.2f" % float(x)


def cause_cell(r):
    parts = ["%s %s" % (label, r["eval100_" + k]) for k, label in CAUSES if "eval100_" + k in r]
    if parts:
        return ", ".join(parts)
    if "eval100_failure_rate" not in r:
        return "-"
    early = float(r["eval100_early_termination_rate"])
    low = float(r["eval100_failure_rate"]) - early
    return "early end %.2f, low return %.2f" % (early, low)


def main(root):
    root = pathlib.Path(root)
    rows = [r for r in (summarize(d) for m in METHODS for d in sorted(root.glob("ant*/%s/seed*" % m)))
            if r]
    rows.sort(key=lambda r: (r["legs"], METHODS.index(r["method"]), r["seed"]))
    cols = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    with open(root / "summary.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows(rows)

    for r in rows:
        r["run"] = "ant%d/%s/seed%d" % (r["legs"], r["method"], r["seed"])
        r["failures by cause"] = cause_cell(r)
        if r["pending_reevaluation"]:
            r["run"] += " (*)"
    per_run = table(rows, ["run", "eval100_mean_return", "eval100_std_return", "eval100_failure_rate",
                           "failures by cause", "eval100_mean_forward_velocity", "best_eval_return",
                           "first_success_steps", "first_success_episodes", "wall_min"],
                    {"eval100_mean_return": f1, "eval100_std_return": f1, "eval100_failure_rate": f2,
                     "eval100_mean_forward_velocity": f2})
    agsp = [r for r in rows if "pred_within_30" in r]
    pred = table(agsp, ["run", "pred_within_30", "pred_within_30_l2", "pred_normalized_error",
                        "pred_r2_mean", "zero_r2_mean", "last_r2_mean"])
    # One pass over the cells (legs x method) feeds both the per-cell table and the headline.
    agg, head = [], []
    for legs in sorted({r["legs"] for r in rows}):
        for m in METHODS:
            rs = [r for r in rows if r["legs"] == legs and r["method"] == m and "eval100_mean_return" in r]
            if not rs:
                continue
            mr = [float(r["eval100_mean_return"]) for r in rs]
            fr = [float(r["eval100_failure_rate"]) for r in rs]
            walk = sum(1 for r in rs if r["first_success_steps"] != "")
            thesis = THESIS_FAILURE.get((legs, m), "-")
            agg.append({"legs": legs, "method": m, "seeds": len(rs),
                        "mean return (mean of seeds)": "%.0f" % statistics.mean(mr),
                        "per seed": ", ".join("%.0f" % x for x in mr),
                        "failure rate (mean)": "%.2f" % statistics.mean(fr),
                        "per seed ": ", ".join("%.2f" % x for x in fr),
                        "thesis failure rate": thesis,
                        "seeds with an evaluation >= 1500": "%d of %d" % (walk, len(rs))})
            # The top-level README's headline: failures by cause beside the thesis's rates.
            causes = {k: sum(int(r.get("eval100_" + k, 0)) for r in rs) for k, _ in CAUSES}
            episodes = sum(int(r["eval100_episodes"]) for r in rs)
            head.append({"legs": legs, "method": m,
                         "mean return per seed": ", ".join("%.0f" % x for x in mr),
                         "failure rate per seed (mean)": "%s (%.2f)" % (
                             ", ".join("%.2f" % x for x in fr), statistics.mean(fr)),
                         "failures by cause (of %d episodes)" % episodes: ", ".join(
                             "%s %d" % (label, causes[k]) for k, label in CAUSES if causes[k]) or "none",
                         "thesis failure rate": thesis})
    agg_table = table(agg, list(agg[0].keys())) if agg else "(no runs)"
    text = ("### Per cell (100-episode evaluations of the final policies)\n\n" + agg_table +
            "\n\n### Per run (agsp_eval --episodes 100 --seed 0; failure: the episode ended early or "
            "returned < 1500)\n\n" + per_run
            + ("\n\n(*) to be re-evaluated with the current agsp_eval (scripts/reevaluate).\n"
               if any(r["pending_reevaluation"] for r in rows) else "\n") +
            "\n### AGSP's predictions inside the 100-episode evaluations (within 30%: L1 reading, "
            "within_30_l2: Euclidean; R^2 mean over x, y, z; zero / last: naive predictors on the same "
            "steps)\n\n" + pred + "\n")
    head_table = table(head, list(head[0].keys())) if head else "(no runs)"
    for readme, a, b, body in ((root / "README.md", "<!-- AUTO-TABLES -->", "<!-- /AUTO-TABLES -->", text),
                               (root.parent / "README.md", "<!-- HEADLINE -->", "<!-- /HEADLINE -->",
                                head_table + "\n")):
        if readme.exists():
            s = readme.read_text()
            if a in s and b in s:
                s = s[:s.index(a) + len(a)] + "\n" + body + s[s.index(b):]
                readme.write_text(s)
    print(text)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results")
