#!/usr/bin/env python3
"""Plots of the committed runs (results/ant<N>/<method>/seed<S>/) into results/plots/:

  training_ant<N>.png    evaluation return vs env steps, mean over seeds and min-max band, per method
  prediction_ant<N>.png  AGSP's within-30% and R^2 in the training's evaluations (prediction.csv), same form
  failure_rate.png       100-episode failure rate per leg count and method (mean over seeds, seeds as dots)
  reward_components.png  mean per-episode forward, healthy, ctrl, contact of the 100-episode evaluations
  dv_trace_ant<N>.png    true vs AGSP-predicted torso dV over one evaluation episode (agsp runs with dv_trace.csv)
  refined_beyond_budget.png  within 30% of refined predictors whose rollouts go past the baseline's budget
  refined_within_budget.png  cell means of training + refinement held to the baseline's env-step budget

Every value comes from the runs' CSV/JSON files (eval.csv, prediction.csv, eval_100.json, dv_trace.csv).
usage: scripts/plot_results.py [results_dir]
"""
import collections
import csv
import json
import pathlib
import textwrap
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

THESIS_FAILURE = {(4, "baseline"): 0.06, (4, "agsp"): 0.03, (8, "baseline"): 0.84, (8, "agsp"): 0.35}


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def runs(root):
    out = collections.defaultdict(list)  # (legs, method) -> [run dirs]
    for run in sorted(root.glob("ant*/*/seed*")):
        if (run / "eval.csv").exists():
            out[(int(run.parts[-3][3:]), run.parts[-2])].append(run)
    return out


def mean_band(ax, groups, legs, csv_name, value):
    """Plots value(row) of every finished run's csv_name against env steps: mean over seeds and
    the min-max band, one line per method; returns whether anything was drawn."""
    drawn = False
    for (l, method), dirs in sorted(groups.items()):
        dirs = [d for d in dirs if (d / "eval_100.json").exists() and (d / csv_name).exists()]  # finished runs
        if l != legs or not dirs:
            continue
        curves = [{int(r["env_steps"]): value(r) for r in read_csv(d / csv_name)} for d in dirs]
        steps = sorted(set.intersection(*[set(c) for c in curves]))
        if not steps:
            continue
        vals = [[c[s] for c in curves] for s in steps]
        mean = [sum(v) / len(v) for v in vals]
        line, = ax.plot(steps, mean, label="%s (%d seed%s)" % (method, len(dirs), "s" if len(dirs) > 1 else ""))
        if len(dirs) > 1:
            ax.fill_between(steps, [min(v) for v in vals], [max(v) for v in vals], alpha=0.15, color=line.get_color())
        drawn = True
    return drawn


def training_curves(groups, legs, out):
    fig, ax = plt.subplots(figsize=(7, 4.2))
    mean_band(ax, groups, legs, "eval.csv", lambda r: float(r["mean_return"]))
    ax.axhline(1500, color="grey", ls="--", lw=0.8, label="success (1500)")
    ax.set_xlabel("env steps")
    ax.set_ylabel("evaluation return (5 episodes)")
    ax.set_title("ant%d: training curves (mean, min-max over seeds)" % legs)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def prediction_curves(groups, legs, out):
    """AGSP's accuracy in each 5-episode evaluation (prediction.csv): within 30% and mean R^2."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    if not mean_band(a, groups, legs, "prediction.csv", lambda r: float(r["within_30"])):
        plt.close(fig)
        return
    mean_band(b, groups, legs, "prediction.csv", lambda r: (float(r["r2_x"]) + float(r["r2_y"]) + float(r["r2_z"])) / 3)
    a.axhline(0.5, color="grey", ls="--", lw=0.8, label="half of the steps")
    a.set_ylabel("fraction of steps within 30% of the true dV")
    b.set_ylabel("R^2, mean over x, y, z")
    b.set_ylim(-1, 1)
    for ax in (a, b):
        ax.set_xlabel("env steps")
        ax.legend(fontsize=8)
    fig.suptitle("ant%d: AGSP prediction in the training's evaluations (mean, min-max over seeds)" % legs)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def failure_bars(groups, out):
    cells = [(k, [json.load(open(d / "eval_100.json")) for d in v if (d / "eval_100.json").exists()])
             for k, v in sorted(groups.items())]
    cells = [(k, e) for k, e in cells if e]
    fig, ax = plt.subplots(figsize=(max(5, 1.1 * len(cells)), 4))
    for i, ((legs, method), evals) in enumerate(cells):
        rates = [e["failure_rate"] for e in evals]
        ax.bar(i, sum(rates) / len(rates), color="C%d" % (legs // 4))
        ax.plot([i] * len(rates), rates, "k.", ms=5)
        ref = THESIS_FAILURE.get((legs, method.split("-")[0]))
        if ref is not None:
            ax.plot([i - 0.4, i + 0.4], [ref, ref], "r-", lw=2)
    ax.set_xticks(range(len(cells)))
    ax.set_xticklabels(["ant%d\n%s" % k for k, _ in cells], fontsize=8)
    ax.set_ylabel("failure rate (100 episodes)")
    ax.set_ylim(0, 1.05)
    ax.set_title("failure rate: bars mean over seeds, dots seeds, red: thesis")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def reward_components(groups, out):
    names = ["mean_forward", "mean_healthy", "mean_ctrl", "mean_contact"]
    cells = []
    for k, dirs in sorted(groups.items()):
        evals = [json.load(open(d / "eval_100.json")) for d in dirs if (d / "eval_100.json").exists()]
        if evals:
            cells.append((k, [sum(e[n] for e in evals) / len(evals) for n in names]))
    fig, ax = plt.subplots(figsize=(max(6, 1.3 * len(cells)), 4))
    width = 0.8 / len(names)
    for j, n in enumerate(names):
        ax.bar([i + j * width for i in range(len(cells))], [c[1][j] for c in cells], width,
               label=n.replace("mean_", "") + (" (cost)" if n in ("mean_ctrl", "mean_contact") else ""))
    ax.set_xticks([i + 0.4 - width / 2 for i in range(len(cells))])
    ax.set_xticklabels(["ant%d\n%s" % c[0] for c in cells], fontsize=8)
    ax.set_ylabel("per-episode sum (100-episode mean)")
    ax.set_title("reward components")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def dv_trace(path, out, title):
    rows = read_csv(path)[:300]
    fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    steps = [int(r["step"]) for r in rows]
    for ax, c in zip(axes, "xyz"):
        ax.plot(steps, [float(r["true_dv" + c]) for r in rows], "k-", lw=1, label="true")
        ax.plot(steps, [float(r["pred_dv" + c]) for r in rows], "r-", lw=1, label="AGSP")
        ax.set_ylabel("dv%s [m/s]" % c)
    axes[0].legend(fontsize=8)
    axes[0].set_title(textwrap.fill(title, 80), fontsize=10)  # long run tags would be cut off
    axes[-1].set_xlabel("control step")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def baseline_budget(root, legs):
    """env steps of the leg count's baseline-joint runs (the budget a within-budget AGSP run keeps to)."""
    steps = [json.load(open(e)).get("policy_env_steps", 0)
             for e in root.glob("ant%d/baseline-joint/seed*/eval_100.json" % legs)]
    return max(steps) if steps else None


