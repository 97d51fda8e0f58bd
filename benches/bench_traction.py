"""Traction over design x slip grids in the core, beside the pressure sweeps' speed:
vehicle I on sandy loam (K = 0.025 m assumed), 1000 weights x 100
initial tensions x 31 slips, beside the pressure-only sweep of the same designs.

Run: python benches/bench_traction.py
"""

from __future__ import annotations

import statistics
import time

import numpy as np

import trackpressure as tp


def main() -> None:
    t = tp.paper_vehicle("I")
    terrain = tp.terrain("sandy-loam").replace(K=0.025)
    slips = np.linspace(0.0, 0.6, 31)
    w = np.linspace(350.0, 650.0, 1000)
    t0s = np.linspace(10.0, 80.0, 100)[:, None]
    trac, pres = [], []
    for _ in range(3):
        a = time.perf_counter()
        r = tp.traction_sweep(t, terrain, slips, weight=w, initial_tension=t0s)
        trac.append(r.status.size / (time.perf_counter() - a))
        a = time.perf_counter()
        p = tp.sweep(t, terrain=terrain, weight=w, initial_tension=t0s, outputs=("mmp",))
        pres.append(p.size / (time.perf_counter() - a))
    tr, pr = statistics.median(trac), statistics.median(pres)
    print(
        f"traction, 1e5 designs x {len(slips)} slips: {tr:,.0f} designs/s ({tr * len(slips):,.0f} design-slips/s), "
        f"{100 * np.mean(r.status == 0):.2f} % converged; pressure alone {pr:,.0f} designs/s; ratio {tr / pr:.3f}"
    )


if __name__ == "__main__":
    main()
