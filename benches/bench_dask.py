"""Throughput of the Dask sweep with 1 and 2 local worker processes (one thread each).

Run: python benches/bench_dask.py [--points 200000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from distributed import Client, LocalCluster

import trackpressure as tp
from trackpressure import dask as tpd


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--points", type=int, default=200_000)
    args = ap.parse_args()
    track = tp.paper_vehicle("I")
    nn = max(1, args.points // 1000)
    ks = np.geomspace(350, 8500, 1000)[None, :]
    ns = np.linspace(0.3, 1.6, nn)[:, None]
    rates = {}
    for workers in (1, 2):
        with (
            LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None, host="127.0.0.1"
            ) as cluster,
            Client(cluster) as client,
        ):
            tpd.sweep(track, ks[:, :128], ns[:1], client=client)  # warm up the workers
            t0 = time.perf_counter()
            r = tpd.sweep(track, ks, ns, client=client, chunk_points=16 * 1024)
            dt = time.perf_counter() - t0
            rates[workers] = r.size / dt
            print(f"{workers} worker(s): {r.size} points in {dt:.2f} s = {rates[workers]:,.0f} solves/s")
    print(f"ratio 2 / 1 workers: {rates[2] / rates[1]:.2f}")


if __name__ == "__main__":
    main()
