#!/usr/bin/env python3
"""Figures of `vild experiment report` (called by it; python3 + matplotlib, Agg backend).

usage: report_plots.py REPORT_DIR

Reads REPORT_DIR/{meta.json,curves.csv,covariance.csv,contexts.csv} (written by the report) and
writes REPORT_DIR/figures/<figure>_<task>.{png,svg}:
  curves_<task>      learning curves: mean over seeds with a standard-error band, x = env steps,
                     a 10-point running mean as the paper's plots (Figures 2, 3, 5, 8 style);
                     dashed beneath each method, the authors' runs of the same cell
                     (reference_curves.csv, when the report found them)
  covariance_<task>  final estimated covariance C_omega(k) per demonstrator against the true
                     sigma_k^2, log-log, mean +- s.e. over seeds (Figure 6 style)
  contexts_<task>_<method>  InfoGAIL's per-context curves (Figure 4 style)
Needs only the standard library and matplotlib (numpy comes with it).
"""
import csv
import json
import math
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_rows(path):
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def running_mean(values, window):
    """trailing running mean over up to `window` points (the paper's plot_il.py smoothing)"""
    out = []
    for i in range(len(values)):
        seg = [v for v in values[max(0, i - window + 1): i + 1] if not math.isnan(v)]
        out.append(sum(seg) / len(seg) if seg else math.nan)
    return out


def save(fig, figdir, stem):
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(figdir, f"{stem}.{ext}"), dpi=120 if ext == "png" else None,
                    bbox_inches="tight")
    plt.close(fig)
    return stem


