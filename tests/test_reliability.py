"""The defects a fuzz campaign over the public API found (each test failed before its fix):
profiles on firm ground, NaN positions, the contact edge at small n, sizes and thread
counts that took the process down, the CLI's writes, and inputs converted or refused
with the wrong error."""

import math
import os
import stat
import subprocess
import sys

import numpy as np
import pytest
from scipy import integrate

import trackpressure as tp

II = tp.paper_vehicle("II")


def _load_from_profile(res, points=20000):
    pr = res.profile(points)
    assert not np.any(np.isnan(pr.z)) and not np.any(np.isnan(pr.p))
    return 2 * res.track.track_width * integrate.trapezoid(pr.p, pr.x)


@pytest.mark.parametrize("n", [1.0, 1.001, 1.3])
def test_profile_on_firm_ground_where_z_m_underflows(n):
    """k = 1e8: z_m / z_c underflows (ln of it ~ -860); the span is still the track's
    shape, and the profile carries the weight (it lost 1.1 % at n = 1.001, 5.5 % of R1 at
    n = 1, and 79,048 of 80,250 z values were NaN)."""
    res = tp.solve(II, tp.Terrain(k=1e8, n=n))
    assert res.log_min_sinkage_ratio < -50 or n == 1.3
    assert _load_from_profile(res) == pytest.approx(II.weight, rel=2e-5)
    z = res.sinkage_at([0.3, 0.5 * II.road_wheel_span / (II.road_wheels - 1)])
    assert np.all(np.isfinite(z)) and np.all(z >= 0)


def test_nan_positions_give_nan():
    res = tp.solve(II, tp.Terrain(k=2000.0, n=1.0))
    assert np.isnan(res.sinkage_at([math.nan]))[0]
    assert np.isnan(res.pressure_at([math.nan]))[0]
    assert not np.isnan(res.pressure_at([0.1]))[0]


def test_contact_edge_pressure_is_zero_at_small_n():
    """n = 0.05: a round-off sinkage of ~1e-16 at the contact's ends gave ~20 % of MMP."""
    res = tp.solve(tp.paper_vehicle("I"), tp.Terrain(k=500.0, n=0.05))
    lo, hi = res.contact_extent
    assert list(res.pressure_at([lo, hi])) == [0.0, 0.0]
    pr = res.profile(400)
    assert pr.p[0] == 0.0 and pr.p[-1] == 0.0
    inside = res.pressure_at([lo + 1e-6, hi - 1e-6])
    assert np.all(inside > 0)


def test_profile_size_is_bounded():
    many = tp.paper_vehicle("I").replace(road_wheels=40, road_wheel_span=30.0)
    res = tp.solve(many, tp.Terrain(k=2000.0, n=1.0))
    with pytest.raises(ValueError, match="points_per_span = 10000000 is invalid"):
        res.profile(points_per_span=10_000_000)
    assert len(res.profile(1000).x) > 39_000


@pytest.mark.parametrize("threads", [2**31, 2**64, 0, -1, 1.5, True])
def test_threads_are_bounded(threads):
    with pytest.raises(ValueError, match="threads = "):
        tp.sweep(II, k=2000.0, n=1.0, threads=threads)


def _os_threads():
    with open("/proc/self/status") as fh:
        return int(next(line for line in fh if line.startswith("Threads:")).split()[1])


def test_thread_pools_are_reused():
    tp.sweep(II, k=np.geomspace(500, 5000, 300), n=1.0, threads=np.int64(3))
    before = _os_threads()
    for _ in range(3):
        for t in (2, 3, 4):
            tp.sweep(II, k=np.geomspace(500, 5000, 300), n=1.0, threads=t)
    assert _os_threads() <= before + 2 + 4


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda: II.replace(weight=10**400), "weight"),
        (lambda: tp.Terrain(k=10**400, n=1.0), "k"),
        (lambda: tp.rowland_mmp(II, 10**400), "track_pitch"),
        (lambda: tp.rowland_mmp(II, "x"), "track_pitch"),
        (lambda: II.replace(upper_spans="123456"), "upper_spans"),
        (lambda: II.replace(road_wheels=1e30), "road_wheels"),
        (lambda: II.replace(road_wheels=10**30), "road_wheels"),
    ],
)
def test_bad_values_are_value_errors_naming_the_parameter(make, name):
    with pytest.raises(ValueError, match=f"^{name} = "):
        make()


def test_road_wheel_count_message_gives_the_range():
    with pytest.raises(ValueError, match=r"\[2, 10000\]"):
        II.replace(road_wheels=1e30)


