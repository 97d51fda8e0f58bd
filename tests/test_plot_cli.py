"""Pictures (headless) and the command line."""

import json
import os
import re
import subprocess
import sys

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

import trackpressure as tp  # noqa: E402
from trackpressure import plot  # noqa: E402


def _run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "trackpressure", *args], capture_output=True, text=True, cwd=cwd, timeout=600
    )


def test_plot_pressure_lines_per_k_and_mgp():
    t = tp.paper_vehicle("III")
    res = [tp.solve(t, tp.Terrain(k=k, n=1.0)) for k in (350.0, 2000.0, 8500.0)]
    ax = plot.plot_pressure(res, period=True)
    solid = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-"]
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(solid) == 3 and len(dashed) == 3
    assert [ln.get_label() for ln in solid] == ["k = 350", "k = 2000", "k = 8500"]
    for r, ln in zip(res, dashed):
        assert ln.get_ydata()[0] == pytest.approx(r.mgp)
    for r, ln in zip(res, solid):
        assert max(ln.get_ydata()) == pytest.approx(r.mmp)
    assert "kN/m²" in ax.get_ylabel() and "(m)" in ax.get_xlabel()
    plt.close(ax.figure)
    ax = plot.plot_pressure(res[0])  # whole contact
    x = ax.get_lines()[0].get_xdata()
    assert x[0] < 0 and x[-1] > t.road_wheel_span
    plt.close(ax.figure)


def test_plot_vs_k():
    tracks = {n: tp.paper_vehicle(n) for n in ("I", "V")}
    fig, axes = plot.plot_vs_k(tracks, [350, 1000, 3000, 8500])
    assert len(axes) == 3
    for ax in axes:
        assert len(ax.get_lines()) == 2
        assert "kN/m³" in ax.get_xlabel()
    mmp_v = axes[0].get_lines()[1].get_ydata()
    assert mmp_v[-1] == pytest.approx(tp.solve(tracks["V"], tp.Terrain(k=8500.0, n=1.0)).mmp)
    plt.close(fig)
    with pytest.raises(ValueError, match="quantity"):
        plot.plot_vs_k(tracks, [350], quantities=("nonsense",))


def test_side_view_draws_the_track_system():
    t = tp.paper_vehicle("I")
    r = tp.solve(t, tp.Terrain(k=2000.0, n=1.0))
    ax = plot.plot_side_view(r, exaggeration=3)
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    assert len(circles) == t.road_wheels + 2 + t.rollers
    assert "MMP" in ax.get_title() and "×3" in ax.get_title()
    assert ax.get_xlabel().endswith("axis") and "(m)" in ax.get_ylabel()
    plt.close(ax.figure)
    with pytest.raises(ValueError, match="exaggeration"):
        plot.plot_side_view(r, exaggeration=0)
    with pytest.raises(ValueError, match="idler_end"):
        plot.plot_side_view(r, idler_end="top")


@pytest.mark.parametrize("end", ["front", "rear"])
def test_side_view_puts_the_tensioning_wheel_at_the_chosen_end(end):
    t = tp.paper_vehicle("III")
    r = tp.solve(t, tp.Terrain(k=2000.0, n=1.0))
    ax = plot.plot_side_view(r, idler_end=end)

    def data_x(label):
        patch = next(p for p in ax.patches if p.get_label() == label)
        return (patch.get_data_transform() - ax.transData).transform([patch.center])[0][0]

    idler, sprocket = data_x("tensioning wheel"), data_x("sprocket")
    if end == "front":
        assert idler < 0 < t.road_wheel_span < sprocket
    else:
        assert sprocket < 0 < t.road_wheel_span < idler
    lo, hi = ax.get_xlim()
    assert lo < min(idler, sprocket) and hi > max(idler, sprocket)
    plt.close(ax.figure)


