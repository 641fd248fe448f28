#!/usr/bin/env python3
"""Summarizes every run under results/ant<N>/<method>/seed<S>/ into results/summary.csv and the
tables of results/README.md (between the AUTO-TABLES markers). Every number comes from the
runs' committed CSV/JSON files; nothing is typed by hand.

usage: scripts/summarize_results.py [results_dir]
"""
import csv
import json
import math
import pathlib
import re
import statistics
import sys

SUCCESS = 1500.0


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def summarize(run):
    legs = int(run.parts[-3][3:])
    method, seed = run.parts[-2], int(run.parts[-1][4:])
    metrics, evals = read_csv(run / "metrics.csv"), read_csv(run / "eval.csv")
    if not metrics or not evals:
        return None
    row = {"legs": legs, "method": method, "seed": seed}
    row["env_steps"] = int(evals[-1]["env_steps"])
    row["episodes"] = len(metrics)
    row["wall_min"] = round(float(evals[-1]["wall_s"]) / 60.0, 1)
    ups = [float(m["updates_per_s"]) for m in metrics if float(m["updates_per_s"]) > 0]
    row["updates_per_s"] = round(statistics.median(ups), 1) if ups else 0.0
    returns = [float(e["mean_return"]) for e in evals]
    row["best_eval_return"] = round(max(returns), 1)
    row["final_eval_return"] = round(returns[-1], 1)
    at = {int(e["env_steps"]): float(e["mean_return"]) for e in evals}
    row["eval_return_200k"] = round(at[200000], 1) if 200000 in at else ""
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
        eb = run / "eval_100_best.json"
        if eb.exists():
            b = json.loads(eb.read_text())
            row["best100_policy_env_steps"] = b["policy_env_steps"]
            for k in ("mean_return", "failure_rate", "early_termination_rate", "mean_forward_velocity"):
                row["best100_" + k] = b[k]
        p = e.get("prediction")
        if p:
            row["pred_normalized_error"] = p["normalized_error"]
            row["pred_within_30"] = p["within_30"]
            if "within_30_l2" in p:  # agsp_eval since session 14; older evaluations lack it
                row["pred_within_30_l2"] = p["within_30_l2"]
                row["pred_scored_steps"] = p["scored_steps"]
            row["pred_r2_mean"] = round(sum(p["r2"]) / 3, 4)
            row["zero_r2_mean"] = p["zero"]["r2_mean"]
            row["last_r2_mean"] = p["last"]["r2_mean"]
    dv = dv_trace_stats(run / "dv_trace.csv")
    if dv:
        row.update(dv)
    return row


def dv_trace_stats(path, min_change=1e-3):
    """Distribution of the thesis's normalized error (L1 error / L1 true change, steps with a true
    change >= min_change as in agsp_predictor::PredictionMetrics) over a run's dv_trace.csv
    (agsp_eval --dv-trace: the first evaluation episode); trace_within_30_l2 divides by the
    Euclidean norm of the true change instead (the same steps), trace_scored the fraction of the
    episode's steps that are scored."""
    if not path.exists():
        return None
    errs, errs_l2, total = [], [], 0
    for r in read_csv(path):
        total += 1
        t = [float(r[f"true_dv{a}"]) for a in "xyz"]
        p = [float(r[f"pred_dv{a}"]) for a in "xyz"]
        l1 = sum(abs(v) for v in t)
        if l1 >= min_change:
            e1 = sum(abs(a - b) for a, b in zip(p, t))
            errs.append((e1 / l1, l1))
            errs_l2.append(e1 / math.sqrt(sum(v * v for v in t)))
    if not errs:
        return None
    ne = sorted(e for e, _ in errs)
    median_change = statistics.median(m for _, m in errs)
    big = [e for e, m in errs if m >= median_change]
    frac = lambda xs, th: round(sum(1 for x in xs if x <= th) / len(xs), 3)
    return {"trace_steps": len(ne), "trace_within_30": frac(ne, 0.3), "trace_within_50": frac(ne, 0.5),
            "trace_within_100": frac(ne, 1.0), "trace_median_error": round(statistics.median(ne), 3),
            "trace_within_30_larger_half": frac(big, 0.3), "trace_within_30_l2": frac(errs_l2, 0.3),
            "trace_scored": round(len(ne) / total, 3)}


