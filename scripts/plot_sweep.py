#!/usr/bin/python3
"""Plots the speed-accuracy trade of `firn sweep` tables: error of a result against speed-up.

  scripts/plot_sweep.py OUT.png RESULT_COLUMN LABEL:PARAM=REF:FILE.csv [LABEL:PARAM=REF:FILE.csv ...]
      [--reference VALUE] [--title ...] [--paper-hline VALUE[:LABEL]] [--paper-band LO,HI[:LABEL]]
      [--paper-scatter S[:LABEL]]

Each LABEL:PARAM=REF:FILE.csv is one sweep (a line of points, one per run); its row with PARAM = REF
is the baseline of its speed-ups (wall time of that row / wall time of the run), measured in the same
sweep. The error is relative to --reference (default: the first file's baseline value), in percent.
Runs that failed are left out. Prints a table of the points.

The paper's values (scripts/paper_refs.py; each option repeatable) are given in RESULT_COLUMN's own
units and drawn as their error against the same reference, in black and grey:
  --paper-hline VALUE   a value the paper gives;
  --paper-band LO,HI    a range, e.g. a measured value +- its scatter;
  --paper-scatter S     the band reference +- S: the paper's own repeat scatter, so that an error
                        inside it is smaller than the experiment resolves.
"""
import argparse
import csv

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt

import paper_refs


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
    paper_refs.add_options(ap)
    ap.add_argument("--paper-scatter", action="append", default=[], metavar="S[:LABEL]",
                    help="the paper's repeat scatter, +-S in RESULT_COLUMN's units, as a band around the reference")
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

    def as_error(value):
        """A result in its own units as the plot's y: its error against the reference, in percent."""
        return 100.0 * (value - reference) / reference

    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
    print(f"{'sweep':<12} {'value':>10} {a.result:>26} {'error %':>8} {'speed-up':>8}")
    for label, param, rows, base in parsed:
        xs, ys = [], []
        for r in rows:
            speedup = float(base["wall_time_s"]) / float(r["wall_time_s"])
            error = as_error(float(r[a.result]))
            xs.append(speedup)
            ys.append(error)
            ax.annotate(r[param], (speedup, error), textcoords="offset points", xytext=(4, 4), fontsize=7)
            print(f"{label:<12} {r[param]:>10} {float(r[a.result]):>26.4g} {error:>8.1f} {speedup:>8.2f}")
        ax.plot(xs, ys, marker="o", label=label)
    # The page's own criterion, in a colour of its own: grey and black are the paper's.
    ax.axhspan(-5, 5, color="#fbf0c0", zorder=0, label="within 5 % of the reference")
    paper_refs.draw(ax, a, y=as_error)
    for k, spec in enumerate(a.paper_scatter, start=len(a.paper_band)):
        s, _, label = spec.partition(":")
        paper_refs.band(ax, as_error(reference - float(s)), as_error(reference + float(s)), label.strip(), k)
    ax.set_xscale("log")
    ax.set_xlabel("speed-up against the sweep's reference run (wall time)")
    ax.set_ylabel(f"error of {a.result} (%)")
    if a.title:
        ax.set_title(a.title)
    ax.grid(True, alpha=0.3)
    paper_refs.legend_below(fig, ax)
    fig.tight_layout()
    fig.savefig(a.out)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
