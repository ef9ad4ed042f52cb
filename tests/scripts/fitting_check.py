#!/usr/bin/env python3
"""scripts/fit_mohr_coulomb.py and scripts/fit_bekker.py on synthetic sweeps whose answers are known:
tau = 500 Pa + sigma tan(30 deg), and p = (4 / b + 200) z^1.5 kPa for plates of 0.1, 0.15 and 0.2 m.
Exit status 1 with the difference when a fit misses."""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def write_sweep(folder, header, rows):
    os.makedirs(folder)
    with open(os.path.join(folder, "sweep.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def close(name, got, want, tolerance):
    if abs(got - want) > tolerance:
        print("%s: got %.6g, want %.6g (tolerance %g)" % (name, got, want, tolerance))
        return False
    print("%s: %.6g (want %.6g)" % (name, got, want))
    return True


def main():
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        # Mohr-Coulomb: four normal stresses, the peak and the residual on the same line.
        cell = os.path.join(tmp, "cell")
        rows = []
        for k, sigma in enumerate((1000.0, 2000.0, 4000.0, 8000.0)):
            tau = 500.0 + sigma * math.tan(math.radians(30))
            rows.append([k + 1, sigma / 1e3, tau / 1e3, sigma / 1e3, tau / 1e3, sigma / 1e3, 0, ""])
        rows.append([5, 9.0, 99.0, 9.0, 99.0, 9.0, 1, "failed"])  # a failed run is left out
        write_sweep(cell, ["run", "normal_stress_kPa", "peak_shear_stress_kPa", "peak_normal_stress_kPa",
                           "residual_shear_stress_kPa", "stress", "exit_status", "error"], rows)
        out = os.path.join(tmp, "mc.csv")
        subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "fit_mohr_coulomb.py"), cell, "--csv", out,
                        "--plot", os.path.join(tmp, "mc.png")], check=True)
        for row in csv.DictReader(open(out)):
            ok &= close("%s cohesion" % row["fit"], float(row["cohesion_Pa"]), 500.0, 0.1)
            ok &= close("%s friction angle" % row["fit"], float(row["friction_angle_deg"]), 30.0, 0.01)
            ok &= close("%s runs" % row["fit"], float(row["runs"]), 4, 0)
        # Bekker: three plates on the strip of 0.12 m.
        bev = os.path.join(tmp, "bev")
        rows = []
        for k, b in enumerate((0.1, 0.15, 0.2)):
            rows.append([k + 1, b, 0, ""])
        write_sweep(bev, ["run", "plate", "exit_status", "error"], rows)
        for k, b in enumerate((0.1, 0.15, 0.2)):
            run = os.path.join(bev, "run_%03d" % (k + 1))
            os.makedirs(run)
            record = {"parameters": {"plate": {"value": b}, "width": {"value": 0.12}, "sinkage": {"value": 0.1},
                                     "snow": {"value": "synthetic"}}}
            json.dump(record, open(os.path.join(run, "run.json"), "w"))
            with open(os.path.join(run, "bevameter.csv"), "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["time_s", "sinkage_m", "plate_fz_N", "bonds_intact", "bonds_broken"])
                for i in range(101):
                    z = 0.1 * i / 100
                    p = (4.0 / b + 200.0) * z ** 1.5  # kPa
                    w.writerow([i * 0.01, z, p * 1e3 * b * 0.12, 0, 0])
        out = os.path.join(tmp, "bekker.csv")
        subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "fit_bekker.py"), bev, "--csv", out,
                        "--plot", os.path.join(tmp, "bekker.png")], check=True)
        row = next(csv.DictReader(open(out)))
        ok &= close("n", float(row["n"]), 1.5, 1e-3)
        ok &= close("k_c", float(row["k_c_kN_per_m_n1"]), 4.0, 0.01)
        ok &= close("k_phi", float(row["k_phi_kN_per_m_n2"]), 200.0, 0.01)
    print("all fits as expected" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