# The thesis's figures and this suite's goals (issue 6), by leg count and method family.
THESIS_FAILURE = {(4, "baseline"): 0.06, (4, "agsp"): 0.03, (8, "baseline"): 0.84, (8, "agsp"): 0.35}
GOAL_FAILURE = {(4, "agsp"): 0.03, (8, "agsp"): 0.10}
THESIS_EPISODES = {4: 80}


def goals_rows(rows):
    """One row per (legs, method): the thesis's figure next to what the runs measured."""
    groups = {}
    for r in rows:
        if "eval100_failure_rate" in r:
            groups.setdefault((r["legs"], r["method"]), []).append(r)
    out = []
    for (legs, method), rs in sorted(groups.items()):
        family = method[4:].split("-")[0] if method.startswith("ros-") else method.split("-")[0]
        rs = sorted(rs, key=lambda r: r["seed"])
        eps = [r["first_success_episodes"] for r in rs]
        fails = [float(r["eval100_failure_rate"]) for r in rs]
        mean_fail = statistics.mean(fails)
        goal_fail = GOAL_FAILURE.get((legs, family))
        goal_eps = THESIS_EPISODES.get(legs)
        eps_met = all(e != "" and int(e) <= goal_eps for e in eps) if goal_eps else None
        out.append({
            "legs": legs, "method": method, "seeds": len(rs),
            "episodes_to_1500 (per seed)": ", ".join(str(e) if e != "" else "never" for e in eps),
            "thesis_episodes": f"~{goal_eps}" if goal_eps else "",
            "goal <= thesis episodes": "" if eps_met is None else ("met" if eps_met else "not met"),
            "failure_rate (per seed)": ", ".join(f"{f:.2f}" for f in fails),
            "failure_rate mean": f"{mean_fail:.2f}",
            "best policy failure_rate (per seed)": ", ".join(
                f"{float(r['best100_failure_rate']):.2f}" if "best100_failure_rate" in r else "-"
                for r in rs),
            "thesis_failure_rate": THESIS_FAILURE.get((legs, family), ""),
            "goal_failure_rate": goal_fail if goal_fail is not None else "",
            "failure goal": "" if goal_fail is None else ("met" if mean_fail <= goal_fail else "not met"),
        })
    return out


def env_steps_in_all(repo, run):
    """Env steps behind a run directory (relative to the repo): its training's, plus those of
    every refinement on the way to it (a refined run's refine.json names its source)."""
    rf = repo / run / "refine.json"
    if rf.exists():
        r = json.loads(rf.read_text())
        return r["env_steps"] + env_steps_in_all(repo, r["run"])
    if pathlib.Path(run).name == "best":  # a best-evaluated policy: its training went on to the run's end
        run = pathlib.Path(run).parent
    return json.loads((repo / run / "eval_100.json").read_text())["policy_env_steps"]


def tokens_and_pairs(d, r):
    """What a refined run's tokens and pairs carry beyond its source's: the provisional action (in
    its config either way, with its passes) and the mirror images (averages and ensembles: the
    members')."""
    config = (d / "config.yaml").read_text()
    passes = re.search(r"^agsp_provisional_passes: (\d+)", config, re.M)
    out = []
    if "agsp_provisional_action: true" in config:
        k = int(passes.group(1)) if passes else 1
        out.append("provisional action" + (f" ({k} passes)" if k > 1 else ""))
    if r.get("mirror", False):
        out.append("mirror images")
    return ", ".join(out) or "-"


