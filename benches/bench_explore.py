"""Server time per change in the design explorer (what its corner shows): one change of a
control — the track width, then the CG offset — solved and drawn (side view, pressure,
wheel maxima, drawbar pull over the slips and at the slip, the output table), without a
browser, for both models, vehicle I on sandy loam; with the general model also through
lift-offs (CG up to 0.3 L forward) and with a pull at a hitch.

With ``--served``: the app served and driven in headless chromium (Debian's, through its
chromedriver), the server time its corner shows after each of 20 track widths (it then
includes sending the views' changes to the page; the browser shares the machine's cores).

Run: python benches/bench_explore.py [--served]
"""

from __future__ import annotations

import pathlib
import sys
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


def served() -> None:
    sys.path.insert(0, str(pathlib.Path(__file__).parents[1] / "tests"))
    import browser

    shown = []
    with browser.served("I") as url, browser.chromium("/usr/bin/chromium", "/usr/bin/chromedriver") as driver:
        driver.get(url)
        browser.wait_for(driver, 'td.tp-out[data-name="mmp"]')
        for w in np.linspace(0.5, 0.8, 21)[1:]:
            design = tp.paper_vehicle("I").replace(track_width=float(w))
            want = f"{tp.solve(design, _SANDY, model='general').mmp:.5g}"
            browser.type_into(driver, "track_width", f"{w:.3f}")
            browser.wait_for(driver, 'td.tp-out[data-name="mmp"]', shows=lambda x, want=want: x == want)
            text = browser.text(driver, browser.wait_for(driver, ".tp-timing", ".tp-timing-ms"))
            shown.append(float(text.split()[1]))
    ms = np.array(shown)
    print(f"served, general model, track_width changes: median {np.median(ms):.1f} ms, max {ms.max():.1f} ms shown")


_SANDY = tp.terrain("sandy-loam").replace(K=0.025)

if __name__ == "__main__":
    served() if "--served" in sys.argv else main()
