#!/usr/bin/python3
"""A result against the grain size: the seeds of each diameter of a `firn sweep` over `diameter`
and `seed` (its sweep.csv), their mean and standard error, the 1 mm reference's band (its mean +-
standard error) on the same axes, and the wall time of a run (right axis) against the grain size.
Runs that failed (no value) are marked on the axis with their diameter.

    scripts/plot_grain_size.py SWEEP.csv RESULT_COLUMN "Y LABEL" OUT.png ["TITLE"]
        [--paper-hline VALUE[:LABEL]] [--paper-band LO,HI[:LABEL]] [--paper-point X,Y[,YERR][:LABEL]]

The --paper-* options (repeatable; scripts/paper_refs.py) draw the paper's values on the same axes,
in RESULT_COLUMN's units (X of a point in mm), in black and grey, labelled "paper: LABEL". Runs that
did not end with exit status 0 count as failed, whatever they printed.
"""
import argparse
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.transforms as transforms

import paper_refs


def mean_and_error(values):
    n = len(values)
    mean = sum(values) / n
    if n < 2:
        return mean, 0.0
    var = sum((v - mean) ** 2 for v in values) / (n - 1)
    return mean, math.sqrt(var / n)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("source", metavar="SWEEP.csv")
    ap.add_argument("column", metavar="RESULT_COLUMN")
    ap.add_argument("label", metavar="Y_LABEL")
    ap.add_argument("png", metavar="OUT.png")
    ap.add_argument("title", nargs="?", default="")
    paper_refs.add_options(ap)
    a = ap.parse_args(argv[1:])
    source, column, label, png, title = a.source, a.column, a.label, a.png, a.title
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
    paper_refs.draw(ax, a)
    # At the foot of the axes (x in data, y in axes units), wherever the paper's marks put the y range.
    foot = transforms.blended_transform_factory(ax.transData, ax.transAxes)
    for d in sorted(set(failed)):
        ax.annotate("failed", (d, 0), xycoords=foot, textcoords="offset points", xytext=(0, 4), ha="center",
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
    paper_refs.legend_below(fig, ax, lines[0] + lines2[0], lines[1] + lines2[1])
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