def refined_rows(root):
    """The refined runs (results/refined/, scripts/refine_runs) beside the runs they came from."""
    out = []
    for d in sorted(root.glob("refined/ant*/*/seed*")):
        ev, rf = d / "eval_100.json", d / "refine.json"
        if not (ev.exists() and rf.exists()):
            continue
        r = json.loads(rf.read_text())
        orig = root.parent / r["run"] / "eval_100.json"  # refine.json's run is relative to the repo
        if not orig.exists():
            continue
        e, o = json.loads(ev.read_text()), json.loads(orig.read_text())
        pe, po = e["prediction"], o["prediction"]
        out.append({
            "legs": e["legs"], "refined run": d.parts[-2], "seed": int(d.parts[-1][4:]),
            "refine episodes / env steps / buffer pairs / updates":
                f"{r['episodes']} / {r['env_steps']} / {r.get('buffer_pairs', 0)} / {r['updates']}"
                + (f" (weights averaged from {r['swa_from']} every {r['swa_every']})"
                   if r.get("swa_snapshots") else ""),
            # what the tokens and pairs carry beyond the run's own (averages and ensembles: the
            # members'; the provisional action is in the refined run's config either way)
            "tokens / pairs": tokens_and_pairs(d, r),
            "noise": r["noise"] if r["episodes"] > 0 else "-",
            # records before the lr / batch options trained with the run's (1e-3 / 64 in every
            # committed config)
            "lr / batch": (f"average of {len(r['average_of'])} refinements" if "average_of" in r
                           else f"ensemble of {len(r['ensemble_of'])} refinements"
                           if "ensemble_of" in r
                           else f"{r['lr']:g} / {r['batch']}" if "lr" in r else "run's"),
            "env steps in all": env_steps_in_all(root.parent, d.relative_to(root.parent)),
            "within_30 run -> refined": f"{po['within_30']:.4f} -> {pe['within_30']:.4f}",
            "within_30_l2 run -> refined": f"{po.get('within_30_l2', float('nan')):.4f} -> {pe['within_30_l2']:.4f}",
            "r2_mean run -> refined": f"{sum(po['r2']) / 3:.4f} -> {sum(pe['r2']) / 3:.4f}",
            "zero / last r2_mean": f"{pe['zero']['r2_mean']:.4f} / {pe['last']['r2_mean']:.4f}",
            "mean_return run -> refined": f"{o['mean_return']:.1f} -> {e['mean_return']:.1f}",
            "failure_rate run -> refined": f"{o['failure_rate']:.2f} -> {e['failure_rate']:.2f}",
            "scored_steps": pe["scored_steps"],
        })
    return out


def table(rows, cols):
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        out.append("| " + " | ".join(str(r.get(c, "")) for c in cols) + " |")
    return "\n".join(out)


def second_eval_rows(root):
    """Runs evaluated again on other episodes (eval_100_seed<S>.json beside eval_100.json, e.g.
    agsp_eval --episodes 100 --seed 5000000): the first evaluation's numbers beside the second's,
    so a recipe picked by its score on the first 100 episodes is checked on episodes it never saw."""
    out = []
    for f in sorted(root.glob("**/seed*/eval_100_seed*.json")):
        d = f.parent
        if not (d / "eval_100.json").exists():
            continue
        a, b = json.loads((d / "eval_100.json").read_text()), json.loads(f.read_text())
        if "prediction" not in a or "prediction" not in b:
            continue
        pa, pb = a["prediction"], b["prediction"]
        out.append({
            "run": str(d.parent.relative_to(root)), "seed": int(d.name[4:]),
            "episodes (env seeds)": f"{b['episodes']} ({b['seed']}-{b['seed'] + b['episodes'] - 1})",
            "within_30 first -> second": f"{pa['within_30']:.4f} -> {pb['within_30']:.4f}",
            "within_30_l2 first -> second": f"{pa['within_30_l2']:.4f} -> {pb['within_30_l2']:.4f}",
            "scored_steps second": pb["scored_steps"],
            "r2_mean first -> second": f"{sum(pa['r2']) / 3:.4f} -> {sum(pb['r2']) / 3:.4f}",
            "failure_rate first -> second": f"{a['failure_rate']:.2f} -> {b['failure_rate']:.2f}",
        })
    return out


def eval_set_rows(root):
    """Refined recipes evaluated on more than one set of 100 episodes: the cell's within 30% on
    each set (mean over seeds, and pooled over the seeds' scored steps) and over all sets, for
    recipes whose every seed has that set."""
    out = []
    for recipe in sorted({d.parent for d in root.glob("refined/ant*/*/seed*")}):
        seeds = sorted(d for d in recipe.glob("seed*") if (d / "eval_100.json").exists())
        if not seeds:
            continue
        names = set.intersection(*({f.name for f in d.glob("eval_100*.json")} for d in seeds))
        if len(names) < 2:
            continue
        names = sorted(names, key=lambda n: (n != "eval_100.json", n))
        total_w = total_s = 0.0
        cells = []
        for n in names:
            preds = [json.loads((d / n).read_text())["prediction"] for d in seeds]
            w = sum(p["within_30"] * p["scored_steps"] for p in preds)
            sc = sum(p["scored_steps"] for p in preds)
            total_w, total_s = total_w + w, total_s + sc
            first = json.loads((seeds[0] / n).read_text())
            cells.append(f"{first['seed']}: {sum(p['within_30'] for p in preds) / len(preds):.4f} "
                         f"({w / sc:.4f})")
        out.append({
            "legs": int(recipe.parent.name[3:]), "refined run": recipe.name, "seeds": len(seeds),
            "within_30 per evaluation set, env seeds from: mean over seeds (pooled)": "; ".join(cells),
            "episodes in all": 100 * len(names) * len(seeds),
            "within_30 pooled over all sets": f"{total_w / total_s:.4f}",
        })
    return out


