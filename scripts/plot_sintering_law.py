#!/usr/bin/env python3
"""Bond ratio against sintering time: Firn's calibrated points (resources/calibration/*.csv) with
their power-law fit, beside the paper's fitted law (ratio 0.1 at 2 min and 0.3 at 1000 min for
rounded snow, its Figs. 5-6) and the slope 0.2 of sinter theory (Hobbs and Mason).

    python3 scripts/plot_sintering_law.py resources/calibration/rounded_fast.csv docs/plots/sintering_law.png \
        [resources/calibration/rounded_paper_size.csv]

The optional third file adds the calibration at the paper's sample size (40 x 10 mm) and its law.
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def power_law(t, r):
    """The exponent and prefactor through two points (t1, r1), (t2, r2): r = a t^b."""
    b = math.log(r[1] / r[0]) / math.log(t[1] / t[0])
    return b, r[0] / t[0] ** b


def calibrated(path):
    """A calibration file's times, ratios and their uncertainties, and the law through its two
    points: (t, r, u, exponent, prefactor, the exponent's uncertainty)."""
    data = rows(path)
    t = [float(d["sintering_min"]) for d in data]
    r = [float(d["ratio"]) for d in data]
    u = [float(d["ratio_uncertainty"]) for d in data]
    b, a = power_law(t, r)
    db = math.hypot(u[0] / r[0], u[1] / r[1]) / math.log(t[1] / t[0])
    return t, r, u, b, a, db


def main(source, png, paper_size=None):
    t, r, u, b, a, db = calibrated(source)
    paper_b, paper_a = power_law([2.0, 1000.0], [0.1, 0.3])
    grid = [1.0 * 10 ** (k / 20.0) for k in range(0, 81)]  # 1 min .. 10^4 min
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.errorbar(t, r, yerr=u, fmt="o", color="C0", capsize=4,
                label="Firn, calibrated (fast fidelity, 0.01 m/s, 3 seeds)")
    ax.plot(grid, [a * x ** b for x in grid], "-", color="C0",
            label=f"Firn: ratio = {a:.3f} t^{b:.2f} (exponent {b:.2f} +- {db:.2f})")
    if paper_size:
        tb, rb, ub, bb, ab, dbb = calibrated(paper_size)
        ax.errorbar(tb, rb, yerr=ub, fmt="D", color="C2", capsize=4,
                    label="Firn at the paper's sample size (40 x 10 mm; 1000 min provisional)")
        ax.plot(grid, [ab * x ** bb for x in grid], "-", color="C2",
                label=f"Firn, paper's size: ratio = {ab:.3f} t^{bb:.2f} (exponent {bb:.2f} +- {dbb:.2f})")
        print(f"paper's size: exponent {bb:.3f} +- {dbb:.3f}, prefactor {ab:.4f}")
    ax.plot([2.0, 1000.0], [0.1, 0.3], "s", color="C3", label="the paper's fitted ratios (Fig. 5: 0.1, 0.3)")
    ax.plot(grid, [paper_a * x ** paper_b for x in grid], "--", color="C3",
            label=f"the paper's law through them (exponent {paper_b:.2f}; it states 0.15)")
    ax.plot(grid, [r[0] * (x / t[0]) ** 0.2 for x in grid], ":", color="0.4",
            label="sinter theory's slope 0.2 (Hobbs and Mason), through Firn's 2 min point")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("sintering time t (min)")
    ax.set_ylabel("bond ratio (bond radius / sphere radius)")
    ax.set_title("Rounded snow: the bond ratio that gives the paper's measured strength", fontsize=11)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    print(f"exponent {b:.3f} +- {db:.3f}, prefactor {a:.4f} (t in min); the paper's points give {paper_b:.3f}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else None)