def refinements(root):
    """Every evaluated refined run: (legs, recipe dir, seed dir, source run, extra env steps, records)."""
    out = []
    for d in sorted(root.glob("refined/ant*/*/seed*")):
        if not ((d / "eval_100.json").exists() and (d / "refine.json").exists()):
            continue
        extra, src, records = 0, d, []
        while (src / "refine.json").exists():  # a refined run's source may be refined itself
            r = json.load(open(src / "refine.json"))
            extra += r["env_steps"]
            records.append(r)
            src = root.parent / r["run"]
        if (src / "eval_100.json").exists():
            out.append((int(d.parts[-3][3:]), d.parts[-2], d, src, extra, records))
    return out


def policy_steps(run):
    return json.load(open(run / "eval_100.json"))["policy_env_steps"]


def refined_bars(root, out):
    """within 30% of each run's own predictor against its refinements beyond the budget."""
    origins = collections.OrderedDict()
    for legs, recipe, d, src, extra, _ in refinements(root):
        budget = baseline_budget(root, legs)
        if budget is not None and policy_steps(src) + extra <= budget:
            continue  # refined_within_budget.png
        tag = recipe[len(src.parts[-2]):].lstrip("-") or "refined"
        origins.setdefault(src, []).append((tag, extra, json.load(open(d / "eval_100.json"))))
    if not origins:
        return
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(origins)), 4))
    x = 0
    ticks, labels = [], []
    for src, refs in origins.items():
        base = json.load(open(src / "eval_100.json"))["prediction"]["within_30"]
        ax.bar(x, base, color="0.6", label="the run's own predictor" if not ticks else None)
        for j, (tag, extra, e) in enumerate(refs):
            ax.bar(x + 1 + j, e["prediction"]["within_30"], color="C%d" % (j + 1))
            ax.text(x + 1 + j, e["prediction"]["within_30"] + 0.01, "%s\n+%dk" % (tag, extra // 1000),
                    ha="center", fontsize=6)
        ticks.append(x + len(refs) / 2)
        labels.append("%s %s\n%s" % (src.parts[-3], src.name, textwrap.fill(src.parts[-2], 22)))
        x += len(refs) + 2
    ax.axhline(0.5, color="r", lw=1, ls="--")
    ax.set_xticks(ticks)
    ax.set_xticklabels(labels, fontsize=6)
    ax.set_ylabel("within 30% (L1), 100 closed-loop episodes")
    ax.set_ylim(0, 0.8)
    ax.set_title("refined beyond the budget (labels: refinement, extra env steps); red: half of the steps",
                 fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def recipe_label(policy_k, records):
    """What a within-budget refinement did, from its refine.json records (newest first)."""
    r = records[0]
    parts = ["%dk policy" % policy_k]
    if r.get("env_steps"):
        parts.append("+ %dk rollouts%s" % (r["env_steps"] // 1000, ", noise 0" if r.get("noise") == 0 else ""))
    if r.get("buffer_pairs"):
        parts.append("+ newest %dk\ntraining pairs" % (r["buffer_pairs"] // 1000))
    if "average_of" in r:
        parts.append("average of %d\nrefinements" % len(r["average_of"]))
    else:
        parts.append("%d updates" % r["updates"] + (", lr %g" % r["lr"] if "lr" in r else ""))
    if r.get("swa_snapshots"):
        parts.append("weights averaged\nfrom %dk" % (r["swa_from"] // 1000))
    return "\n".join(parts)


def refined_within_budget(root, out):
    """Cell means (seeds as dots) of the refinements that keep to the baseline's env-step budget,
    beside the full-budget training of the same recipe alone."""
    cells = collections.OrderedDict()  # (legs, recipe) -> [(seed, within_30, policy k, records, source run)]
    for legs, recipe, d, src, extra, records in refinements(root):
        budget = baseline_budget(root, legs)
        if budget is None or policy_steps(src) + extra > budget:
            continue
        w = json.load(open(d / "eval_100.json"))["prediction"]["within_30"]
        cells.setdefault((legs, recipe), []).append((d.name, w, policy_steps(src) // 1000, records, src))
    if not cells:
        return
    # The reference: the training alone at the full budget, the longest method name that the
    # refinements' sources start with (agsp-joint-...-warm25k for agsp-joint-...-warm25k-256k).
    refs = collections.OrderedDict()
    for (legs, _), rows in cells.items():
        budget = baseline_budget(root, legs)
        for *_, src in rows:
            names = [m.name for m in (root / ("ant%d" % legs)).iterdir()
                     if src.parts[-2].startswith(m.name)]
            for name in sorted(names, key=len, reverse=True):
                evals = sorted((root / ("ant%d" % legs) / name).glob("seed*/eval_100.json"))
                if evals and all(json.load(open(e))["policy_env_steps"] == budget for e in evals):
                    refs[(legs, name)] = [(e.parent.name, json.load(open(e))["prediction"]["within_30"])
                                          for e in evals]
                    break
    legs_list = sorted({k[0] for k in cells})
    fig, axes = plt.subplots(1, len(legs_list), squeeze=False,
                             figsize=(sum(1.1 * (1 + sum(1 for k in cells if k[0] == n)) for n in legs_list) + 2, 4.5),
                             gridspec_kw={"width_ratios": [1 + sum(1 for k in cells if k[0] == n) for n in legs_list]})
    for ax, legs in zip(axes[0], legs_list):
        bars = [("%s alone\n%dk (full budget)" % (textwrap.fill(n, 20), baseline_budget(root, legs) // 1000),
                 v, "0.6") for (l, n), v in refs.items() if l == legs]
        for (l, recipe), rows in cells.items():
            if l == legs:
                bars.append((recipe_label(rows[0][2], rows[0][3]), [(s, w) for s, w, *_ in rows], "C0"))
        for x, (label, seeds, color) in enumerate(bars):
            ws = [w for _, w in seeds]
            mean = sum(ws) / len(ws)
            ax.bar(x, mean, color=color)
            ax.plot([x] * len(ws), ws, "k.", ms=4)
            ax.text(x, 0.02, "%.1f%%\n(%d seeds)" % (100 * mean, len(ws)), ha="center", fontsize=7,
                    color="w")
        ax.axhline(0.5, color="r", lw=1, ls="--")
        ax.set_xticks(range(len(bars)))
        ax.set_xticklabels([b[0] for b in bars], fontsize=5.5, rotation=0)
        ax.set_ylim(0, 0.7)
        ax.set_title("ant%d, %dk env steps in all" % (legs, baseline_budget(root, legs) // 1000), fontsize=9)
    axes[0][0].set_ylabel("within 30% (L1), 100 closed-loop episodes\n(bar: mean over seeds, dots: seeds)")
    fig.suptitle("within the baseline's budget: training + refinement; red: half of the steps", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(root):
    root = pathlib.Path(root)
    plots = root / "plots"
    plots.mkdir(exist_ok=True)
    groups = runs(root)
    for legs in sorted({k[0] for k, v in groups.items() if any((d / "eval_100.json").exists() for d in v)}):
        training_curves(groups, legs, plots / ("training_ant%d.png" % legs))
        prediction_curves(groups, legs, plots / ("prediction_ant%d.png" % legs))
    failure_bars(groups, plots / "failure_rate.png")
    reward_components(groups, plots / "reward_components.png")
    refined_bars(root, plots / "refined_beyond_budget.png")
    refined_within_budget(root, plots / "refined_within_budget.png")
    for (legs, method), dirs in sorted(groups.items()):
        for d in dirs:
            if (d / "dv_trace.csv").exists():
                dv_trace(d / "dv_trace.csv", plots / ("dv_trace_ant%d_%s_%s.png" % (legs, method, d.name)),
                         "ant%d %s %s: torso dV over the first evaluation episode" % (legs, method, d.name))
    print("plots in %s" % plots)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results")
