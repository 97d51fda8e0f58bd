"""The public Python API: parameter objects, errors, results."""

import math

import numpy as np
import pytest

import trackpressure as tp

GOOD = tp.paper_vehicle("I")


def test_track_system_matches_the_paper_example():
    track = tp.TrackSystem(
        weight=514, track_width=0.65, road_wheel_span=4.50, road_wheel_radius=0.35,
        road_wheels=7, sprocket_angle_deg=45, idler_angle_deg=35, idler_height=0.525,
        sprocket_radius=0.28, idler_radius=0.30, suspension_stiffness=1500,
        tensioner_stiffness=1000, track_weight=1.2, rollers=4, initial_tension=44,
        upper_spans=None, track_pitch=0.19,
    )  # fmt: skip
    assert track == tp.paper_vehicle("I")
    res = tp.solve(track, tp.Terrain(k=2000.0, n=1.0))
    for name in (
        "sinkage", "min_sinkage", "junction_sinkage", "junction_angle_deg", "horizontal_tension",
        "track_tension", "suspension_compression", "tensioner_compression", "sprocket_angle_deg",
        "idler_angle_deg", "liftoff_half_length", "mmp", "mgp", "ngp", "max_slope_deg",
        "average_slope_deg", "R1", "R2", "R3", "converged", "iterations", "residual", "warnings",
    ):  # fmt: skip
        assert hasattr(res, name), name
    assert res.converged is True
    assert res.residual < 1e-10
    assert res.iterations > 0
    assert res.sinkage > res.junction_sinkage > res.min_sinkage > 0
    assert res.track_tension == pytest.approx(res.horizontal_tension / math.cos(math.radians(res.junction_angle_deg)))
    assert res.mmp >= res.mgp
    text = repr(res)
    assert "MMP" in text and "Rowland" in text and "kN/m^2" in text


def test_geometry_choice_and_bekker_terrain():
    t = tp.paper_vehicle("II")
    a = tp.solve(t, tp.Terrain.bekker(k_c=0.99, k_phi=1528.43, n=1.1))
    b = tp.solve(t, tp.Terrain(k=0.99 / t.track_width + 1528.43, n=1.1))
    assert a.mmp == b.mmp
    assert a.k == pytest.approx(0.99 / 0.57 + 1528.43)
    lin = tp.solve(t, tp.Terrain(k=2000.0, n=1.0), geometry="linearized")
    assert lin.geometry == "linearized"
    with pytest.raises(ValueError, match="geometry"):
        tp.solve(t, tp.Terrain(k=2000.0, n=1.0), geometry="approximate")


def test_fixed_tensioner_and_rigid_suspension():
    t = GOOD.replace(tensioner_stiffness=math.inf, suspension_stiffness=math.inf)
    r = tp.solve(t, tp.Terrain(k=2000.0, n=1.0))
    assert r.tensioner_compression == 0.0
    assert r.suspension_compression == 0.0
    assert r.sprocket_angle_deg == pytest.approx(45.0, abs=1e-12)
    assert r.idler_angle_deg == pytest.approx(35.0, abs=1e-12)


def test_liftoff_reported_for_n_below_one_on_firm_terrain():
    r = tp.solve(GOOD, tp.Terrain(k=20000.0, n=0.5))
    assert r.liftoff_half_length > 0
    assert r.min_sinkage == 0.0
    soft = tp.solve(GOOD, tp.Terrain(k=300.0, n=0.5))
    assert soft.liftoff_half_length == 0.0 and soft.min_sinkage > 0


def test_sinkage_beyond_wheel_radius_warns():
    t = tp.paper_vehicle("V")
    k = 0.6 * t.nominal_ground_pressure / t.road_wheel_radius  # uniform sinkage > r, n = 1
    r = tp.solve(t, tp.Terrain(k=k, n=1.0))
    assert r.sinkage >= t.road_wheel_radius
    assert any("hull" in w for w in r.warnings)
    assert r.outer_contact_angle_deg == 90.0


BAD_TRACK = [
    ("weight", -514),
    ("weight", 0),
    ("weight", math.nan),
    ("track_width", 0.0),
    ("road_wheel_span", math.inf),
    ("road_wheel_radius", -0.35),
    ("road_wheel_radius", 0.5),  # wheels would overlap
    ("road_wheels", 1),
    ("road_wheels", 2.5),
    ("sprocket_angle_deg", 0),
    ("sprocket_angle_deg", 90),
    ("idler_angle_deg", -10),
    ("idler_height", 0),
    ("sprocket_radius", 0),
    ("idler_radius", math.nan),
    ("suspension_stiffness", 0),
    ("suspension_stiffness", -math.inf),
    ("tensioner_stiffness", math.nan),
    ("track_weight", -0.1),
    ("track_weight", math.inf),
    ("rollers", -1),
    ("initial_tension", 0),
    ("upper_spans", (1.0, 2.0)),
    ("upper_spans", (1.0, 1.0, -1.0, 1.0, 1.0)),
    ("upper_spans", "abc"),
    ("track_pitch", -0.1),
    ("weight", "heavy"),
]


@pytest.mark.parametrize("field,value", BAD_TRACK)
def test_invalid_track_raises_value_error_naming_the_field(field, value):
    with pytest.raises(ValueError) as exc:
        GOOD.replace(**{field: value})
    msg = str(exc.value)
    assert field in msg
    assert "must be" in msg


