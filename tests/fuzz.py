"""Random track systems over wide (valid) ranges, solved by trackpressure and checked by the
independent equations of ``reference.py``.

Used by ``test_fuzz.py`` (a fixed, seeded set in every run) and run by hand for the
long campaign whose figures the README states::

    python tests/fuzz.py --designs 100000 --seed 1 --jobs 2

A design counts as *wrong* when ``tp.solve`` returns it (``converged``) but the reference's
relative residuals at the returned state exceed 1e-9; as *failed* when ``tp.solve`` raises
``ConvergenceError``; as *invalid* when the track system or terrain is refused with
``ValueError`` (the design leaves the model, e.g. a track sagging below the ground); as
*outside* when the solve fails and says that the suspension geometry leaves the model on
the way (no admissible state at the tensions the terrain asks for).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

import reference as ref  # noqa: E402
import trackpressure as tp  # noqa: E402

#: a returned result must satisfy the independent equations to this (relative)
WRONG = 1e-9

VEHICLES = ("I", "II", "III", "IV", "V")


def design(rng: np.random.Generator) -> tuple[dict, float, float]:
    """One random design: TrackSystem fields (a dict), k and n. Wide ranges around the
    paper's five: scales of 1/4 to 4 (weight, width, tension), 1/10 to 10 or infinite
    (stiffnesses), 0 to 3 times the track weight, wheel counts 2-10, rollers 0-6, angles
    10-80 deg; k from soft (uniform sinkage r/2) to firm (1 mm), n 0.2-2."""
    base = tp.paper_vehicle(VEHICLES[rng.integers(5)])

    def logu(lo, hi):
        return math.exp(rng.uniform(math.log(lo), math.log(hi)))

    f = base.to_dict()
    f["track_pitch"] = None
    f["weight"] *= logu(0.25, 4)
    f["track_width"] *= logu(0.5, 2)
    f["road_wheel_radius"] *= logu(0.6, 1.6)
    f["road_wheels"] = int(rng.integers(2, 11))
    f["rollers"] = int(rng.integers(0, 7))
    spacing = logu(2.1, 5.0) * f["road_wheel_radius"]  # axis to axis
    f["road_wheel_span"] = spacing * (f["road_wheels"] - 1)
    f["sprocket_angle_deg"] = rng.uniform(10, 80)
    f["idler_angle_deg"] = rng.uniform(10, 80)
    f["idler_height"] *= logu(0.5, 2)
    f["sprocket_radius"] *= logu(0.6, 1.6)
    f["idler_radius"] *= logu(0.6, 1.6)
    f["suspension_stiffness"] = math.inf if rng.random() < 0.2 else f["suspension_stiffness"] * logu(0.1, 10)
    f["tensioner_stiffness"] = math.inf if rng.random() < 0.3 else 1000.0 * logu(0.1, 10)
    f["track_weight"] = base.track_weight * rng.uniform(0, 3)
    f["initial_tension"] *= logu(0.25, 4)
    n = rng.uniform(0.2, 2.0)
    ngp = f["weight"] / (2 * f["track_width"] * f["road_wheel_span"])
    zbar = logu(0.001, 0.5 * f["road_wheel_radius"])
    k = ngp / zbar**n
    return f, k, n


def check(fields: dict, k: float, n: float) -> tuple[str, float, str]:
    """(outcome, worst independent residual, message): outcome one of "invalid",
    "outside", "failed", "ok", "wrong"."""
    try:
        track = tp.TrackSystem(**fields)
        terrain = tp.Terrain(k=k, n=n)
    except ValueError as e:
        return "invalid", math.nan, str(e)
    try:
        r = tp.solve(track, terrain)
    except ValueError as e:
        return "invalid", math.nan, str(e)
    except tp.ConvergenceError as e:
        return ("outside" if "leaves the model" in str(e) else "failed"), e.residual, str(e)
    worst = independent_residual(r)
    if not (r.converged and r.residual <= WRONG and worst <= WRONG):
        return "wrong", worst, f"reported residual {r.residual:.2e}, independent {worst:.2e}"
    return "ok", worst, ""


def independent_residual(r: tp.Result) -> float:
    """The largest relative residual of (18), (38), (45) of reference.py at the state of r."""
    p = ref.params_from_track(r.track)
    try:
        res, _ = ref.relative_residuals(
            p, r.k, r.n, r.sinkage, math.radians(r.junction_angle_deg), r.min_sinkage, x0=r.liftoff_half_length
        )
    except (RuntimeError, ValueError, ZeroDivisionError, OverflowError) as e:
        print(f"reference failed at {r.track}: {e}", file=sys.stderr)
        return math.inf
    return float(np.max(np.abs(res)))


def campaign(designs: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    counts = {"invalid": 0, "outside": 0, "failed": 0, "ok": 0, "wrong": 0}
    examples: dict[str, list] = {"failed": [], "wrong": []}
    worst_ok = 0.0
    for _ in range(designs):
        f, k, n = design(rng)
        outcome, worst, msg = check(f, k, n)
        counts[outcome] += 1
        if outcome == "ok":
            worst_ok = max(worst_ok, worst)
        elif outcome in examples and len(examples[outcome]) < 20:
            examples[outcome].append((f, k, n, msg))
    return {"counts": counts, "worst_ok": worst_ok, "examples": examples}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args(argv)
    t0 = time.time()
    per = -(-a.designs // a.jobs)
    seeds = [a.seed * 1000 + j for j in range(a.jobs)]
    if a.jobs == 1:
        parts = [campaign(a.designs, seeds[0])]
    else:
        from multiprocessing import Pool

        with Pool(a.jobs) as pool:
            parts = pool.starmap(campaign, [(per, s) for s in seeds])
    counts = {key: sum(p["counts"][key] for p in parts) for key in parts[0]["counts"]}
    worst = max(p["worst_ok"] for p in parts)
    valid = counts["ok"] + counts["wrong"] + counts["failed"] + counts["outside"]
    print(f"designs {sum(counts.values())}, seed {a.seed}, {time.time() - t0:.0f} s")
    for key, v in counts.items():
        print(f"  {key:8s} {v}")
    if valid:
        print(f"  solved {100 * counts['ok'] / valid:.3f} % of the valid designs")
        print(f"  solved {100 * counts['ok'] / (valid - counts['outside']):.3f} % of those not outside the model")
    print(f"  worst independent residual of a returned result: {worst:.2e}")
    for kind in ("wrong", "failed"):
        for p in parts:
            for f, k, n, msg in p["examples"][kind][:3]:
                print(f"{kind}: k={k!r} n={n!r} {msg}\n    {f}")
    return 1 if counts["wrong"] else 0


if __name__ == "__main__":
    sys.exit(main())
