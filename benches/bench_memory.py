"""Speed of the terrain's memory against the static general model, vehicle I on sandy loam
(k0 = 0, Au = 5e5 kN/m^4):

* cold ``tp.solve(..., model="general", travel=...)`` against the static general solve of
  the same design, medians of repeated calls, and their ratio;
* a sweep over 40 k with memory (one thread) against the same sweep without, per point.

Run: python benches/bench_memory.py
"""

from __future__ import annotations

import numpy as np
from bench_general import median_time  # run from benches/ or as python benches/bench_memory.py

import trackpressure as tp


def main() -> None:
    t = tp.paper_vehicle("I")
    terrain = tp.terrain("sandy-loam").replace(k0=0.0, Au=5e5)
    for travel in ("sprocket-first", "idler-first"):
        static = median_time(lambda: tp.solve(t, terrain, model="general"), 15)
        mem = median_time(lambda travel=travel: tp.solve(t, terrain, model="general", travel=travel), 7)
        res = tp.solve(t, terrain, model="general", travel=travel)
        print(
            f"cold solve, {travel}: {mem * 1e3:.2f} ms against {static * 1e3:.2f} ms static "
            f"({mem / static:.1f} x; {res.iterations} Newton iterations, {res.continuation_steps} continuation steps)"
        )
    k = terrain.k_for(t.track_width) * np.linspace(0.8, 1.2, 40)
    plain = median_time(lambda: tp.sweep(t, k=k, n=terrain.n, model="general", threads=1), 3)
    mem_kw = dict(model="general", travel="sprocket-first", k0=0.0, Au=5e5, threads=1)
    mem = median_time(lambda: tp.sweep(t, k=k, n=terrain.n, **mem_kw), 3)
    sw = tp.sweep(t, k=k, n=terrain.n, **mem_kw)
    print(
        f"sweep over 40 k (one thread): {mem / 40 * 1e3:.2f} ms a point with memory, "
        f"{plain / 40 * 1e3:.3f} ms without ({mem / plain:.1f} x; {sw.iterations.mean():.1f} Newton iterations a point)"
    )


if __name__ == "__main__":
    main()
