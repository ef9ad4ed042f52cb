#!/usr/bin/python3
"""Plots a `firn calibrate` folder: the result against the parameter, with the target and the found value.

  scripts/plot_calibrate.py DIR [--out DIR/calibrate.png]

Reads DIR/calibrate.csv (every run), DIR/calibrate_points.csv (the points: mean and standard error)
and DIR/calibrate_result.csv (the parameter, the result, the target and what was found); `firn
calibrate` runs it at its end. Draws each run as a small dot, each point's mean with its standard
error as an error bar (numbered in the order the search evaluated them), the target as a
horizontal line and the found value with its uncertainty as a vertical line and band.
Exit status 3 when matplotlib is missing (firn calibrate then says so).
"""
import argparse
import csv
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")  # no display needed
    import matplotlib.pyplot as plt
except ImportError:
    print("plot_calibrate.py: matplotlib is not installed (Debian: python3-matplotlib)", file=sys.stderr)
    sys.exit(3)


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--out")
    a = ap.parse_args()
    result = read(os.path.join(a.dir, "calibrate_result.csv"))[0]
    points = read(os.path.join(a.dir, "calibrate_points.csv"))
    runs = read(os.path.join(a.dir, "calibrate.csv"))
    param, name, unit = result["parameter"], result["result"], result["unit"]
    unit_text = "" if unit in ("", "-") else f" {unit}"
    # The points' columns: point, PARAM, RESULT_UNIT, standard_error..., seeds.
    pcols = list(points[0].keys()) if points else []
    rcol = [c for c in (runs[0].keys() if runs else []) if c == pcols[2]] if pcols else []

    value, u = number(result["value"]), number(result["uncertainty"])
    found = value is not None
    # With a value found, a second panel zooms on it: the points nearest to it and its band.
    fig, axes = plt.subplots(1, 2 if found else 1, figsize=(11 if found else 6.4, 4.6), dpi=120, squeeze=False)
    axes = axes[0]
    target = number(result["target"])
    px = [number(p[pcols[1]]) for p in points] if points else []
    py = [number(p[pcols[2]]) for p in points] if points else []
    pe = [number(p[pcols[3]]) for p in points] if points else []
    value_text = f"{value:.6g} +- {u:.2g}" if found else ""
    for panel, ax in enumerate(axes):
        if rcol:
            good = [r for r in runs if r["exit_status"] == "0" and number(r[rcol[0]]) is not None]
            ax.plot([number(r[param]) for r in good], [number(r[rcol[0]]) for r in good], "x", color="0.35",
                    markersize=5, markeredgewidth=0.9, label="runs (one per seed)", zorder=5)
        if points:
            order = sorted(range(len(px)), key=lambda k: px[k])
            ax.plot([px[k] for k in order], [py[k] for k in order], "-", color="C0", linewidth=0.8, zorder=3)
            ax.errorbar(px, py, yerr=pe, fmt="o", color="C0", capsize=3, markersize=5, zorder=4,
                        label="points: mean +- standard error")
            for k, p in enumerate(points):
                ax.annotate(p["point"], (px[k], py[k]), textcoords="offset points", xytext=(5, -10), fontsize=7,
                            color="C0", clip_on=True)
        ax.axhline(target, color="C3", linestyle="--", linewidth=1, label=f"target {result['target']}{unit_text}",
                   zorder=1)
        if found:
            if u:
                ax.axvspan(value - u, value + u, color="C2", alpha=0.25, zorder=0, label="+- uncertainty")
            ax.axvline(value, color="C2", linewidth=1.2, zorder=1, label=f"found {param} = {value_text}")
        ax.set_xlabel(param)
        ax.set_ylabel(name + ("" if unit in ("", "-") else f" ({unit})"))
        ax.grid(True, linewidth=0.3)
        if panel == 1:
            # The three points nearest to the value, and at least +- 3 uncertainties.
            near = sorted(range(len(px)), key=lambda k: abs(px[k] - value))[:3]
            half = max([3 * (u or 0)] + [abs(px[k] - value) for k in near]) * 1.15 or 1.0
            ax.set_xlim(value - half, value + half)
            inside = [k for k in range(len(px)) if abs(px[k] - value) <= half]
            ys = [py[k] - pe[k] for k in inside] + [py[k] + pe[k] for k in inside] + [target]
            if rcol:
                ys += [number(r[rcol[0]]) for r in good if abs(number(r[param]) - value) <= half]
            pad = 0.08 * (max(ys) - min(ys) or abs(target) or 1.0)
            ax.set_ylim(min(ys) - pad, max(ys) + pad)
            ax.set_title("near the value found", fontsize=9)
        else:
            ax.legend(fontsize=7, loc="best")
    stop = result["stop"].replace("_", " ")
    title = f"{param} = {value_text} (stopped: {stop})" if found else f"no root: {stop}"
    fig.suptitle(f"Calibration of {param} for {name}: {title}", fontsize=10)
    fig.tight_layout()
    out = a.out or os.path.join(a.dir, "calibrate.png")
    fig.savefig(out + ".tmp.png")
    os.replace(out + ".tmp.png", out)  # atomically: no half-written picture
    print(f"plot_calibrate.py: wrote {out}")


if __name__ == "__main__":
    main()
