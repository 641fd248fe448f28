#!/usr/bin/env python3
"""Plots of the committed runs (results/ant<N>/<method>/seed<S>/) into results/plots/:

  training_ant<N>.png    evaluation return vs env steps, mean over seeds and min-max band, per method
  prediction_ant<N>.png  AGSP's within-30% and R^2 in the training's evaluations (prediction.csv), same form
  failure_rate.png       100-episode failure rate per leg count and method (mean over seeds, seeds as dots)
  reward_components.png  mean per-episode forward, healthy, ctrl, contact of the 100-episode evaluations
  dv_trace_ant<N>_agsp_seed<S>.png  true vs AGSP-predicted torso dV over one evaluation episode, for agsp
                         runs that have a dv_trace.csv (agsp_eval --run RUN --episodes 1 --seed 0
                         --dv-trace RUN/dv_trace.csv; not kept in the committed runs)

Only the canonical methods (centralized, baseline, agsp) are plotted. Every value comes from the runs'
CSV/JSON files (eval.csv, prediction.csv, eval_100.json, dv_trace.csv).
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


METHODS = ("centralized", "baseline", "agsp")


def runs(root):
    out = collections.defaultdict(list)  # (legs, method) -> [run dirs]
    for run in sorted(root.glob("ant*/*/seed*")):
        if run.parts[-2] in METHODS and (run / "eval.csv").exists():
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
    """Failure rate per cell, stacked by cause (agsp_eval's "failures"), the seeds as dots and
    the thesis's rate as a red line."""
    causes = (("torso_above_range", "torso above 1.0", "C3"), ("torso_below_range", "torso below 0.2", "C1"),
              ("non_finite", "non-finite", "C4"), ("low_return", "low return (< 1500)", "C7"))
    cells = [(k, [json.load(open(d / "eval_100.json")) for d in v if (d / "eval_100.json").exists()])
             for k, v in sorted(groups.items())]
    cells = [(k, e) for k, e in cells if e]
    fig, ax = plt.subplots(figsize=(max(5, 1.1 * len(cells)), 4))
    labelled = set()
    for i, ((legs, method), evals) in enumerate(cells):
        episodes = sum(e["episodes"] for e in evals)
        bottom = 0.0
        for key, label, color in causes:
            n = sum(e.get("failures", {}).get(key, 0) for e in evals)
            if n:
                ax.bar(i, n / episodes, bottom=bottom, color=color,
                       label=None if label in labelled else label)
                labelled.add(label)
                bottom += n / episodes
        if not any("failures" in e for e in evals):  # an evaluation without the causes
            ax.bar(i, sum(e["failure_rate"] for e in evals) / len(evals), color="C0")
        rates = [e["failure_rate"] for e in evals]
        ax.plot([i] * len(rates), rates, "k.", ms=5)
        ref = THESIS_FAILURE.get((legs, method))
        if ref is not None:
            ax.plot([i - 0.4, i + 0.4], [ref, ref], "r-", lw=2,
                    label=None if "thesis" in labelled else "thesis")
            labelled.add("thesis")
    ax.set_xticks(range(len(cells)))
    ax.set_xticklabels(["ant%d\n%s" % k for k, _ in cells], fontsize=8)
    ax.set_ylabel("failure rate (100 episodes per seed)")
    ax.set_ylim(0, 1.05)
    ax.set_title("failure rate by cause (bars: all seeds' episodes; dots: seeds; red: thesis)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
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
    for (legs, method), dirs in sorted(groups.items()):
        for d in dirs:
            if (d / "dv_trace.csv").exists():
                dv_trace(d / "dv_trace.csv", plots / ("dv_trace_ant%d_%s_%s.png" % (legs, method, d.name)),
                         "ant%d %s %s: torso dV over the first evaluation episode" % (legs, method, d.name))
    print("plots in %s" % plots)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results")
