#!/usr/bin/env python3
"""A result against the grain size: the seeds of each diameter of a `firn sweep` over `diameter`
and `seed` (its sweep.csv), their mean and standard error, the 1 mm reference's band (its mean +-
standard error) on the same axes, and the wall time of a run (right axis) against the grain size.
Runs that failed (no value) are marked on the axis with their diameter.

    python3 scripts/plot_grain_size.py SWEEP.csv RESULT_COLUMN "Y LABEL" OUT.png ["TITLE"] [--paper VALUE]

--paper VALUE draws the paper's value as a dashed line (--paper-label TEXT names it). Runs that did
not end with exit status 0 count as failed, whatever they printed.
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def mean_and_error(values):
    n = len(values)
    mean = sum(values) / n
    if n < 2:
        return mean, 0.0
    var = sum((v - mean) ** 2 for v in values) / (n - 1)
    return mean, math.sqrt(var / n)


def main(argv):
    paper, paper_label = None, "the paper"
    if "--paper-label" in argv:
        k = argv.index("--paper-label")
        paper_label = argv[k + 1]
        argv = argv[:k] + argv[k + 2:]
    if "--paper" in argv:
        k = argv.index("--paper")
        paper = float(argv[k + 1])
        argv = argv[:k] + argv[k + 2:]
    if len(argv) not in (5, 6):
        print(__doc__, file=sys.stderr)
        return 2
    source, column, label, png = argv[1:5]
    title = argv[5] if len(argv) == 6 else ""
    with open(source) as f:
        rows = list(csv.DictReader(f))
    by_size, failed, seconds = {}, [], {}
    for r in rows:
        d = float(r["diameter"]) * 1e3  # mm
        if r.get(column, "") == "" or r.get("exit_status", "0") != "0":
            failed.append(d)
            continue
        by_size.setdefault(d, []).append(float(r[column]))
        seconds.setdefault(d, []).append(float(r["wall_time_s"]))
    if 1.0 not in by_size:
        print("plot_grain_size: no 1 mm runs to compare with", file=sys.stderr)
        return 1
    sizes = sorted(by_size)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ref, ref_err = mean_and_error(by_size[1.0])
    ax.axhspan(ref - ref_err, ref + ref_err, color="tab:blue", alpha=0.15, label="1 mm grains: mean +- std. error")
    for d in sizes:
        ax.plot([d] * len(by_size[d]), by_size[d], "o", color="tab:blue", alpha=0.45, ms=4)
    means = [mean_and_error(by_size[d]) for d in sizes]
    ax.errorbar(sizes, [m for m, _ in means], yerr=[e for _, e in means], fmt="s-", color="tab:blue", capsize=3,
                label="Firn: each seed (dots), mean +- std. error")
    if paper is not None:
        ax.axhline(paper, color="tab:red", ls="--", label=paper_label)
    for d in sorted(set(failed)):
        ax.annotate("failed", (d, ax.get_ylim()[0]), textcoords="offset points", xytext=(0, 4), ha="center",
                    fontsize=8, color="tab:gray")
    ax.set_xlabel("grain diameter D (mm)")
    ax.set_ylabel(label)
    ax.set_xlim(0.8, max(sizes + failed) * 1.1)
    ax2 = ax.twinx()
    ax2.plot(sizes, [sum(seconds[d]) / len(seconds[d]) for d in sizes], "^:", color="tab:green",
             label="wall time of a run (right)")
    ax2.set_yscale("log")
    ax2.set_ylabel("wall time of a run (s)", color="tab:green")
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=8, loc="best")
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
