#!/usr/bin/python3
"""Plots columns of Firn CSV records against one another, as a PNG.

  scripts/plot_csv.py OUT.png X_COLUMN Y_COLUMN LABEL=FILE.csv [LABEL=FILE.csv ...]
      [--xscale 100] [--yscale 1e-3] [--xlabel "strain (%)"] [--ylabel "stress (kPa)"] [--title ...] [--ylog] [--ymin Y]

Each LABEL=FILE.csv is one curve (e.g. fast=out/uc_fast/unconfined_compression.csv).
"""
import argparse
import csv

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt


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
    a = ap.parse_args()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    for curve in a.curves:
        label, _, path = curve.partition("=")
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        if not rows or a.x not in rows[0] or a.y not in rows[0]:
            raise SystemExit(f"{path}: needs columns {a.x} and {a.y}")
        ax.plot([float(r[a.x]) * a.xscale for r in rows], [float(r[a.y]) * a.yscale for r in rows], label=label)
    ax.set_xlabel(a.xlabel or a.x)
    ax.set_ylabel(a.ylabel or a.y)
    if a.title:
        ax.set_title(a.title)
    if a.ylog:
        ax.set_yscale("log")
    if a.ymin is not None:
        ax.set_ylim(bottom=a.ymin)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
