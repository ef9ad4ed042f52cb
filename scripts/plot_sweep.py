#!/usr/bin/python3
"""Plots the speed-accuracy trade of `firn sweep` tables: error of a result against speed-up.

  scripts/plot_sweep.py OUT.png RESULT_COLUMN LABEL:PARAM=REF:FILE.csv [LABEL:PARAM=REF:FILE.csv ...]
      [--reference VALUE] [--title ...]

Each LABEL:PARAM=REF:FILE.csv is one sweep (a line of points, one per run); its row with PARAM = REF
is the baseline of its speed-ups (wall time of that row / wall time of the run), measured in the same
sweep. The error is relative to --reference (default: the first file's baseline value), in percent.
Runs that failed are left out. Prints a table of the points.
"""
import argparse
import csv

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("result")
    ap.add_argument("sweeps", nargs="+", help="LABEL:PARAM=REF:FILE.csv")
    ap.add_argument("--reference", type=float)
    ap.add_argument("--title")
    a = ap.parse_args()
    parsed = []
    for spec in a.sweeps:
        label, rest = spec.split(":", 1)
        selector, path = rest.split(":", 1)
        param, ref = selector.split("=", 1)
        rows = [r for r in read(path) if r["exit_status"] == "0" and r[a.result] not in ("", "nan")]
        base = [r for r in rows if r[param] == ref]
        if not base:
            raise SystemExit(f"{path}: no passed run with {param} = {ref}")
        parsed.append((label, param, rows, base[0]))
    reference = a.reference if a.reference is not None else float(parsed[0][3][a.result])
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
    print(f"{'sweep':<12} {'value':>10} {a.result:>26} {'error %':>8} {'speed-up':>8}")
    for label, param, rows, base in parsed:
        xs, ys = [], []
        for r in rows:
            speedup = float(base["wall_time_s"]) / float(r["wall_time_s"])
            error = 100.0 * (float(r[a.result]) - reference) / reference
            xs.append(speedup)
            ys.append(error)
            ax.annotate(r[param], (speedup, error), textcoords="offset points", xytext=(4, 4), fontsize=7)
            print(f"{label:<12} {r[param]:>10} {float(r[a.result]):>26.4g} {error:>8.1f} {speedup:>8.2f}")
        ax.plot(xs, ys, marker="o", label=label)
    ax.axhspan(-5, 5, color="0.9", zorder=0, label="within 5 %")
    ax.set_xscale("log")
    ax.set_xlabel("speed-up against the sweep's reference run (wall time)")
    ax.set_ylabel(f"error of {a.result} (%)")
    if a.title:
        ax.set_title(a.title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
