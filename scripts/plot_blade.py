#!/usr/bin/env python3
"""The blade in a strip (scenes/blade.lua) as an engineer reads it: the draft and the lift per metre of
blade width against the travel, with the earth-moving references on the same axes (McKyes's wedge for
the heap the run measured, for the intact layer, and Rankine's passive force; the scene computed them,
lib/earth_pressure.lua), and the height of the snow heaped against the face.

    python3 scripts/plot_blade.py RUN_DIR [RUN_DIR ...] --plot OUT.png [--labels A,B,...] [--title T]
        [--smooth ROWS]

Each RUN_DIR is a `firn run scenes/blade.lua --out RUN_DIR` folder (blade.csv and run.json); several
(a resolution series, two snows) are drawn over each other, labelled by --labels or their grain size.
The forces are the CSV's interval means, smoothed by a moving mean over --smooth rows (default 9).
"""
import argparse
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def moving_mean(values, rows):
    half = rows // 2
    return [sum(values[max(0, i - half):i + half + 1]) / len(values[max(0, i - half):i + half + 1])
            for i in range(len(values))]


def read(folder):
    with open(os.path.join(folder, "run.json")) as f:
        record = json.load(f)
    results = {r["name"]: r["value"] for r in record["results"]}
    for needed in ("strip_width", "mckyes_layer", "rankine_layer"):
        if needed not in results:
            raise SystemExit("error: %s has no result %s (did the run finish?)" % (folder, needed))
    rows = list(csv.DictReader(open(os.path.join(folder, "blade.csv"))))
    column = {key: [float(r[key]) for r in rows] for key in rows[0]}
    parameters = record["parameters"]
    return results, column, parameters


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--plot", required=True)
    ap.add_argument("--labels")
    ap.add_argument("--title", default="Flat blade in snow, per metre of width")
    ap.add_argument("--smooth", type=int, default=9)
    a = ap.parse_args(argv)
    labels = a.labels.split(",") if a.labels else []
    fig, (draft_ax, lift_ax, heap_ax) = plt.subplots(3, 1, figsize=(8, 10), sharex=True)
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]
    for k, folder in enumerate(a.runs):
        results, c, parameters = read(folder)
        colour = colours[k % len(colours)]
        label = labels[k] if k < len(labels) else "%s snow, grains %g mm" % (
            parameters["snow"]["value"], 1e3 * (parameters["diameter"]["value"] or 0.02))
        width = results["strip_width"]
        travel = c["travel_m"]
        draft = moving_mean([-f / width for f in c["blade_fx_N"]], a.smooth)
        lift = moving_mean([f / width for f in c["blade_fz_N"]], a.smooth)
        draft_ax.plot(travel, draft, "-", color=colour, label="%s: Firn" % label)
        draft_ax.plot(travel, c["mckyes_heap_N_per_m"], ":", color=colour, lw=2,
                      label="McKyes, the measured heap (no cohesion)")
        draft_ax.axhline(results["mckyes_layer"], color=colour, ls="--", lw=1, label="McKyes, the intact layer")
        draft_ax.axhline(results["rankine_layer"], color=colour, ls="-.", lw=1, label="Rankine, the intact layer")
        lift_ax.plot(travel, lift, "-", color=colour, label="%s: Firn" % label)
        heap_ax.plot(travel, c["heap_height_m"], "-", color=colour, label=label)
    draft_ax.set_ylabel("draft (N per m of width)")
    draft_ax.set_ylim(bottom=0)
    lift_ax.set_ylabel("vertical force (N per m)\n< 0: pressing the blade down")
    heap_ax.set_ylabel("snow height at the face (m)")
    heap_ax.set_xlabel("travel (m)")
    heap_ax.set_ylim(bottom=0)
    for ax in (draft_ax, lift_ax, heap_ax):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    draft_ax.set_title(a.title)
    fig.tight_layout()
    fig.savefig(a.plot, dpi=110)
    print("wrote", a.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
