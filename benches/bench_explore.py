"""Server time per change in the design explorer (what its corner shows): one change of a
control — the track width, then the CG offset — solved and drawn (side view, pressure,
wheel maxima, drawbar pull over the slips and at the slip, the output table), without a
browser, for both models, vehicle I on sandy loam; with the general model also through
lift-offs (CG up to 0.3 L forward) and with a pull at a hitch.

Run: python benches/bench_explore.py
"""

from __future__ import annotations

import time

import numpy as np

import trackpressure as tp
from trackpressure.explorer import Explorer


def per_change(ex: Explorer, changes: list[tuple[object, str | float]]) -> np.ndarray:
    out = []
    for widget, value in changes:
        t0 = time.perf_counter()
        widget.value = value  # type: ignore[attr-defined]
        out.append(time.perf_counter() - t0)
        assert not ex.message.visible, ex.message.object
    return np.array(out) * 1e3


def main() -> None:
    t = tp.paper_vehicle("I")
    for model in ("periodic", "general"):
        ex = Explorer(t, name="vehicle I")
        ex.model.value = model
        widths = [f"{w:.3f}" for w in np.linspace(0.5, 0.8, 31)]
        ms = per_change(ex, [(ex.fields["track_width"], w) for w in widths])
        print(f"{model:8s} model, track_width changes: median {np.median(ms):.1f} ms, max {ms.max():.1f} ms per change")
    ex = Explorer(t, name="vehicle I")
    half = t.road_wheel_span / 2
    cgs = [round(c, 2) for c in np.linspace(-0.3 * half, 0.6 * half, 31)]
    ms = per_change(ex, [(ex.cg, c) for c in cgs])
    print(f"general  model, cg_offset changes through lift-off: median {np.median(ms):.1f} ms, max {ms.max():.1f} ms")
    ex.cg.value = 0.3
    ex.use_hitch.value = True
    ms = per_change(ex, [(ex.hitch, h) for h in (0.3, 0.6, 0.9)])
    print(
        f"general  model with a hitch (drawbar pull over {len(ex.last['traction'].slip)} slips): "
        f"median {np.median(ms):.0f} ms per change"
    )


if __name__ == "__main__":
    main()
