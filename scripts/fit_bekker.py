#!/usr/bin/env python3
"""Bekker's pressure-sinkage parameters of Firn's snow from a `firn sweep` of scenes/bevameter.lua
over `plate` (two or more plate widths b): p = (k_c / b + k_phi) z^n. Each run's pressure against
sinkage (bevameter.csv: the plate's interval-mean force over its area) is fitted as ln p = ln K + n ln z over 20-100 % of its sinkage; n is the
mean over the plates, each plate's K is refitted at that n, and k_c and k_phi are the slope and the
intercept of K against 1 / b (Wong, "Theory of Ground Vehicles", ch. 2: the same procedure). Prints
the fits, writes them as CSV, and plots each plate's curve and its fit against the published
parameters of snow (Wong's Table 2.3, snow (U.S.) and (Sweden)) for the same plate, on log axes.

    python3 scripts/fit_bekker.py SWEEP_DIR [SWEEP_DIR ...] --csv OUT.csv --plot OUT.png [--title T]

Each SWEEP_DIR is fitted on its own (one snow). Runs whose exit_status is not 0 are left out.
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from fitting import arguments, least_squares_line, save

# Wong, "Theory of Ground Vehicles" (3rd ed.), Table 2.3: n, k_c (kN/m^(n+1)), k_phi (kN/m^(n+2)).
PUBLISHED = {"snow (U.S.)": (1.6, 4.37, 196.72), "snow (Sweden)": (1.44, 10.55, 66.08)}


def line(xs, ys):
    """(slope, intercept) of the least-squares line."""
    intercept, slope, _, _ = least_squares_line(xs, ys)
    return slope, intercept


def read_sweep(sweep):
    runs = []
    with open(os.path.join(sweep, "sweep.csv")) as f:
        for row in csv.DictReader(f):
            if row["exit_status"] != "0":
                print("left out (exit status %s): %s run %s" % (row["exit_status"], sweep, row["run"]))
                continue
            folder = os.path.join(sweep, "run_%03d" % int(row["run"]))
            record = json.load(open(os.path.join(folder, "run.json")))
            b = record["parameters"]["plate"]["value"]
            area = b * record["parameters"]["width"]["value"]
            end = record["parameters"]["sinkage"]["value"]
            z, p = [], []
            for r in csv.DictReader(open(os.path.join(folder, "bevameter.csv"))):
                zi, pi = float(r["sinkage_m"]), float(r["plate_fz_N"]) / area / 1e3
                if zi > 0:
                    z.append(zi)
                    p.append(pi)
            runs.append({"b": b, "end": end, "z": z, "p": p,
                         "snow": record["parameters"]["snow"]["value"]})
    return sorted(runs, key=lambda r: r["b"])


def main(argv):
    a = arguments(__doc__, "Virtual bevameter: Firn's snow against Bekker's law", argv)
    table = []
    fig, axes = plt.subplots(1, len(a.sweeps), figsize=(6.5 * len(a.sweeps), 5), squeeze=False)
    for ax, sweep in zip(axes[0], a.sweeps):
        runs = read_sweep(sweep)
        if len(runs) < 2:
            print("error: %s needs two or more plate widths, has %d" % (sweep, len(runs)))
            return 1
        for r in runs:
            pts = [(math.log(z), math.log(p)) for z, p in zip(r["z"], r["p"]) if z >= 0.2 * r["end"] and p > 0]
            r["n"], r["lnK"] = line([q[0] for q in pts], [q[1] for q in pts])
            r["pts"] = pts
        n = sum(r["n"] for r in runs) / len(runs)
        for r in runs:  # K at the common n: the mean of ln p - n ln z
            r["K"] = math.exp(sum(y - n * x for x, y in r["pts"]) / len(r["pts"]))
        k_c, k_phi = line([1.0 / r["b"] for r in runs], [r["K"] for r in runs])
        name = "%s (%s)" % (os.path.basename(os.path.normpath(sweep)), runs[0]["snow"])
        for r in runs:
            print("%-28s plate %.3g m: n %.2f, K %.4g kN/m^(n+2) (at n %.2f: %.4g)"
                  % (name, r["b"], r["n"], math.exp(r["lnK"]), n, r["K"]))
        print("%-28s n = %.2f, k_c = %.4g kN/m^(n+1), k_phi = %.4g kN/m^(n+2)" % (name, n, k_c, k_phi))
        table.append({"sweep": name, "n": round(n, 3), "k_c_kN_per_m_n1": round(k_c, 2),
                      "k_phi_kN_per_m_n2": round(k_phi, 2),
                      "plates_m": " ".join("%g" % r["b"] for r in runs),
                      "n_per_plate": " ".join("%.2f" % r["n"] for r in runs)})
        colours = ["tab:blue", "tab:orange", "tab:green", "tab:red"]
        for k, r in enumerate(runs):
            c = colours[k % len(colours)]
            ax.plot(r["z"], r["p"], "-", color=c, lw=1, alpha=0.6, label="Firn, plate b = %.3g m" % r["b"])
            zs = [r["end"] * (0.2 + 0.8 * i / 50) for i in range(51)]
            ax.plot(zs, [(k_c / r["b"] + k_phi) * z ** n for z in zs], "--", color=c, lw=1.5,
                    label="Bekker fit, b = %.3g m" % r["b"])
        b0 = runs[0]["b"]
        zs = [runs[0]["end"] * (0.02 + 0.98 * i / 50) for i in range(51)]
        for (label, (pn, pkc, pkphi)), style in zip(PUBLISHED.items(), (":", "-.")):
            ax.plot(zs, [(pkc / b0 + pkphi) * z ** pn for z in zs], style, color="black",
                    label="%s, Wong Table 2.3, b = %.3g m" % (label, b0))
        ax.set_yscale("log")
        ax.set_xlabel("sinkage z (m)")
        ax.set_ylabel("plate pressure p (kPa)")
        ax.set_title("%s\nn = %.2f, k_c = %.3g, k_phi = %.3g" % (name, n, k_c, k_phi), fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle(a.title)
    save(fig, a.plot, a.csv, table, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