@pytest.mark.parametrize("k,n,name", [(0.0, 1.0, "k"), (-5.0, 1.0, "k"), (math.nan, 1.0, "k"),
                                      (math.inf, 1.0, "k"), (100.0, 0.0, "n"), (100.0, -1.0, "n"),
                                      (100.0, math.nan, "n")])  # fmt: skip
def test_invalid_terrain(k, n, name):
    with pytest.raises(ValueError, match=rf"^{name} = "):
        tp.Terrain(k=k, n=n)


def test_bekker_terrain_with_nonpositive_k_for_width():
    terr = tp.Terrain.bekker(k_c=-2000.0, k_phi=100.0, n=1.0)
    with pytest.raises(ValueError, match="k = k_c/b"):
        tp.solve(GOOD, terr)


def test_far_outside_the_model_still_solves_but_warns():
    r = tp.solve(GOOD.replace(weight=5000.0), tp.Terrain(k=100.0, n=1.0))
    assert r.sinkage > 10 * GOOD.road_wheel_radius
    assert len(r.warnings) == 2


def test_wrong_types():
    with pytest.raises(TypeError):
        tp.solve({"weight": 1}, tp.Terrain(k=1.0, n=1.0))
    with pytest.raises(ValueError, match="paper vehicle"):
        tp.paper_vehicle("VI")
    with pytest.raises(ValueError, match="track_pitch"):
        tp.rowland_mmp(GOOD.replace(track_pitch=None))


def test_convergence_error_is_a_runtime_error_with_diagnostics():
    assert issubclass(tp.ConvergenceError, RuntimeError)
    # 1 mg on granite: the sinkage would be 1e-16 m, where no track shape is resolvable in
    # double precision; the solver must say so rather than return a number.
    with pytest.raises(tp.ConvergenceError, match="uniform-pressure sinkage") as exc:
        tp.solve(GOOD.replace(weight=1e-6), tp.Terrain(k=1e9, n=1.0))
    assert isinstance(exc.value.iterations, int)
    assert exc.value.residual > 1e-10


def test_replace_validates_the_changes_and_keeps_the_rest():
    t = tp.paper_vehicle("II")
    r = t.replace(weight=300, road_wheels=6.0, track_pitch=None)
    assert r.weight == 300.0 and type(r.weight) is float
    assert r.road_wheels == 6 and type(r.road_wheels) is int and r.track_pitch is None
    assert r.replace(weight=t.weight, road_wheels=t.road_wheels, track_pitch=t.track_pitch) == t
    assert r.to_dict() == {**t.to_dict(), "weight": 300.0, "road_wheels": 6, "track_pitch": None}
    with pytest.raises(tp.InvalidParameterError, match="weight"):
        t.replace(weight="heavy")
    with pytest.raises(tp.InvalidParameterError, match="road_wheels"):
        t.replace(road_wheels=2.5)
    with pytest.raises(TypeError, match="nonsense"):
        t.replace(nonsense=1.0)
    d = t.to_dict()
    d["weight"] = -1.0  # a copy: the track system is not changed through it
    assert t.weight == tp.paper_vehicle("II").weight


GROUPED = (
    "road_wheels",
    "wheel_positions",
    "wheel_stiffness",
    "rollers",
    "upper_spans",
    "ground_clearance",
    "belly_width",
)


def test_replace_sets_the_cores_copy_as_a_new_track_system_would():
    """replace() changes only the changed fields of the core's copy: that copy, the solve on
    it and the error for a bad value equal those of a track system built afresh."""
    t = tp.paper_vehicle("I")
    # every other field a little changed (and the optional ones given)
    d = t.to_dict()
    other = tp.TrackSystem(
        **{
            **{k: v * 1.03 for k, v in d.items() if type(v) is float},
            "rollers": d["rollers"] + 1,
            "cg_offset": 0.2,
            "ground_clearance": 0.4,
            "belly_width": 1.5,
            "track_gauge": 2.6,
            "road_wheels": d["road_wheels"],
        }
    )
    terrain = tp.Terrain(k=2000.0, n=0.9)
    for name in tp.PARAMETERS:
        if name in GROUPED:
            continue  # (they go together: below)
        v = getattr(other, name)
        fresh = tp.TrackSystem(**{**t.to_dict(), name: v})
        changed = t.replace(**{name: v})
        assert changed._checked().as_dict() == fresh._checked().as_dict(), name
        assert changed == fresh and changed.is_periodic == fresh.is_periodic, name
    five = {"road_wheels": 5, "wheel_positions": (0.0, 1.0, 2.1, 3.3, 4.5), "wheel_stiffness": (300.0,) * 5}
    rollers = {"rollers": 5, "upper_spans": (1.0, 1.2, 1.1, 1.0, 0.9, 0.8)}
    belly = {"ground_clearance": 0.4, "belly_width": 1.5}
    for group in (rollers, five, belly):
        fresh = tp.TrackSystem(**{**t.to_dict(), **group})
        changed = t.replace(**group)
        assert changed._checked().as_dict() == fresh._checked().as_dict()
    a = tp.solve(changed, terrain, model="general")
    b = tp.solve(fresh, terrain, model="general")
    assert a.mmp == b.mmp and np.array_equal(a.wheel_sinkage, b.wheel_sinkage)
    for bad in ({"weight": -1.0}, {"idler_angle_deg": 120.0}, {"wheel_positions": (0.0, 1.0)}, {"track_gauge": -1.0}):
        with pytest.raises(tp.InvalidParameterError) as by_replace:
            t.replace(**bad)
        with pytest.raises(tp.InvalidParameterError) as afresh:
            tp.TrackSystem(**{**t.to_dict(), **bad})
        assert str(by_replace.value) == str(afresh.value)