def mean_band(rs, smoothing):
    """x, running-mean y and s.e. of one aggregated curve (rows of step, n, mean, se)"""
    rs = sorted(rs, key=lambda r: num(r["step"]))
    x = [num(r["step"]) for r in rs]
    # the paper's 10-point running mean is for 1001 points; short runs are shown unsmoothed
    win = min(smoothing, max(1, len(rs) // 20))
    y = running_mean([num(r["mean"]) for r in rs], win)
    se = running_mean([num(r["se"]) for r in rs], win)
    n = max(int(num(r["n"])) for r in rs)
    return x, y, se, n, win


def plot_curves(rows, tasks, methods, smoothing, figdir, title_prefix, x_label="env steps",
                ref_rows=()):
    made = []
    by = defaultdict(list)
    for r in rows:
        by[(r["task"], r["method"])].append(r)
    ref = defaultdict(list)
    for r in ref_rows:
        ref[(r["task"], r["method"])].append(r)
    for tid, tname in tasks:
        series = [(m, mname, by.get((tid, m), [])) for m, mname in methods]
        series = [s for s in series if s[2]]
        if not series:
            continue
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for m, mname, rs in series:
            x, y, se, n, win = mean_band(rs, smoothing)
            line, = ax.plot(x, y, label=f"{mname} ({n} seed{'s' if n != 1 else ''})", linewidth=1.5)
            lo = [a - b for a, b in zip(y, se)]
            hi = [a + b for a, b in zip(y, se)]
            ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
            if ref.get((tid, m)):
                # the authors' runs of the same cell (reference_curves.csv): dashed, same colour
                rx, ry, rse, rn, _ = mean_band(ref[(tid, m)], smoothing)
                ax.plot(rx, ry, linestyle="--", color=line.get_color(), linewidth=1.0,
                        label=f"authors' {mname} ({rn} seed{'s' if rn != 1 else ''})")
                ax.fill_between(rx, [a - b for a, b in zip(ry, rse)],
                                [a + b for a, b in zip(ry, rse)], color=line.get_color(),
                                alpha=0.08, linewidth=0)
        ax.set_xlabel(x_label)
        ax.set_ylabel("average return (true reward)" + (f"; {win}-point running mean" if win > 1 else ""))
        ax.set_title(f"{title_prefix}{tname}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        made.append(save(fig, figdir, f"curves_{tid}"))
    return made


def plot_covariance(rows, tasks, methods, figdir):
    made = []
    by = defaultdict(list)
    for r in rows:
        by[(r["task"], r["method"])].append(r)
    for tid, tname in tasks:
        series = [(m, mname, by.get((tid, m), [])) for m, mname in methods]
        series = [s for s in series if s[2]]
        if not series:
            continue
        fig, ax = plt.subplots(figsize=(5.2, 4.4))
        all_true = []
        known_truth = False
        for m, mname, rs in series:
            rs = sorted(rs, key=lambda r: int(r["k"]))
            truth = [num(r["cov_true"]) for r in rs]
            est = [num(r["estimate_mean"]) for r in rs]
            se = [0.0 if math.isnan(num(r["estimate_se"])) else num(r["estimate_se"]) for r in rs]
            rho = num(rs[0]["spearman_mean"])
            label = mname + (f" (Spearman {rho:.2f})" if not math.isnan(rho) else "")
            if all(not math.isnan(t) for t in truth):
                known_truth = True
                all_true += truth
                ax.errorbar(truth, est, yerr=se, marker="o", capsize=3, label=label)
            else:  # truth unknown (e.g. SDNTN): plot against the demonstrator index
                ax.errorbar([int(r["k"]) for r in rs], est, yerr=se, marker="o", capsize=3, label=label)
        if known_truth:
            lo, hi = min(all_true), max(all_true)
            ax.plot([lo, hi], [lo, hi], "k--", linewidth=1, label="estimate = truth")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel(r"true covariance $\sigma_k^2$")
        else:
            ax.set_yscale("log")
            ax.set_xlabel("demonstrator k (increasing noise level)")
        ax.set_ylabel(r"estimated covariance $C_\omega(k)$")
        ax.set_title(f"{tname}: covariance estimates")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="best")
        made.append(save(fig, figdir, f"covariance_{tid}"))
    return made


def plot_contexts(rows, tasks, methods, smoothing, figdir):
    made = []
    by = defaultdict(lambda: defaultdict(list))
    for r in rows:
        by[(r["task"], r["method"])][r["context"]].append(r)
    for tid, tname in tasks:
        for m, mname in methods:
            ctxs = by.get((tid, m))
            if not ctxs:
                continue
            fig, ax = plt.subplots(figsize=(6.4, 4.2))
            for c in sorted(ctxs, key=lambda c: int(c)):
                rs = sorted(ctxs[c], key=lambda r: num(r["step"]))
                x = [num(r["step"]) for r in rs]
                y = running_mean([num(r["mean"]) for r in rs], smoothing)
                se = running_mean([num(r["se"]) for r in rs], smoothing)
                line, = ax.plot(x, y, label=f"context {c}", linewidth=1.2)
                ax.fill_between(x, [a - b for a, b in zip(y, se)], [a + b for a, b in zip(y, se)],
                                color=line.get_color(), alpha=0.15, linewidth=0)
            ax.set_xlabel("env steps")
            ax.set_ylabel("average return (true reward)")
            ax.set_title(f"{tname}: {mname} per context")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, ncol=2, loc="best")
            made.append(save(fig, figdir, f"contexts_{tid}_{m}"))
    return made


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    rep = argv[1]
    with open(os.path.join(rep, "meta.json")) as f:
        meta = json.load(f)
    tasks = [(t["id"], t["name"]) for t in meta["tasks"]]
    methods = [(m["id"], m["name"]) for m in meta["methods"]]
    smoothing = int(meta.get("smoothing", 10))
    figures = meta.get("figures", ["curves", "covariance", "contexts"])
    figdir = os.path.join(rep, "figures")
    os.makedirs(figdir, exist_ok=True)
    made = []
    if "curves" in figures:
        made += plot_curves(read_rows(os.path.join(rep, "curves.csv")), tasks, methods, smoothing, figdir, "",
                            ref_rows=read_rows(os.path.join(rep, "reference_curves.csv")))
    if "covariance" in figures:
        made += plot_covariance(read_rows(os.path.join(rep, "covariance.csv")), tasks, methods, figdir)
    if "contexts" in figures:
        made += plot_contexts(read_rows(os.path.join(rep, "contexts.csv")), tasks, methods, smoothing, figdir)
    print(f"report_plots: {len(made)} figure(s) in {figdir}: {', '.join(made) if made else 'none (no data)'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
