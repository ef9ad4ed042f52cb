#!/usr/bin/env python3
"""Mohr-Coulomb strength of a snow from a `firn sweep` of scenes/direct_shear.lua over `stress`:
for each run, the shear stress against the shear displacement (direct_shear.csv) smoothed over a
window, its peak and its residual (the mean over the last 30 % of the displacement, as the scene's
own result), both against the normal stress on the shear plane (the lid's stress plus the weight
above the plane: the scene's plane_normal_stress); then the least-squares lines tau = c + sigma tan(phi)
through the peaks (the intact snow: cohesion and friction angle) and through the residuals (the
broken snow). Prints a table and the fits, writes them as CSV, and plots both against the normal stress.

    python3 scripts/fit_mohr_coulomb.py SWEEP_DIR [SWEEP_DIR ...] --csv OUT.csv --plot OUT.png [--title T]
        [--window ROWS]

Each SWEEP_DIR is a sweep folder (run_NNN/direct_shear.csv and run_NNN/run.json); its runs are fitted
together, and each folder gets its own line. Runs that did not end with exit status 0 are left out
and named. Why smooth: at a few kPa in a box of coarse grains the lid's servo and the grains' impacts
make the per-row stress jump by its own size; a peak of the raw rows is a spike, not the strength.
"""
import argparse
import csv
import glob
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def result(record, name):
    for r in record["results"]:
        if r["name"] == name:
            return r["value"]
    raise KeyError("%s has no result %s" % (record.get("out", "?"), name))


def moving_mean(values, window):
    half = window // 2
    out = []
    for i in range(len(values)):
        part = values[max(0, i - half):i + half + 1]
        out.append(sum(part) / len(part))
    return out


def read_run(folder, window):
    with open(os.path.join(folder, "run.json")) as f:
        record = json.load(f)
    if record.get("exit_status") != 0:
        return None
    rows = list(csv.DictReader(open(os.path.join(folder, "direct_shear.csv"))))
    shear = [r for r in rows if float(r["phase"]) == 2]
    displacement = [float(r["shear_displacement_m"]) for r in shear]
    tau = moving_mean([float(r["shear_stress_Pa"]) for r in shear], window)
    # The weight above the shear plane: the scene's plane stress less the lid's mean over the same window.
    residual = result(record, "residual_shear_stress") * 1e3
    lid = residual / result(record, "friction_ratio")
    weight = result(record, "plane_normal_stress") * 1e3 - lid
    sigma = [float(r["normal_stress_Pa"]) + weight for r in shear]
    end = displacement[-1]
    late = [i for i, d in enumerate(displacement) if d >= 0.7 * end]
    return {
        "stress_target": record["parameters"]["stress"]["value"],
        "sigma_mean": sum(sigma) / len(sigma),
        "sigma_late": sum(sigma[i] for i in late) / len(late),
        "peak": max(tau),
        "residual": residual,
        "weight": weight,
    }


def fit(points):
    """Least squares tau = c + s sigma; with one point, through the origin."""
    n = len(points)
    if n == 1:
        s, c = points[0][1] / points[0][0], 0.0
    else:
        mx = sum(p[0] for p in points) / n
        my = sum(p[1] for p in points) / n
        sxx = sum((p[0] - mx) ** 2 for p in points)
        s = sum((p[0] - mx) * (p[1] - my) for p in points) / sxx
        c = my - s * mx
    return c, s


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweeps", nargs="+")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--plot", required=True)
    ap.add_argument("--title", default="Mohr-Coulomb fit of Firn's direct shear")
    ap.add_argument("--window", type=int, default=15, help="rows of the moving mean (default 15)")
    a = ap.parse_args(argv)
    table, fig = [], plt.figure(figsize=(7.5, 5))
    ax = fig.add_subplot(111)
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red"]
    for k, sweep in enumerate(a.sweeps):
        runs = []
        for folder in sorted(glob.glob(os.path.join(sweep, "run_*"))):
            run = read_run(folder, a.window)
            if run is None:
                print("left out (did not finish):", folder)
                continue
            runs.append(run)
        if not runs:
            print("error: no finished run in", sweep)
            return 1
        name = os.path.basename(os.path.normpath(sweep))
        c_peak, s_peak = fit([(r["sigma_mean"], r["peak"]) for r in runs])
        c_res, s_res = fit([(r["sigma_late"], r["residual"]) for r in runs])
        for r in runs:
            print("%-20s target %6.0f Pa  sigma %7.0f Pa  peak %7.0f Pa  residual %7.0f Pa  (weight %4.0f Pa)"
                  % (name, r["stress_target"], r["sigma_mean"], r["peak"], r["residual"], r["weight"]))
        for label, c, s in (("peak", c_peak, s_peak), ("residual", c_res, s_res)):
            phi = math.degrees(math.atan(s))
            print("%-20s %-8s cohesion %6.0f Pa, friction angle %5.1f deg (tan %.3f)" % (name, label, c, phi, s))
            table.append({"sweep": name, "fit": label, "cohesion_Pa": c, "friction_angle_deg": phi, "runs": len(runs)})
        colour = colours[k % len(colours)]
        xs = [r["sigma_mean"] for r in runs]
        top = max(xs) * 1.15
        ax.plot(xs, [r["peak"] for r in runs], "o", color=colour, label="%s: peak (smoothed)" % name)
        ax.plot([r["sigma_late"] for r in runs], [r["residual"] for r in runs], "s", mfc="none", color=colour,
                label="%s: residual" % name)
        ax.plot([0, top], [c_peak, c_peak + s_peak * top], "-", color=colour,
                label="c = %.0f Pa, phi = %.1f deg" % (c_peak, math.degrees(math.atan(s_peak))))
        ax.plot([0, top], [c_res, c_res + s_res * top], "--", color=colour,
                label="residual: c = %.0f Pa, phi = %.1f deg" % (c_res, math.degrees(math.atan(s_res))))
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("normal stress on the shear plane (Pa)")
    ax.set_ylabel("shear stress (Pa)")
    ax.set_title(a.title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.plot, dpi=120)
    with open(a.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0].keys()))
        w.writeheader()
        w.writerows(table)
    print("wrote", a.csv, "and", a.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
