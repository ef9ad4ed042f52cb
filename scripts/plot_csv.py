#!/usr/bin/python3
"""Plots columns of Firn CSV records against one another, as a PNG.

  scripts/plot_csv.py OUT.png X_COLUMN Y_COLUMN LABEL=FILE.csv [LABEL=FILE.csv ...]
      [--xscale 100] [--yscale 1e-3] [--xlabel "strain (%)"] [--ylabel "stress (kPa)"] [--title ...] [--ylog] [--ymin Y]
      [--legend LOC|outside] [--paper-hline VALUE[:LABEL]] [--paper-band LO,HI[:LABEL]] [--paper-point X,Y[,YERR][:LABEL]]

Each LABEL=FILE.csv is one curve (e.g. fast=out/uc_fast/unconfined_compression.csv). The --paper-*
options (repeatable; scripts/paper_refs.py) draw the paper's values on the same axes, in the plot's
units after --xscale and --yscale, in black and grey, labelled "paper: LABEL".
"""
import argparse
import csv

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt

import paper_refs


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("x")
    ap.add_argument("y")
    ap.add_argument("curves", nargs="+", help="LABEL=FILE.csv")
    ap.add_argument("--xscale", type=float, default=1.0)
    ap.add_argument("--yscale", type=float, default=1.0)
    ap.add_argument("--xlabel")
    ap.add_argument("--ylabel")
    ap.add_argument("--title")
    ap.add_argument("--ylog", action="store_true", help="logarithmic y axis (curves decades apart)")
    ap.add_argument("--ymin", type=float, help="lower end of the y axis (after --yscale)")
    ap.add_argument("--legend", default="best",
                    help="where the legend goes: a matplotlib loc ('best', 'upper right', ...) or 'outside' "
                         "(below the axes, for long labels)")
    paper_refs.add_options(ap)
    a = ap.parse_args()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    for curve in a.curves:
        label, _, path = curve.partition("=")
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        if not rows or a.x not in rows[0] or a.y not in rows[0]:
            raise SystemExit(f"{path}: needs columns {a.x} and {a.y}")
        ax.plot([float(r[a.x]) * a.xscale for r in rows], [float(r[a.y]) * a.yscale for r in rows], label=label)
    paper_refs.draw(ax, a)
    ax.set_xlabel(a.xlabel or a.x)
    ax.set_ylabel(a.ylabel or a.y)
    if a.title:
        ax.set_title(a.title)
    if a.ylog:
        ax.set_yscale("log")
    if a.ymin is not None:
        ax.set_ylim(bottom=a.ymin)
    ax.grid(True, alpha=0.3)
    if a.legend == "outside":
        paper_refs.legend_below(fig, ax)
    else:
        ax.legend(loc=a.legend)
    fig.tight_layout()
    fig.savefig(a.out)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
