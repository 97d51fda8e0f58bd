"""Latency of single calls from Python: tp.solve and a one-point tp.sweep of vehicle I at
k = 2000 and n = 1.0 / 0.8, measured alternately in rounds (the machine is noisy), each
round the best of 3 timeit runs; printed: the median and the best round.

Run: python benches/bench_latency.py [--rounds 7] [--number 2000]
"""

from __future__ import annotations

import argparse
import statistics
import timeit

import trackpressure as tp


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--number", type=int, default=2000)
    args = ap.parse_args()
    t = tp.paper_vehicle("I")
    calls = {}
    for n in (1.0, 0.8):
        terr = tp.Terrain(k=2000.0, n=n)
        calls[f"tp.solve, n = {n}"] = lambda terr=terr: tp.solve(t, terr)
        calls[f"one-point tp.sweep, n = {n}"] = lambda n=n: tp.sweep(t, k=2000.0, n=n)
    times: dict[str, list[float]] = {name: [] for name in calls}
    for f in calls.values():  # warm-up
        for _ in range(500):
            f()
    for _ in range(args.rounds):
        for name, f in calls.items():
            best = min(timeit.repeat(f, number=args.number, repeat=3)) / args.number
            times[name].append(best * 1e6)
    for name, v in times.items():
        print(f"{name}: median {statistics.median(v):.2f} us, best {min(v):.2f} us")
    for n in (1.0, 0.8):
        sweep, solve = (statistics.median(times[f"{what}, n = {n}"]) for what in ("one-point tp.sweep", "tp.solve"))
        ratio = sweep / solve
        print(f"one-point sweep / solve at n = {n}: {ratio:.2f}")


if __name__ == "__main__":
    main()
