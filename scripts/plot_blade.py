#!/usr/bin/env python3
"""The blade in a strip (scenes/blade.lua) as an engineer reads it: the draft and the lift per metre of
blade width against the travel, with the earth-moving references on the same axes (McKyes's wedge for
the heap the run measured, for the intact layer, and Rankine's passive force; the scene computed them,
lib/earth_pressure.lua), and the height of the snow heaped against the face.

    python3 scripts/plot_blade.py RUN_DIR [RUN_DIR ...] --plot OUT.png [--labels A,B,...] [--title T]
        [--smooth ROWS]
    python3 scripts/plot_blade.py --against PARAM DIR [DIR ...] --plot OUT.png [--title T]

Each RUN_DIR is a `firn run scenes/blade.lua --out RUN_DIR` folder (blade.csv and run.json); several
(a resolution series, two snows) are drawn over each other, labelled by --labels or their grain size.
The forces are the CSV's interval means, smoothed by a moving mean over --smooth rows (default 15).

--against PARAM draws the second-half means instead, against a parameter (rake, speed, depth, ...):
each DIR is a `firn sweep` folder (its sweep.csv) or one run's folder (its run.json); the runs of one
value (seeds) are drawn as their mean with its standard error, beside the references' means.
--results "a,b;c,d" draws other results (a scene's, e.g. scenes/tyre.lua's sinkage beside Bekker's) in
panels, one a group, with --ylabels "A;C".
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


def results_against(param, folders):
    """{value: [results of each run]} from sweep folders and run folders."""
    by_value = {}
    for folder in folders:
        sweep = os.path.join(folder, "sweep.csv")
        if os.path.isfile(sweep):
            for row in csv.DictReader(open(sweep)):
                if row["exit_status"] != "0" or param not in row:
                    continue
                record = json.load(open(os.path.join(folder, "run_%03d" % int(row["run"]), "run.json")))
                by_value.setdefault(float(row[param]), []).append({r["name"]: r["value"] for r in record["results"]})
        else:
            with open(os.path.join(folder, "run.json")) as f:
                record = json.load(f)
            if record.get("exit_status") == 0:
                value = float(record["parameters"][param]["value"])
                by_value.setdefault(value, []).append({r["name"]: r["value"] for r in record["results"]})
    return by_value


BLADE_RESULTS = [("draft_per_width", "Firn (mean, standard error over seeds)"),
                 ("mckyes_layer", "McKyes, the intact layer"), ("mckyes_heap", "McKyes, the measured heap"),
                 ("rankine_layer", "Rankine, the intact layer")]


def plot_against(a):
    by_value = results_against(a.against, a.runs)
    if not by_value:
        raise SystemExit("error: no finished run with the parameter %s" % a.against)
    values = sorted(by_value)
    # Panels: the blade's draft and references by default, or --results "a,b;c,d" (one panel a group,
    # the first result of each drawn with its error bars).
    groups = [[(name, name) for name in g.split(",")] for g in a.results.split(";")] if a.results else [BLADE_RESULTS]
    labels = a.ylabels.split(";") if a.ylabels else ["draft, second half of the travel (N per m of width)"]
    fig, axes = plt.subplots(len(groups), 1, figsize=(7.5, 4.2 * len(groups)), squeeze=False, sharex=True)
    styles = ["o-", "s--", "^:", "v-."]
    for k, (ax, group) in enumerate(zip(axes[:, 0], groups)):
        for j, (key, label) in enumerate(group):
            means, errors = [], []
            for v in values:
                xs = [r[key] for r in by_value[v] if key in r]
                if not xs:
                    raise SystemExit("error: no result %s at %s = %g" % (key, a.against, v))
                mean = sum(xs) / len(xs)
                var = sum((x - mean) ** 2 for x in xs) / (len(xs) - 1) if len(xs) > 1 else 0.0
                means.append(mean)
                errors.append((var / len(xs)) ** 0.5)
            if j == 0:
                ax.errorbar(values, means, yerr=errors, fmt=styles[0], capsize=3, label=label, lw=2)
            else:
                ax.plot(values, means, styles[j % len(styles)], label=label)
            print("%-28s " % key + "  ".join("%g: %.4g +- %.2g" % (v, m, e) for v, m, e in zip(values, means, errors)))
        ax.set_ylabel(labels[k] if k < len(labels) else "")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel(a.xlabel or a.against)
    axes[0, 0].set_title(a.title)
    if not a.results:
        axes[0, 0].set_ylim(bottom=0)
    fig.tight_layout()
    fig.savefig(a.plot, dpi=110)
    print("wrote", a.plot)
    return 0


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--plot", required=True)
    ap.add_argument("--labels")
    ap.add_argument("--title", default="Flat blade in snow, per metre of width")
    ap.add_argument("--smooth", type=int, default=15)
    ap.add_argument("--against", help="a parameter: the second-half means against it")
    ap.add_argument("--xlabel", help="the x axis's label with --against (default: the parameter's name)")
    ap.add_argument("--results", help='with --against: "a,b;c,d", result names a panel each group (default: the blade\'s)')
    ap.add_argument("--ylabels", help="with --results: the panels' y labels, separated by ;")
    a = ap.parse_args(argv)
    if a.against:
        return plot_against(a)
    labels = a.labels.split(",") if a.labels else []
    fig, (draft_ax, lift_ax, heap_ax) = plt.subplots(3, 1, figsize=(11, 10), sharex=True)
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
                      label="%s: McKyes, the measured heap" % label)
        draft_ax.axhline(results["mckyes_layer"], color=colour, ls="--", lw=1, label="%s: McKyes, the layer" % label)
        draft_ax.axhline(results["rankine_layer"], color=colour, ls="-.", lw=1, label="%s: Rankine, the layer" % label)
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
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    draft_ax.set_title(a.title)
    fig.tight_layout()
    fig.savefig(a.plot, dpi=110)
    print("wrote", a.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