@pytest.mark.parametrize(
    "kw",
    [{"k": "2000"}, {"n": True}, {"k": 2000 + 1j}, {"k": np.array([1000, 2000], dtype=complex)}, {"k": [1000, "x"]}],
)
def test_sweep_does_not_convert_silently(kw):
    args = {"k": 2000.0, "n": 1.0, **kw}
    with pytest.raises(ValueError, match="is invalid: must be a real number"):
        tp.sweep(II, **args)


def _misaligned(values):
    buf = np.zeros(len(values) * 8 + 1, dtype=np.uint8)
    a = np.frombuffer(buf.data, dtype=np.float64, count=len(values), offset=1)
    a[:] = values
    assert not a.flags.aligned
    return a


def test_misaligned_arrays_are_accepted():
    ks = _misaligned([1000.0, 2000.0, 3000.0])
    res = tp.sweep(II, k=ks, n=1.0)
    ref = tp.sweep(II, k=np.array([1000.0, 2000.0, 3000.0]), n=1.0)
    assert np.array_equal(res.mmp, ref.mmp)
    one = tp.solve(II, tp.Terrain(k=2000.0, n=1.0))
    assert np.array_equal(one.pressure_at(_misaligned([0.1, 0.2])), one.pressure_at(np.array([0.1, 0.2])))


# ---------------------------------------------------------------- the command line


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "trackpressure", *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def test_cli_writes_into_symlink_targets_with_the_umask(tmp_path):
    target = tmp_path / "real.csv"
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    r = run("sweep", "I", "--k", "1000,2000", "--n", "1", "--out", link)
    assert r.returncode == 0, r.stderr
    assert link.is_symlink() and target.read_text().startswith("k,n,")
    mode = stat.S_IMODE(os.stat(target).st_mode)
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask
    # an existing file keeps its mode
    os.chmod(target, 0o640)
    assert run("sweep", "I", "--k", "1000", "--n", "1", "--out", link).returncode == 0
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o640


def test_cli_does_not_replace_device_nodes():
    before = os.stat("/dev/null")
    r = run("sweep", "I", "--k", "1000", "--n", "1", "--out", "/dev/null")
    assert r.returncode == 0, r.stderr
    after = os.stat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_ino == before.st_ino


@pytest.mark.parametrize(
    "out",
    ["DIR", "DIR/" + "a" * 300 + ".csv", "/proc/version", "READONLY/x.csv", ""],
)
def test_cli_bad_output_paths_exit_2_with_one_line(tmp_path, out):
    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o500)
    path = out.replace("DIR", str(tmp_path)).replace("READONLY", str(ro))
    for flag in ("--out", "--plot"):
        r = run("sweep", "I", "--k", "1000", "--n", "1", flag, path)
        if os.geteuid() == 0 and out.startswith("READONLY"):
            continue  # root writes into read-only folders
        assert r.returncode == 2, (flag, path, r.stderr)
        assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


@pytest.mark.parametrize(
    "args, needle",
    [
        (("solve", "I", "--terrain", "k=2000,n=1,k=50"), "given twice"),
        (("sweep", "I", "--k", "1000", "--n", "1", "--vary", "weight=400:500:2", "--vary", "weight=1:2:2"), "twice"),
        (("sweep", "I", "--k", "1000", "--n", "1", "--vary", "k=1:2:2"), "--k"),
    ],
)
def test_cli_ambiguous_input_is_refused(args, needle):
    r = run(*args)
    assert r.returncode == 2 and needle in r.stderr, r.stderr


def test_cli_non_utf8_file_names_the_file(tmp_path):
    f = tmp_path / "tank.toml"
    f.write_bytes(b"weight = 5\xff\xfe\n")
    r = run("solve", f, "--terrain", "k=2000,n=1")
    assert r.returncode == 2 and str(f) in r.stderr and "UTF-8" in r.stderr


def test_cli_huge_number_in_a_file_is_exit_2(tmp_path):
    text = (tp.paper_vehicle("I").to_toml()).replace("weight = 514.0", "weight = " + "9" * 400 + ".0")
    f = tmp_path / "big.toml"
    f.write_text(text)
    r = run("solve", f, "--terrain", "k=2000,n=1")
    assert r.returncode == 2 and "weight" in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_invalid_parameter_error_is_typed_with_its_fields():
    with pytest.raises(tp.InvalidParameterError) as exc:
        II.replace(track_width=-0.5)  # refused by the core
    assert isinstance(exc.value, ValueError)
    assert exc.value.name == "track_width" and exc.value.value == -0.5 and "> 0" in exc.value.valid
    with pytest.raises(tp.InvalidParameterError) as exc:
        tp.sweep(II, k=2000.0, n=1.0, threads=0)  # refused by the Python layer
    assert exc.value.name == "threads" and exc.value.value == 0
    with pytest.raises(tp.InvalidParameterError) as exc:
        tp.Terrain(k=2000.0, n=11.0)
    assert exc.value.name == "n" and exc.value.value == 11.0