def main(root):
    root = pathlib.Path(root)
    runs = sorted(p for p in root.glob("ant*/*/seed*") if (p / "metrics.csv").exists())
    rows = [r for r in (summarize(p) for p in runs) if r]
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(root / "summary.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    runs_table = table(rows, ["legs", "method", "seed", "env_steps", "episodes", "wall_min", "updates_per_s",
                              "eval_return_200k", "best_eval_return", "final_eval_return",
                              "first_success_steps", "first_success_episodes"])
    eval_table = table([r for r in rows if "eval100_mean_return" in r],
                       ["legs", "method", "seed", "eval100_episodes", "eval100_mean_return", "eval100_std_return",
                        "eval100_failure_rate", "eval100_early_termination_rate", "eval100_mean_forward_velocity",
                        "eval100_mean_forward", "eval100_mean_healthy", "eval100_mean_ctrl", "eval100_mean_contact"])
    best_table = table([r for r in rows if "best100_mean_return" in r],
                       ["legs", "method", "seed", "best100_policy_env_steps", "best100_mean_return",
                        "best100_failure_rate", "best100_early_termination_rate", "best100_mean_forward_velocity"])
    pred_table = table([r for r in rows if "pred_r2_mean" in r],
                       ["legs", "method", "seed", "pred_normalized_error", "pred_within_30", "pred_within_30_l2",
                        "pred_scored_steps", "pred_r2_mean", "zero_r2_mean", "last_r2_mean"])
    trace_table = table([r for r in rows if "trace_steps" in r],
                        ["legs", "method", "seed", "trace_steps", "trace_median_error", "trace_within_30",
                         "trace_within_50", "trace_within_100", "trace_within_30_larger_half", "trace_within_30_l2",
                         "trace_scored"])
    groups = {}
    for r in rows:
        groups.setdefault((r["legs"], r["method"]), []).append(r)
    agg = []
    for (legs, method), rs in sorted(groups.items()):
        rs = [r for r in rs if "eval100_mean_return" in r]  # finished runs only (evaluated)
        if not rs:
            continue
        def ms(key):
            v = [float(r[key]) for r in rs if r.get(key, "") != ""]
            if not v:
                return ""
            return f"{statistics.mean(v):.1f} +- {statistics.pstdev(v):.1f}" if len(v) > 1 else f"{v[0]:.1f}"
        agg.append({"legs": legs, "method": method, "seeds": len(rs), "best_eval_return": ms("best_eval_return"),
                    "final_eval_return": ms("final_eval_return"),
                    "seeds_reaching_1500": sum(1 for r in rs if r["first_success_steps"] != ""),
                    "eval100_failure_rate": ms("eval100_failure_rate"), "wall_min": ms("wall_min")})
    agg_table = table(agg, ["legs", "method", "seeds", "best_eval_return", "final_eval_return",
                            "seeds_reaching_1500", "eval100_failure_rate", "wall_min"])
    rr = refined_rows(root)
    refined_table = table(rr, list(rr[0].keys())) if rr else "(no refined runs)"
    se = second_eval_rows(root)
    second_table = table(se, list(se[0].keys())) if se else "(no second evaluations)"
    es = eval_set_rows(root)
    sets_table = table(es, list(es[0].keys())) if es else "(no recipe evaluated on several sets)"
    g = goals_rows(rows)
    goals_table = table(g, list(g[0].keys())) if g else "(no evaluated runs)"
    text = ("<!-- AUTO-TABLES: written by scripts/summarize_results.py from the runs' CSV/JSON; do not edit -->\n"
            "### Against the thesis and the goals (finished, evaluated runs; failure rate over 100 "
            "randomized-start episodes: terminated early or return < 1500)\n\n" + goals_table + "\n\n"
            "### Per method (mean +- std over the finished, evaluated seeds)\n\n" + agg_table + "\n\n### Per run (training; a run with fewer env steps than its budget is still running)\n\n" + runs_table +
            "\n\n### Per run (agsp_eval --episodes 100 --seed 0)\n\n" + eval_table +
            "\n\n### The best-evaluated policy of each run (run_dir/best/, agsp_eval --episodes 100 --seed 0)\n\n" +
            best_table +
            "\n\n### AGSP prediction in the 100-episode evaluations (R^2 mean over x, y, z; zero / last: naive "
            "predictors on the same steps)\n\n" + pred_table +
            "\n\n### Refined predictors (scripts/refine_runs: agsp_refine_predictor on the final policy, then "
            "agsp_eval --episodes 100 --seed 0 of the policy with the refined predictor in its dV slots; the "
            "refinement's env steps are extra, not in the run's budget; buffer pairs: the newest pairs of the "
            "training's own buffer, no env steps)\n\n" + refined_table +
            "\n\n### A second evaluation on other episodes (eval_100_seed<S>.json: agsp_eval --episodes 100 "
            "--seed S, env seeds no training, refinement or first evaluation of these runs used)\n\n" +
            second_table +
            "\n\n### Refined recipes on every evaluation set (cells whose every seed has the set; env seeds "
            "from: the set's first episode's)\n\n" + sets_table +
            "\n\n### How AGSP's normalized error is distributed (the first evaluation episode, dv_trace.csv; "
            "larger half: the steps whose true |dV| is at or above the episode's median)\n\n" + trace_table +
            "\n<!-- END AUTO-TABLES -->")
    readme = root / "README.md"
    old = readme.read_text() if readme.exists() else "# Results\n\n<!-- AUTO-TABLES -->\n<!-- END AUTO-TABLES -->\n"
    start = old.find("<!-- AUTO-TABLES")
    end = old.find("<!-- END AUTO-TABLES -->")
    if start < 0 or end < 0:
        old, start, end = old + "\n<!-- AUTO-TABLES -->\n<!-- END AUTO-TABLES -->\n", None, None
        start, end = old.find("<!-- AUTO-TABLES"), old.find("<!-- END AUTO-TABLES -->")
    new = old[:start] + text + old[end + len("<!-- END AUTO-TABLES -->"):]
    # Predictor study tables, one per JSON in results/predictor_study/.
    ps, pe = new.find("<!-- PREDICTOR-TABLE"), new.find("<!-- END PREDICTOR-TABLE -->")
    if ps >= 0 and pe >= 0:
        parts = []
        for f in sorted((root / "predictor_study").glob("*.json")):
            study = json.loads(f.read_text())
            srows = [r for r in study["results"] if "predictor" in r]
            for r in srows:
                r["r2 x / y / z"] = " / ".join(f"{v:.3f}" for v in r["r2"])
                r["mae x / y / z"] = " / ".join(f"{v:.3f}" for v in r["mae"])
            # What sets the study apart from the default settings, for its caption.
            noise = study.get("noise", 0.1)
            notes = "; **oracle**: the window holds a_t (not causal, a diagnostic)" if study.get("oracle_action") else ""
            if study.get("foot_force"):
                notes += "; tokens with the feet's contact forces (`--foot-force`)"
            if study.get("loss", "mse") != "mse":
                notes += f"; supervised loss `{study['loss']}`"
            if study.get("d_model", 32) != 32:
                notes += f"; width {study['d_model']}"
            if study.get("lr", 1e-3) != 1e-3 or study.get("batch", 256) != 256:
                notes += f"; lr {study.get('lr', 1e-3):g}, batch {study.get('batch', 256)}"
            if study.get("run_predictor"):
                notes += "; the run's own predictor fills the policy's dV slots (`--run-predictor`, row `run_predictor`)"
            if study.get("fine_tune"):
                notes += "; the transformer starts from the run's predictor (`--fine-tune`)"
            if study.get("ema", 0):
                notes += f"; weights averaged (`--ema {study['ema']:g}`)"
            if study.get("test_noise", noise) != noise:
                notes += f"; held-out episodes with exploration noise {study['test_noise']:g} (training episodes {noise:g})"
            parts.append(f"`{f.name}` ({study['train_steps']} training, {study['test_steps']} held-out steps, "
                         f"{study['updates']} updates; `*_train_set` rows are in-sample{notes}):\n\n" +
                         table(srows, ["predictor", "steps", "normalized_error", "within_30", "r2 x / y / z",
                                      "r2_mean", "mae x / y / z"]))
        new = new[:ps] + "<!-- PREDICTOR-TABLE: written by scripts/summarize_results.py -->\n" + "\n\n".join(parts) + \
            "\n" + new[pe:]
    readme.write_text(new)
    print(f"summarized {len(rows)} runs into {root / 'summary.csv'} and {readme}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results")
