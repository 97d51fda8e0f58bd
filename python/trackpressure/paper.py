"""Reproduce the paper's numerical results (Garber & Wong 1981, Table 2, the ratios quoted
in the text, Figs. 7-10) from the five track systems of Table 1."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from .model import PAPER_VEHICLES, Result, paper_vehicle, rowland_mmp, solve
from .model import Terrain as _Terrain

#: Table 2 of the paper: MMP (kN/m²) at k = 350 and 8500 kN/m³ (n = 1) and Rowland's MMP.
TABLE2 = {
    "I": (89.3, 238.1, 195.2),
    "II": (78.8, 259.5, 249.8),
    "III": (99.4, 278.9, 269.7),
    "IV": (55.3, 164.3, 134.2),
    "V": (39.4, 119.1, 89.7),
}

#: Where the tensioning wheel sits on each of the paper's vehicles (captions of its Fig. 6).
IDLER_END = {"I": "front", "II": "front", "III": "rear", "IV": "rear", "V": "front"}

#: k values of the paper's Fig. 7 (kN/m³).
FIG7_K = (350.0, 650.0, 2000.0, 5000.0, 8500.0)


@dataclass(frozen=True)
class Comparison:
    """One number of the paper beside ours. ``digits``: decimals the paper quotes; when
    set, the deviation is that of ours rounded to them (the paper's 3.7 is 3.65-3.75)."""

    what: str
    paper: float
    ours: float
    digits: int | None = None

    @property
    def ours_as_quoted(self) -> float:
        return self.ours if self.digits is None else round(self.ours, self.digits)

    @property
    def deviation_pct(self) -> float:
        return (self.ours_as_quoted / self.paper - 1) * 100


def _mmp(name: str, k: float, geometry: str = "exact") -> Result:
    res = solve(paper_vehicle(name), _Terrain(k=k, n=1.0), geometry=geometry)
    assert isinstance(res, Result)
    return res


def table2(geometry: str = "exact") -> list[Comparison]:
    """Table 2, ours beside the paper's."""
    rows = []
    for name in PAPER_VEHICLES:
        soft, firm, row = TABLE2[name]
        rows.append(Comparison(f"{name} MMP k=350", soft, _mmp(name, 350.0, geometry).mmp))
        rows.append(Comparison(f"{name} MMP k=8500", firm, _mmp(name, 8500.0, geometry).mmp))
        rows.append(Comparison(f"{name} Rowland MMP", row, rowland_mmp(paper_vehicle(name))))
    return rows


def quoted_ratios() -> list[Comparison]:
    """The numbers quoted in the paper's text (docs/model.md §8)."""
    i350 = _mmp("I", 350.0)
    ii350, ii8500 = _mmp("II", 350.0), _mmp("II", 8500.0)
    iii350 = _mmp("III", 350.0)
    return [
        Comparison("I k=350 MMP/MGP", 1.17, i350.mmp / i350.mgp, 2),
        Comparison("II k=8500 MMP/MGP", 3.7, ii8500.mmp / ii8500.mgp, 1),
        Comparison("III k=350 (NGP-MGP)/MGP %", 28.9, (iii350.ngp - iii350.mgp) / iii350.mgp * 100, 1),
        Comparison("II MMP(8500)/MMP(350)", 3.3, ii8500.mmp / ii350.mmp, 1),
    ]


def slope_and_monotonicity(num: int = 40) -> tuple[float, bool]:
    """Largest average slope (deg) of the five over k = 350-8500, and whether MMP rises with k."""
    from ._sweep import sweep

    res = sweep([paper_vehicle(v) for v in PAPER_VEHICLES], k=np.geomspace(350.0, 8500.0, num), n=1.0)
    if not res.converged.all():
        raise RuntimeError(f"the paper's sweep did not converge everywhere: {res.messages}")
    return float(res.average_slope_deg.max()), bool(np.all(np.diff(res.mmp, axis=1) > 0))


def format_report(rows_exact: Any, rows_lin: Any, ratios: Any, slope: Any, rising: Any) -> str:
    out = ["Table 2 (n = 1): MMP in kN/m², ours beside Garber & Wong (1981)", ""]
    out.append(f"{'':24} {'paper':>8} {'exact':>9} {'dev %':>7} {'linearized':>11} {'dev %':>7}")
    for a, b in zip(rows_exact, rows_lin):
        lin = "" if "Rowland" in a.what else f"{b.ours:11.2f} {b.deviation_pct:+7.2f}"
        out.append(f"{a.what:24} {a.paper:8.1f} {a.ours:9.2f} {a.deviation_pct:+7.2f} {lin}")
    out += ["", "Quoted in the text (dev %: ours rounded to the digits the paper quotes)", ""]
    out.append(f"{'':28} {'paper':>7} {'ours':>8} {'rounded':>8} {'dev %':>7}")
    for c in ratios:
        out.append(f"{c.what:28} {c.paper:7.2f} {c.ours:8.3f} {c.ours_as_quoted:8.2f} {c.deviation_pct:+7.2f}")
    out.append(f"{'largest average slope, deg':28} {'< 11':>7} {slope:8.2f}")
    out.append(f"{'MMP rises with k (all five)':28} {'yes':>7} {'yes' if rising else 'NO':>8}")
    return "\n".join(out)


def write_figures(out_dir: str, dpi: int = 110) -> list[str]:
    """Figs. 7-10 and the five side views as PNG files in out_dir; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plot import plot_pressure, plot_side_view, plot_vs_k

    os.makedirs(out_dir, exist_ok=True)
    paths = []

    def save(fig: Any, name: str) -> None:
        path = os.path.join(out_dir, name)
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        paths.append(path)

    fig = plt.figure(figsize=(16, 8))
    axes = fig.subplots(2, 3).ravel()
    for ax, name in zip(axes, PAPER_VEHICLES):
        res = [_mmp(name, k) for k in FIG7_K]
        plot_pressure(res, period=True, ax=ax)
        ax.set_title(f"track system {name}: one period")
    axes[-1].axis("off")
    fig.suptitle("Fig. 7: pressure over one period, k = 350 ... 8500 kN/m³ (dashed: MGP)")
    fig.tight_layout()
    save(fig, "fig7_pressure.png")
    tracks = {name: paper_vehicle(name) for name in PAPER_VEHICLES}
    ks = np.geomspace(350.0, 8500.0, 40)
    for q, fname in (("mmp", "fig8_mmp.png"), ("mmp/mgp", "fig9_mmp_mgp.png"), ("sinkage", "fig10_sinkage.png")):
        fig, _ = plot_vs_k(tracks, ks, 1.0, quantities=(q,))
        save(fig, fname)
    for name in PAPER_VEHICLES:
        ax = plot_side_view(_mmp(name, 2000.0), exaggeration=3.0, idler_end=IDLER_END[name])
        save(ax.figure, f"side_view_{name}.png")
    return paths
