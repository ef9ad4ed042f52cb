#!/usr/bin/env python3
"""Mohr-Coulomb strength of a snow from `firn sweep` tables of scenes/shear_cell.lua over `stress`
(and `seed`): the least-squares lines tau = c + sigma tan(phi) through the peaks (the intact snow:
its cohesion and friction angle) and through the residuals (the broken snow), each against the
normal stress it was measured at, and the friction angle of a line through the origin (no cohesion).
Prints the points and the fits with their standard errors, writes
the fits as CSV, and plots points and lines against the normal stress.

    python3 scripts/fit_mohr_coulomb.py SWEEP_DIR [SWEEP_DIR ...] --csv OUT.csv --plot OUT.png [--title T]

Each SWEEP_DIR holds a sweep.csv with the columns peak_shear_stress_kPa, peak_normal_stress_kPa,
residual_shear_stress_kPa and normal_stress_kPa (shear_cell.lua's results); each folder is fitted on
its own and gets its own colour. Runs whose exit_status is not 0 are left out and named.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from fitting import arguments, least_squares_line, save


def fit(points):
    """Least squares tau = c + s sigma: (c, s, c's standard error, s's standard error)."""
    return least_squares_line([p[0] for p in points], [p[1] for p in points])


def main(argv):
    a = arguments(__doc__, "Mohr-Coulomb fit of Firn's shear cell", argv)
    table = []
    fig, ax = plt.subplots(figsize=(7.5, 5))
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red"]
    top = 0.0
    for k, sweep in enumerate(a.sweeps):
        name = os.path.basename(os.path.normpath(sweep))
        rows = []
        with open(os.path.join(sweep, "sweep.csv")) as f:
            for r in csv.DictReader(f):
                if r["exit_status"] != "0":
                    print("left out (exit status %s): %s run %s" % (r["exit_status"], name, r["run"]))
                    continue
                rows.append({key: float(r[key]) * 1e3 for key in ("peak_shear_stress_kPa", "peak_normal_stress_kPa",
                                                                  "residual_shear_stress_kPa", "normal_stress_kPa")})
        if not rows:
            print("error: no finished run in", sweep)
            return 1
        peaks = [(r["peak_normal_stress_kPa"], r["peak_shear_stress_kPa"]) for r in rows]
        residuals = [(r["normal_stress_kPa"], r["residual_shear_stress_kPa"]) for r in rows]
        colour = colours[k % len(colours)]
        top = max(top, max(p[0] for p in peaks + residuals) * 1.15)
        for label, points, marker, style in (("peak", peaks, "o", "-"), ("residual", residuals, "s", "--")):
            for sigma, tau in points:
                print("%-18s %-8s sigma %7.0f Pa  tau %7.0f Pa" % (name, label, sigma, tau))
            c, s, c_err, s_err = fit(points)
            phi = math.degrees(math.atan(s))
            phi_err = math.degrees(s_err / (1 + s * s))
            print("%-18s %-8s cohesion %6.0f +- %4.0f Pa, friction angle %5.1f +- %4.1f deg (%d runs)"
                  % (name, label, c, c_err, phi, phi_err, len(points)))
            # The same points with no cohesion (a line through the origin): the friction angle a
            # cohesionless reading gives.
            s0 = sum(p[0] * p[1] for p in points) / sum(p[0] * p[0] for p in points)
            print("%-18s %-8s with no cohesion: friction angle %5.1f deg" % (name, label, math.degrees(math.atan(s0))))
            table.append({"sweep": name, "fit": label, "cohesion_Pa": round(c, 1), "cohesion_error_Pa": round(c_err, 1),
                          "friction_angle_deg": round(phi, 2), "friction_angle_error_deg": round(phi_err, 2),
                          "friction_angle_without_cohesion_deg": round(math.degrees(math.atan(s0)), 2),
                          "runs": len(points)})
            ax.plot([p[0] for p in points], [p[1] for p in points], marker, color=colour,
                    mfc=colour if label == "peak" else "none", label="%s, %s" % (name, label))
            ax.plot([0, top], [c, c + s * top], style, color=colour,
                    label="  c = %.0f Pa, phi = %.1f deg" % (c, phi))
    ax.set_xlim(0, top)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("normal stress on the layer's middle (Pa)")
    ax.set_ylabel("shear stress (Pa)")
    ax.set_title(a.title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, a.plot, a.csv, table)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
