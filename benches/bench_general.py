"""Speed of the general model (CG anywhere, a spring per road wheel), vehicle I (N = 7).

* a cold ``tp.solve(..., model="general")`` from Python (median of repeated calls), beside
  the periodic ``tp.solve`` and their ratio;
* a general sweep over 100 cg_offset x 1000 k on all cores,
  points converged and Newton iterations per point reported, beside the periodic grid
  (1000 k x 100 n, the same outputs) and their ratio, measured back to back;
* an unstructured general sweep (random designs) and its ratio to the grid's rate;
* a sweep along cg_offset compared point by point with cold solves.

Run: python benches/bench_general.py [--k 1000] [--cg 100] [--random 5000]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import trackpressure as tp


def median_time(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--k", type=int, default=1000)
    ap.add_argument("--cg", type=int, default=100)
    ap.add_argument("--random", type=int, default=5000)
    args = ap.parse_args()
    track = tp.paper_vehicle("I")
    terrain = tp.Terrain(k=2000.0, n=1.0)
    off = track.replace(cg_offset=0.3)
    tp.solve(off, terrain, model="general")
    t_gen = median_time(lambda: tp.solve(off, terrain, model="general"), 50)
    t_per = median_time(lambda: tp.solve(track, terrain), 200)
    print(
        f"cold solve, vehicle I, k = 2000, n = 1: general (cg 0.3 m) {t_gen * 1e6:.0f} us, "
        f"periodic {t_per * 1e6:.1f} us (ratio {t_gen / t_per:.1f})"
    )

    ks = np.geomspace(350.0, 8500.0, args.k)
    cgs = np.linspace(-0.5, 0.5, args.cg)
    # the periodic grid of benches/bench_unstructured.py, with the general sweep's outputs
    pks, pns = np.geomspace(300.0, 1e4, 1000), np.linspace(0.3, 1.6, 100)[:, None]
    rates, periodic = [], []
    for _ in range(3):
        t0 = time.perf_counter()
        res = tp.sweep(track, k=ks[None, :], n=1.0, cg_offset=cgs[:, None], model="general")
        rates.append(res.size / (time.perf_counter() - t0))
        t0 = time.perf_counter()
        g = tp.sweep(track, k=pks, n=pns)
        periodic.append(g.size / (time.perf_counter() - t0))
    ok = np.mean(res.status == 0)
    grid, per = statistics.median(rates), statistics.median(periodic)
    print(
        f"general sweep {args.cg} cg_offset x {args.k} k (all cores): {grid:,.0f} solves/s "
        f"(median of 3), {100 * ok:.2f} % converged, {np.nanmean(res.iterations):.2f} Newton iterations a point"
    )
    print(
        f"periodic grid 1000 k x 100 n (all cores, same outputs): {per:,.0f} solves/s (median of 3); "
        f"ratio general / periodic {grid / per:.3f}"
    )

    # unstructured: random designs, every point different (no line for warm starts to follow)
    rng = np.random.default_rng(16)
    m = args.random

    def vary(v):
        return v * rng.uniform(0.7, 1.3, m)

    designs = {
        "weight": vary(track.weight),
        "track_width": vary(track.track_width),
        "initial_tension": vary(track.initial_tension),
        "suspension_stiffness": vary(track.suspension_stiffness),
        "cg_offset": rng.uniform(-0.1, 0.1, m) * track.road_wheel_span,
    }
    rk = np.exp(rng.uniform(np.log(300.0), np.log(1e4), m))
    rn = rng.uniform(0.3, 1.6, m)
    t0 = time.perf_counter()
    u = tp.sweep(track, k=rk, n=rn, model="general", **designs)
    free = u.size / (time.perf_counter() - t0)
    print(
        f"unstructured general sweep, {m:,} random designs (weight, width, tension, springs +-30 %, "
        f"CG +-0.1 L, k 300-10,000, n 0.3-1.6): {free:,.0f} solves/s, {np.nanmean(u.iterations):.1f} Newton "
        f"iterations a point, {100 * np.mean(u.status == 0):.2f} % converged; "
        f"ratio to the general grid {free / grid:.3f}"
    )

    line = tp.sweep(track, k=2000.0, n=1.0, cg_offset=cgs, model="general")
    worst = 0.0
    for i in range(0, len(cgs), 10):
        cold = tp.solve(track.replace(cg_offset=float(cgs[i])), terrain, model="general")
        worst = max(
            worst,
            abs(line.mmp[i] / cold.mmp - 1),
            float(np.max(np.abs(line.wheel_sinkage[i] / cold.wheel_sinkage - 1))),
        )
    print(f"sweep along cg_offset against cold solves: largest relative difference {worst:.1e} (MMP, wheel sinkage)")


if __name__ == "__main__":
    main()
