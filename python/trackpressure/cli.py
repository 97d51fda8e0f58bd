"""The ``trackpressure`` command."""

from __future__ import annotations

import argparse
import json
import math
import sys

from . import _core
from .model import PAPER_VEHICLES, ConvergenceError, Terrain, TrackSystem, paper_vehicle, solve

EXIT_OK, EXIT_SOLVER, EXIT_USAGE = 0, 1, 2


class UsageError(Exception):
    """Bad input on the command line: exit code 2."""


def parse_terrain(text: str) -> Terrain:
    """'k=2000,n=1' or 'kc=0.99,kphi=1528.43,n=1.1'."""
    parts = {}
    for item in text.split(","):
        if "=" not in item:
            raise UsageError(
                f"terrain {text!r}: expected key=value pairs such as k=2000,n=1 or kc=5.27,kphi=1515,n=0.7"
            )
        key, val = item.split("=", 1)
        try:
            parts[key.strip().lower()] = float(val)
        except ValueError:
            raise UsageError(f"terrain {text!r}: {key.strip()} = {val!r} is not a number") from None
    keys = set(parts)
    try:
        if keys == {"k", "n"}:
            return Terrain(k=parts["k"], n=parts["n"])
        if keys == {"kc", "kphi", "n"}:
            return Terrain.bekker(k_c=parts["kc"], k_phi=parts["kphi"], n=parts["n"])
    except ValueError as e:
        raise UsageError(f"terrain {text!r}: {e}") from None
    raise UsageError(f"terrain {text!r}: give k and n, or kc, kphi and n")


def load_vehicle(name: str) -> TrackSystem:
    if name in PAPER_VEHICLES:
        return paper_vehicle(name)
    raise UsageError(f"vehicle {name!r} is unknown: give one of {', '.join(PAPER_VEHICLES)}")


def cmd_paper(args) -> int:
    from . import paper

    exact = paper.table2("exact")
    lin = paper.table2("linearized")
    ratios = paper.quoted_ratios()
    slope, rising = paper.slope_and_monotonicity()
    print(paper.format_report(exact, lin, ratios, slope, rising))
    if args.out:
        paths = paper.write_figures(args.out)
        print(f"\nwrote {len(paths)} figures to {args.out}:")
        for p in paths:
            print(f"  {p}")
    return EXIT_OK


def cmd_solve(args) -> int:
    track = load_vehicle(args.vehicle)
    terrain = parse_terrain(args.terrain)
    res = solve(track, terrain, geometry=args.geometry)
    if args.json:
        d = res.as_dict()
        d["warnings"] = list(d["warnings"])
        d["k"] = res.k
        d["n"] = res.n
        d["rowland_mmp"] = res.rowland_mmp
        print(json.dumps(d, indent=2, default=lambda v: None if isinstance(v, float) and not math.isfinite(v) else v))
    else:
        print(f"vehicle {args.vehicle}")
        print(res.summary())
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="trackpressure",
        description="Ground pressure under tracked vehicles (Garber & Wong 1981), solved in Rust.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    sp = sub.add_parser(
        "paper",
        help="reproduce the paper's Table 2, quoted ratios and Figs. 7-10",
        description="Reproduce the paper's numerical results from its five track systems.",
        epilog="example: trackpressure paper --out figures/",
    )
    sp.add_argument("--out", metavar="DIR", help="write Figs. 7-10 and five side views as PNG files here")
    sp.set_defaults(func=cmd_paper)
    ss = sub.add_parser(
        "solve",
        help="solve one vehicle on one terrain",
        description="Solve one track system on one terrain and print a summary.",
        epilog="example: trackpressure solve I --terrain k=2000,n=1",
    )
    ss.add_argument("vehicle", help=f"a paper vehicle ({', '.join(PAPER_VEHICLES)})")
    ss.add_argument("--terrain", required=True, help="k=...,n=... or kc=...,kphi=...,n=...")
    ss.add_argument("--geometry", choices=("exact", "linearized"), default="exact")
    ss.add_argument("--json", action="store_true", help="print the outputs as JSON")
    ss.set_defaults(func=cmd_solve)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (UsageError, ValueError) as e:
        print(f"trackpressure: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except ConvergenceError as e:
        print(f"trackpressure: solver failure: {e}", file=sys.stderr)
        return EXIT_SOLVER


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

__all__ = ["main", "_core"]
