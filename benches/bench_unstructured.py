"""Grid against unstructured sweeps, side by side in one run: each rate (medians of 5)
and their ratio.

* grid: vehicle I, 1000 k x 100 n (k 300-10,000 log, n 0.3-1.6);
* unstructured: 1e6 random designs of vehicle I, weight, track width, initial tension and
  road-wheel radius (below 0.37 m: the wheels may not overlap) varied by +-30 % around
  Table 1, k 300-10,000 (log-uniform),
  n 0.3-1.6, every point different (no grid structure for warm starts to follow).

Run: python benches/bench_unstructured.py [--points 1e6] [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import trackpressure as tp


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=float, default=1e6)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    t = tp.paper_vehicle("I")
    rng = np.random.default_rng(16)
    m = int(args.points)

    def vary(v):
        return v * rng.uniform(0.7, 1.3, m)

    designs = {
        "weight": vary(t.weight),
        "track_width": vary(t.track_width),
        "initial_tension": vary(t.initial_tension),
        "road_wheel_radius": np.minimum(vary(t.road_wheel_radius), 0.37),  # wheels may not overlap
    }
    k = np.exp(rng.uniform(np.log(300.0), np.log(1e4), m))
    n = rng.uniform(0.3, 1.6, m)
    ks, ns = np.geomspace(300.0, 1e4, 1000), np.linspace(0.3, 1.6, 100)[:, None]
    grid, free, iters = [], [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        g = tp.sweep(t, k=ks, n=ns, outputs=("mmp", "iterations"))
        grid.append(g.size / (time.perf_counter() - t0))
        t0 = time.perf_counter()
        u = tp.sweep(t, k=k, n=n, outputs=("mmp", "iterations"), **designs)
        free.append(u.size / (time.perf_counter() - t0))
        iters.append((float(np.nanmean(g.iterations)), float(np.nanmean(u.iterations))))
    gr, fr = statistics.median(grid), statistics.median(free)
    print(f"grid 1000 k x 100 n: {gr:,.0f} solves/s, {iters[-1][0]:.2f} Newton iterations a point")
    print(
        f"unstructured {m:,} random designs: {fr:,.0f} solves/s, {iters[-1][1]:.2f} iterations a point, "
        f"{100 * np.mean(u.status == 0):.2f} % converged, {100 * np.mean(u.status == 1):.2f} % invalid designs"
    )
    print(f"ratio unstructured / grid: {fr / gr:.2f}")
    # (each repetition's own ratio: the spread the medians smooth over)
    reps = ", ".join(f"{f / g:.2f}" for g, f in zip(grid, free))
    print(f"ratios of the {args.repeat} repetitions (grid then unstructured, back to back): {reps}")


if __name__ == "__main__":
    main()
