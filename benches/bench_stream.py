"""A sweep larger than memory, streamed to Zarr: vehicle I over a k x n grid of --points
points (default 1e8), keeping MMP and sinkage; reports the time, the rate and the peak
resident memory of the process.

Run: python benches/bench_stream.py [--points 1e8] [--chunk 262144] [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import shutil
import tempfile
import time

import numpy as np

import trackpressure as tp


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=float, default=1e8)
    ap.add_argument("--chunk", type=int, default=262_144)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    m = int(args.points)
    nk = int(round(math.sqrt(m * 10)))
    nn = max(1, m // nk)
    ks = np.geomspace(300.0, 10_000.0, nk)
    ns = np.linspace(0.3, 1.6, nn)[:, None]
    out = args.out or tempfile.mkdtemp(prefix="tp-stream-")
    path = os.path.join(out, "big.zarr")
    shutil.rmtree(path, ignore_errors=True)
    t0 = time.perf_counter()
    res = tp.sweep(tp.paper_vehicle("I"), k=ks, n=ns, out=path, chunk_size=args.chunk, outputs=("mmp", "sinkage"))
    dt = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB -> MB on Linux
    ok = float(np.mean(res.group["status"][: min(res.size, 10_000_000)] == 0))
    size = sum(os.path.getsize(os.path.join(d, f)) for d, _, fs in os.walk(path) for f in fs) / 1e9
    print(
        f"{res.size:,} points ({nn} n x {nk} k) streamed to {path}: {dt:.0f} s, {res.size / dt:,.0f} points/s, "
        f"peak RSS {rss:.0f} MB, store {size:.2f} GB, {100 * ok:.3f} % converged (first 1e7), "
        f"chunks {res.chunks_done}/{res.chunks}"
    )
    if args.out is None:
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
