#!/usr/bin/env python3
"""A model of a distributed Firn run's parallel efficiency from what one step sends (docs/cluster.md).

Per rank and step: compute n / r (n particles owned, r particle-steps/s of one core, measured),
plus the pairs and bonds with a ghost, computed on both ranks (about half the ghost fraction of the
work again), plus the halo: 2 x peers messages of latency a and 72 bytes (9 doubles) a ghost each
way at bandwidth b, and one sum over the ranks (log2 P latencies). Ghosts of a cubic box of n
particles: 6 n^(2/3) (rho^(1/3) h), rho spheres per m^3, h the halo depth (2 rmax + skin).

  scaling_model.py [--rate R] [--latency A] [--bandwidth B] [--layer L] [--total N]
"""
import argparse
import math


def efficiency(n, ranks, rate, latency, bandwidth, layer, peers=26):
    ghosts = min(6.0 * n ** (2.0 / 3.0) * layer, 26.0 * n)
    compute = n / rate
    duplicate = 0.5 * ghosts / n * compute
    halo = 2 * peers * latency + 2 * 72.0 * ghosts / bandwidth + math.log2(max(ranks, 2)) * latency
    return compute / (compute + duplicate + halo), ghosts, halo


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rate", type=float, default=4.0e6, help="particle-steps/s of one core (measured: 2 ranks of the 1M bonded sample)")
    ap.add_argument("--latency", type=float, default=2e-6, help="s per message (InfiniBand: 1-2 us; 10 GbE TCP: about 20 us)")
    ap.add_argument("--bandwidth", type=float, default=1e9, help="bytes/s per rank (a 100 Gb/s link shared by 12 ranks)")
    ap.add_argument("--layer", type=float, default=1.22, help="rho^(1/3) h: 1.22 for 1 mm spheres at 400 kg/m^3 (measured 8,814 ghosts on a 8.5e-3 m^2 cut)")
    ap.add_argument("--total", type=float, default=1.0e6, help="spheres of the strong-scaling case (the paper's large test)")
    a = ap.parse_args()
    print(f"rate {a.rate:.3g} particle-steps/s a core, latency {a.latency:.3g} s, bandwidth {a.bandwidth:.3g} B/s, layer {a.layer}")
    print("| ranks | strong: spheres a rank | ghosts | halo ms/step | efficiency | weak (1e5 a rank): efficiency |")
    print("|---|---|---|---|---|---|")
    for ranks in (8, 16, 32, 64, 128, 256, 512, 1024):
        n = a.total / ranks
        e, g, h = efficiency(n, ranks, a.rate, a.latency, a.bandwidth, a.layer)
        ew, _, _ = efficiency(1e5, ranks, a.rate, a.latency, a.bandwidth, a.layer)
        print(f"| {ranks} | {n:.3g} | {g:.3g} | {1e3 * h:.3g} | {e:.2f} | {ew:.2f} |")


if __name__ == "__main__":
    main()
