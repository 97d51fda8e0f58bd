"""Speed of trackpressure against a straightforward SciPy implementation of the same model.

The baseline is tests/reference.py: scipy.optimize.root (MINPACK hybrd) on eqs 18/38/45,
scipy.integrate.quad for the improper integrals, fsolve for the exact geometry — warm-
started along the sweep from the previous point, as a user of SciPy would. Both solve the
same points of vehicle I, one thread each: the k axis of the 1000 k x 100 n grid (1000
values log-spaced over 350-8500) at a few n, and a coarse 60-point axis where warm starts
help less; the SciPy solutions are checked against ours. Then trackpressure alone on the
whole grid (1000 k x 100 n) with both cores, and the median time of one tp.solve
call from Python. trackpressure times are medians of repeated runs (the machine is noisy);
SciPy's is one run (seconds long).

Run: python benches/bench_scipy.py [--points 1000] [--n 1.0 1.3]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
import reference as ref  # noqa: E402
import trackpressure as tp  # noqa: E402


def scipy_sweep(track, ks, n):
    p = ref.params_from_track(track)
    pbar = track.weight / (2 * track.track_width * track.road_wheel_span)
    out = []
    guess = None
    for k in ks:
        if guess is None:
            zbar = (pbar / k) ** (1 / n)
            s0 = 1.02 * zbar
            guess = (
                s0,
                0.2 * math.acos(1 - s0 / p.r),
                0.9 * (p.r * math.cos(0.2 * math.acos(1 - s0 / p.r)) - p.r + s0),
            )
        o = ref.solve(p, k, n, guess)
        out.append(o)
        guess = (o["s"], o["phi_c"], o["z_m"])
    return out


def compare(track, ks, n, reps=15):
    """(SciPy s, trackpressure s, max |ds/s|, SciPy successes) on the points ks at n."""
    t0 = time.perf_counter()
    sp = scipy_sweep(track, ks, n)
    t_sp = time.perf_counter() - t0
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        ours = tp.sweep(track, k=ks, n=n, threads=1)
        times.append(time.perf_counter() - t0)
    dev = max(abs(o["s"] / s - 1) for o, s in zip(sp, ours.sinkage) if o["success"])
    return t_sp, statistics.median(times), dev, sum(o["success"] for o in sp)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=1000, help="k values of the fine axis (the grid's)")
    ap.add_argument(
        "--n",
        type=float,
        nargs="+",
        default=[1.0, 1.3],
        help="values of n compared (the baseline has no lift-off branch: n >= 1)",
    )
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # quad's accuracy warnings in the baseline
    track = tp.paper_vehicle("I")
    rows = []
    for label, m in (("fine k axis", args.points), ("coarse axis", 60)):
        ks = np.geomspace(350, 8500, m)
        for n in args.n:
            rows.append((label, n, m, *compare(track, ks, n)))
    print("SciPy baseline vs trackpressure (vehicle I, k log-spaced 350-8500, one thread each, same points)")
    head = ("axis", "n", "points", "SciPy solves/s", "tp solves/s", "ratio", "max |ds/s|", "SciPy ok")
    print("{:>14} {:>5} {:>7} {:>15} {:>12} {:>8} {:>11} {:>9}".format(*head))
    for label, n, m, t_sp, t_tp, dev, ok in rows:
        print(
            f"{label:>14} {n:5.2f} {m:7d} {m / t_sp:15.1f} {m / t_tp:12.0f} {t_sp / t_tp:8.0f} {dev:11.1e} {ok:>5d}/{m}"
        )

    # the whole grid, all cores
    kk = np.geomspace(350, 8500, 1000)
    nn = np.linspace(0.3, 1.6, 100)
    tp.sweep(track, k=kk[:64], n=1.0)  # warm up the thread pool
    runs = []
    for _ in range(5):
        t0 = time.perf_counter()
        big = tp.sweep(track, k=kk[None, :], n=nn[:, None])
        runs.append(time.perf_counter() - t0)
    best, med = min(runs), statistics.median(runs)
    print(
        f"\ngrid 1000 k x 100 n, {os.cpu_count()} cores, 5 runs: best {big.size / best:,.0f} solves/s, "
        f"median {big.size / med:,.0f} ({int(big.converged.sum())}/{big.size} converged)"
    )

    # one solve from Python
    terr = tp.Terrain(k=2000.0, n=1.0)
    times = []
    for _ in range(2000):
        t0 = time.perf_counter()
        tp.solve(track, terr)
        times.append(time.perf_counter() - t0)
    print(f"one tp.solve from Python: median {statistics.median(times) * 1e6:.1f} us")


if __name__ == "__main__":
    main()
