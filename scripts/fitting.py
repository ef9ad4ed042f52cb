"""What the fitting scripts share (fit_mohr_coulomb.py, fit_bekker.py): a least-squares line with its
standard errors, and writing a fit's table and figure."""
import argparse
import csv
import math


def least_squares_line(xs, ys):
    """(intercept, slope, intercept's standard error, slope's standard error) of y = a + b x; the
    errors are 0 with two points. Needs two or more different x."""
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if n < 2 or sxx == 0:
        raise ValueError("a line needs two or more different x")
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    intercept = my - slope * mx
    if n < 3:
        return intercept, slope, 0.0, 0.0
    var = sum((y - intercept - slope * x) ** 2 for x, y in zip(xs, ys)) / (n - 2)
    return intercept, slope, math.sqrt(var * (1.0 / n + mx * mx / sxx)), math.sqrt(var / sxx)


def save(fig, plot_path, csv_path, table, dpi=120):
    """The figure as PNG and the table (a list of dicts with the same keys) as CSV."""
    fig.tight_layout()
    fig.savefig(plot_path, dpi=dpi)
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0].keys()))
        w.writeheader()
        w.writerows(table)
    print("wrote", csv_path, "and", plot_path)


def arguments(doc, default_title, argv):
    """The fitting scripts' command line: SWEEP_DIR ... --csv OUT.csv --plot OUT.png [--title T]."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweeps", nargs="+")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--plot", required=True)
    ap.add_argument("--title", default=default_title)
    return ap.parse_args(argv)