def test_paper_command_writes_everything_and_matches(tmp_path):
    out = tmp_path / "figs"
    proc = _run("paper", "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    names = sorted(os.listdir(out))
    want = ["fig10_sinkage.png", "fig7_pressure.png", "fig8_mmp.png", "fig9_mmp_mgp.png"]
    want += [f"side_view_{v}.png" for v in tp.PAPER_VEHICLES]
    assert names == sorted(want)
    for n in names:
        assert (out / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # every deviation printed for the exact solver and the quoted numbers within 0.5 %
    devs = []
    for line in proc.stdout.splitlines():
        m = re.match(r"^(I|II|III|IV|V) (MMP k=\d+|Rowland MMP)\s+([\d.]+)\s+([\d.]+)\s+([+-][\d.]+)", line)
        if m:
            devs.append(float(m.group(5)))
    assert len(devs) == 15
    assert max(abs(d) for d in devs) <= 0.5
    quoted = [ln for ln in proc.stdout.splitlines() if re.search(r"(MMP/MGP|/MGP %|MMP\(350\))\s", ln)]
    assert len(quoted) == 4
    for ln in quoted:
        assert abs(float(ln.split()[-1])) <= 0.5


def test_solve_command_json_matches_api():
    proc = _run("solve", "II", "--terrain", "k=2000,n=1", "--json")
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    r = tp.solve(tp.paper_vehicle("II"), tp.Terrain(k=2000.0, n=1.0))
    assert d["mmp"] == r.mmp and d["sinkage"] == r.sinkage
    proc = _run("solve", "II", "--terrain", "k=2000,n=1")
    assert proc.returncode == 0 and "MMP" in proc.stdout


@pytest.mark.parametrize(
    "args,needle",
    [
        (("solve", "VI", "--terrain", "k=1,n=1"), "vehicle"),
        (("solve", "I", "--terrain", "k=0,n=1"), "k = 0"),
        (("solve", "I", "--terrain", "k=abc,n=1"), "not a number"),
        (("solve", "I", "--terrain", "q=1"), "give k and n"),
    ],
)
def test_solve_command_bad_input(args, needle):
    proc = _run(*args)
    assert proc.returncode == 2
    assert needle in proc.stderr and "Traceback" not in proc.stderr


def test_cg_command_matches_the_api_and_plots(tmp_path):
    png = tmp_path / "cg.png"
    proc = _run("cg", "I", "--terrain", "k=2000,n=1", "--range", "-0.4:0.4:3", "--json", "--plot", str(png))
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert [p["cg_offset"] for p in d["points"]] == [-0.4, 0.0, 0.4]
    t = tp.paper_vehicle("I")
    for p in d["points"]:
        r = tp.solve(t.replace(cg_offset=p["cg_offset"]), tp.Terrain(k=2000.0, n=1.0), model="general")
        assert p["mmp"] == pytest.approx(r.mmp, rel=1e-12)
        assert p["wheel_7_max_pressure"] == pytest.approx(r.wheel_max_pressure[6], rel=1e-12)
    assert png.stat().st_size > 10_000
    proc = _run("cg", "III", "--terrain", "k=1500,n=0.8", "--range", "0,0.1", "--csv")
    assert proc.returncode == 0 and proc.stdout.splitlines()[0].startswith("cg_offset,status,mmp")


def test_solve_command_general_model(tmp_path):
    png = tmp_path / "side.png"
    proc = _run("solve", "I", "--terrain", "k=2000,n=1", "--model", "general", "--cg-offset", "-0.3", "--json")
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    r = tp.solve(tp.paper_vehicle("I").replace(cg_offset=-0.3), tp.Terrain(k=2000.0, n=1.0), model="general")
    assert d["mmp"] == r.mmp and d["wheel_sinkage"] == r.wheel_sinkage.tolist() and d["model"] == "general"
    proc = _run("solve", "I", "--terrain", "k=2000,n=1", "--model", "general", "--cg-offset", "0.2", "--plot", str(png))
    assert proc.returncode == 0 and png.stat().st_size > 10_000
    # the periodic model refuses an offset: exit 2, one line saying what to use
    proc = _run("solve", "I", "--terrain", "k=2000,n=1", "--cg-offset", "0.2")
    assert proc.returncode == 2 and "--model general" in proc.stderr and "Traceback" not in proc.stderr


def _texts(fig):
    """Every string a figure shows: titles, axis labels, tick labels, annotations, legends."""
    out = []
    for ax in fig.axes:
        out += [ax.get_title(), ax.get_xlabel(), ax.get_ylabel()]
        out += [t.get_text() for t in ax.texts]
        legend = ax.get_legend()
        if legend is not None:
            out += [t.get_text() for t in legend.get_texts()]
    return [t for t in out if t]


def test_general_side_view_draws_the_whole_track_system():
    t = tp.paper_vehicle("II").replace(cg_offset=0.4)
    res = tp.solve(t, tp.Terrain(k=3000.0, n=1.0), model="general")
    ax = plot.plot_side_view(res, exaggeration=3.0, name="vehicle II")
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    # road wheels, sprocket, tensioning wheel, rollers
    assert len(circles) == t.road_wheels + 2 + t.rollers
    wheels = [c for c in circles if c.get_gid() == "road wheel"]
    np.testing.assert_allclose([c.center[1] for c in wheels], t.road_wheel_radius - 3.0 * res.wheel_sinkage)
    labelled = {c.get_gid(): c.center for c in circles if c.get_gid() in ("sprocket", "tensioning wheel")}
    # the sprocket beyond the sprocket-end wheel (x < 0), the tensioning wheel beyond the last
    assert labelled["sprocket"][0] < 0 < t.road_wheel_span < labelled["tensioning wheel"][0]
    assert ax.get_title().startswith("vehicle II: ")
    # the legend lies below the drawing: it covers no wheel
    ax.figure.canvas.draw()
    legend_box = ax.get_legend().get_window_extent()
    assert legend_box.y1 <= ax.get_window_extent().y0
    # the pressure has its scale, in the one unit the pictures use
    texts = _texts(ax.figure)
    assert any(re.fullmatch(r"\d+ kN/m²", s) for s in texts), texts
    assert not any("kN/m^" in s for s in texts), texts
    plt.close("all")


def test_general_side_view_names_the_wheels_in_the_air_and_dashes_them():
    t = tp.paper_vehicle("I").replace(cg_offset=0.9)
    res = tp.solve(t, tp.Terrain(k=1500.0, n=0.7), model="general")
    assert res.wheels_in_the_air == (7,)
    ax = plot.plot_side_view(res)
    assert "wheel 7 in the air" in ax.get_title()
    dashed = [c for c in ax.patches if isinstance(c, Circle) and c.get_linestyle() == "--"]
    assert len(dashed) == 1 and dashed[0].center[0] == pytest.approx(t.road_wheel_span)
    plt.close("all")


@pytest.mark.parametrize("model", ["periodic", "general"])
def test_solve_plot_lines_up_its_two_x_axes_and_keeps_its_labels_inside(tmp_path, model):
    import matplotlib.image as mpimg

    from trackpressure.cli import main

    out = tmp_path / "s.png"
    argv = ["solve", "I", "--terrain", "sandy-loam", "--model", model, "--plot", str(out)]
    if model == "general":
        argv += ["--cg-offset", "0.3"]
    figures = []
    real_savefig = plt.Figure.savefig

    def spy(fig, *a, **kw):
        figures.append(fig)
        return real_savefig(fig, *a, **kw)

    plt.Figure.savefig = spy
    try:
        assert main(argv) == 0
    finally:
        plt.Figure.savefig = real_savefig
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = figures[0]  # closed by the command: drawn again on a canvas of its own
    FigureCanvasAgg(fig).draw()
    top, side = fig.axes[:2]
    assert top.get_xlim() == side.get_xlim()
    assert top.get_position().x0 == pytest.approx(side.get_position().x0, abs=1e-3)
    assert top.get_position().x1 == pytest.approx(side.get_position().x1, abs=1e-3)
    renderer = fig.canvas.get_renderer()
    bbox = fig.get_tightbbox(renderer)  # inches; the whole figure's drawn extent
    w, h = fig.get_size_inches()
    assert bbox.x0 >= -1e-6 and bbox.y0 >= -1e-6 and bbox.x1 <= w + 1e-6 and bbox.y1 <= h + 1e-6
    assert top.get_title().startswith("vehicle I: ") and side.get_title().startswith("vehicle I: ")
    assert mpimg.imread(out).shape[2] in (3, 4)
    plt.close("all")


def test_cg_plot_marks_the_offsets_without_a_solution(tmp_path):
    cg = np.array([-0.2, 0.0, 0.2, 1.2])
    res = tp.sweep(tp.paper_vehicle("I"), terrain=tp.Terrain(k=100.0, n=1.0), cg_offset=cg, model="general")
    failed = ~np.isfinite(res.mmp)
    assert failed.tolist() == [False, False, False, True]
    ax = plot.plot_vs_cg_offset(cg, res.wheel_max_pressure, res.mmp, name="vehicle I")
    marks = [ln for ln in ax.get_lines() if ln.get_label().startswith("no solution")]
    assert len(marks) == 1 and marks[0].get_label() == "no solution (1 of 4)"
    np.testing.assert_array_equal(marks[0].get_xdata(), cg[failed])
    assert ax.get_title().startswith("vehicle I: ")
    plt.close("all")


def _cli_without(module: str, *argv: str) -> subprocess.CompletedProcess[str]:
    """The command line run with an optional package missing (its import fails)."""
    code = (
        f"import sys; sys.modules[{module!r}] = None; from trackpressure.cli import main; "
        f"sys.exit(main({list(argv)!r}))"
    )
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)


@pytest.mark.parametrize(
    ("module", "argv", "extra"),
    [
        ("matplotlib", ["paper", "--out", "figs"], "plot"),
        ("matplotlib", ["sweep", "I", "--k", "350,8500", "--n", "1", "--plot", "c.png"], "plot"),
        ("xarray", ["sweep", "I", "--k", "350,8500", "--n", "1", "--out", "s.nc"], "xarray"),
        ("matplotlib", ["solve", "I", "--terrain", "k=2000,n=1", "--plot", "p.png"], "plot"),
        ("panel", ["explore", "I", "--no-browser"], "explore"),
        ("bokeh", ["explore", "I", "--no-browser"], "explore"),
    ],
)
def test_a_missing_optional_package_is_one_line_before_any_output(tmp_path, monkeypatch, module, argv, extra):
    monkeypatch.chdir(tmp_path)
    r = _cli_without(module, *argv)
    assert r.returncode == 2 and r.stdout == "" and "Traceback" not in r.stderr
    assert f"trackpressure[{extra}]" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_cg_command_reports_failed_points_apart_and_fails():
    r = subprocess.run(
        [sys.executable, "-m", "trackpressure", "cg", "I", "--terrain", "k=100,n=1", "--range", "-0.2,0,0.2,1.2"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 1, r.stderr
    lines = r.stdout.splitlines()
    assert any(line.split()[:1] == ["0.000"] for line in lines) and "-0.000" not in r.stdout
    assert any("1.200" in line and len(line) < 80 for line in lines)
    assert "cg_offset = 1.200 m" in r.stderr


def test_sweep_command_general_model_writes_a_column_per_wheel(tmp_path):
    out = tmp_path / "g.csv"
    r = subprocess.run(
        [sys.executable, "-m", "trackpressure", "sweep", "I", "--k", "1000,2000", "--n", "1", "--model", "general",
         "--vary", "cg_offset=-0.2:0.2:3", "--out", str(out)],
        capture_output=True,
        text=True,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    header = out.read_text().splitlines()[0].split(",")
    assert "wheel_load_1" in header and "wheel_load_7" in header and "pitch_deg" in header
    assert len(out.read_text().splitlines()) == 1 + 6


def test_soil_command_matches_the_api_and_plots(tmp_path):
    png = tmp_path / "soil.png"
    proc = _run(
        "soil", "I", "--terrain", "k=2000,n=0.8", "--track-gauge", "2.6", "--depth", "0.1,0.5,1.0",
        "--precompression", "80", "--json", "--plot", str(png),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    res = tp.solve(tp.paper_vehicle("I").replace(track_gauge=2.6), tp.Terrain(k=2000.0, n=0.8))
    top = tp.soil_stress_max(res, [0.1, 0.5, 1.0])
    assert [p["depth"] for p in d["points"]] == [0.1, 0.5, 1.0]
    assert [p["sigma_z_max"] for p in d["points"]] == pytest.approx(top.sigma_z_max.tolist(), rel=1e-12)
    assert [p["risk"] for p in d["points"]] == list(top.compaction_risk(80.0).label)
    assert png.stat().st_size > 20_000
    proc = _run("soil", "I", "--terrain", "k=2000,n=0.8", "--track-gauge", "2.6", "--depth", "0:1:3", "--csv")
    assert proc.returncode == 0 and proc.stdout.splitlines()[0] == "depth,sigma_z_max,x_at_max"
    proc = _run("soil", "I", "--terrain", "k=2000,n=0.8")
    assert proc.returncode == 2 and "--track-gauge" in proc.stderr and "Traceback" not in proc.stderr


def test_soil_plots_draw_the_plane_and_the_depth_profile():
    res = tp.solve(tp.paper_vehicle("I").replace(track_gauge=2.6), tp.Terrain(k=2000.0, n=0.8))
    along = tp.soil_stress(res, *np.ix_(np.linspace(0.02, 1.0, 20), np.linspace(-1, 5.5, 60), [1.3]))
    ax = plot.plot_soil_stress(along)
    assert ax.get_ylim()[0] > ax.get_ylim()[1]  # depth downward
    assert "along a track" in ax.get_title() and ax.get_xlabel().startswith("x")
    plt.close(ax.figure)
    across = tp.soil_stress(res, *np.ix_(np.linspace(0.02, 1.0, 20), [2.25], np.linspace(-2.5, 2.5, 40)))
    ax = plot.plot_soil_stress(across, mean=True)
    assert "across the vehicle" in ax.get_title() and "mean" in ax.get_title()
    plt.close(ax.figure)
    with pytest.raises(ValueError, match="one x or one y"):
        plot.plot_soil_stress(tp.soil_stress(res, *np.ix_([0.1, 0.2], [1.0, 2.0], [0.0, 1.3])))
    top = tp.soil_stress_max(res, np.linspace(0.05, 1.0, 12))
    ax = plot.plot_stress_with_depth(top, precompression=lambda d: 40 + 60 * d)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "precompression stress σ_pc" in labels and "σ_z > σ_pc" in labels
    plt.close(ax.figure)
