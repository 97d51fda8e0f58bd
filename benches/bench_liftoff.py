"""Speed of the general model where the track leaves the ground, vehicle I on sandy loam.

* cold ``tp.solve(..., model="general")`` with the CG 0.1 L forward (full contact) and
  0.2 L, 0.3 L forward (the rear wheels in the air), medians of repeated calls, and the
  ratios to the full-contact solve;
* a sweep along cg_offset from 0 to 0.3 L through the lift-off (one thread), against the
  cold solves of the same points.

Run: python benches/bench_liftoff.py
"""

from __future__ import annotations

import time

import numpy as np
from bench_general import median_time  # run from benches/ or as python benches/bench_liftoff.py

import trackpressure as tp


def main() -> None:
    t = tp.paper_vehicle("I")
    terrain = tp.terrain("sandy-loam")
    big_l = t.road_wheel_span
    full = None
    for frac in (0.1, 0.2, 0.3):
        design = t.replace(cg_offset=frac * big_l)
        res = tp.solve(design, terrain, model="general")
        dt = median_time(lambda design=design: tp.solve(design, terrain, model="general"), 15)
        full = dt if full is None else full
        air = res.wheels_in_the_air or "none"
        print(
            f"cold solve, cg_offset {frac:.1f} L: {dt * 1e3:.2f} ms ({dt / full:.1f} x the full-contact solve), "
            f"wheels in the air: {air}"
        )
    k = terrain.k_for(t.track_width)
    cgs = np.linspace(0.0, 0.3, 61) * big_l
    dt = median_time(lambda: tp.sweep(t, k=k, n=terrain.n, cg_offset=cgs, model="general", threads=1), 3)
    t0 = time.perf_counter()
    for c in cgs:
        tp.solve(t.replace(cg_offset=float(c)), terrain, model="general")
    cold = time.perf_counter() - t0
    sw = tp.sweep(t, k=k, n=terrain.n, cg_offset=cgs, model="general", threads=1)
    lifted = int(np.sum(sw.wheel_in_contact[:, -1] == 0))
    print(
        f"sweep along cg_offset 0 ... 0.3 L (61 points, {lifted} lifted, one thread): {dt * 1e3:.1f} ms, "
        f"{sw.iterations.mean():.1f} Newton iterations a point; cold solves {cold * 1e3:.0f} ms ({cold / dt:.0f} x)"
    )


if __name__ == "__main__":
    main()
